//! TRUSTED. The canonical form of a serialisable value (a
//! `serde_json::Value`, a certificate body, a scenario): the serde
//! `Serializer` in front of the canonical [`Writer`], and the entry points
//! that use it. The value is written as it is serialised, in the JSON data
//! model of serde_json (`None` and `()` are `null`, a unit variant is
//! its name, a variant with data is `{"name": data}`, map keys are strings,
//! a non-finite double is `null` as in a `serde_json::Value`). A
//! `serde_json::value::RawValue` is JSON text: it is read by the strict
//! reader into the same writer.

use std::fmt::Write;

use serde::ser::{self, Serialize};

use super::writer::Writer;
use super::CanonicalError;
use crate::json::Sink;

type R<T = ()> = Result<T, CanonicalError>;
/// A type's or a variant's name, as serde gives it.
type Name = &'static str;

/// The RFC 8785 canonical form of `value`, as a string.
pub fn to_canonical_string<T: serde::Serialize + ?Sized>(
    value: &T,
) -> Result<String, CanonicalError> {
    let mut w = Writer::new(String::new());
    value.serialize(&mut w)?;
    Ok(w.finish())
}

/// The RFC 8785 canonical form of `value`, as the UTF-8 bytes to hash or sign.
pub fn to_canonical_bytes<T: serde::Serialize + ?Sized>(
    value: &T,
) -> Result<Vec<u8>, CanonicalError> {
    to_canonical_string(value).map(String::into_bytes)
}

/// Writes the canonical form of a serialisable value to `out` as it is
/// serialised: no tree, and no buffer beyond the members of the objects
/// still open (issue 12: a scenario's tree cost some 100 bytes a hull
/// point). The same bytes as [`to_canonical_string`].
pub fn write_canonical<T: serde::Serialize + ?Sized>(
    value: &T,
    out: &mut dyn std::fmt::Write,
) -> Result<(), CanonicalError> {
    let mut w = Writer::new(out);
    value.serialize(&mut w)?;
    w.finish();
    Ok(())
}

/// Lower-case hex SHA-256 of [`write_canonical`]'s bytes, hashed as written.
pub fn sha256_of_serialized<T: serde::Serialize + ?Sized>(
    value: &T,
) -> Result<String, CanonicalError> {
    let mut w = Writer::new(super::Hashing::new());
    value.serialize(&mut w)?;
    Ok(w.finish().hex())
}

impl ser::Error for CanonicalError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        CanonicalError::Unsupported(msg.to_string())
    }
}

/// `fn serialize_i8(self, v: i8) -> R { self.i64(v.into()) }`, and so on.
macro_rules! integers {
    ($($method:ident($t:ty) => $to:ident,)*) => {
        $(fn $method(self, v: $t) -> R {
            self.$to(v.into())
        })*
    };
}

/// serde_json's name for the newtype that carries a `RawValue`'s text.
const RAW_VALUE: &str = "$serde_json::private::RawValue";

impl<W: Write> ser::Serializer for &mut Writer<W> {
    type Ok = ();
    type Error = CanonicalError;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Self;
    type SerializeTupleVariant = Self;
    type SerializeMap = Self;
    type SerializeStruct = Self;
    type SerializeStructVariant = Self;

    fn serialize_bool(self, v: bool) -> R {
        self.bool(v)
    }
    integers! {
        serialize_i8(i8) => i64, serialize_i16(i16) => i64, serialize_i32(i32) => i64,
        serialize_i64(i64) => i64, serialize_u8(u8) => u64, serialize_u16(u16) => u64,
        serialize_u32(u32) => u64, serialize_u64(u64) => u64,
    }
    fn serialize_f32(self, v: f32) -> R {
        self.serialize_f64(v.into())
    }
    fn serialize_f64(self, v: f64) -> R {
        if v.is_finite() {
            self.f64(v)
        } else {
            self.null()
        }
    }
    fn serialize_char(self, v: char) -> R {
        self.str(v.encode_utf8(&mut [0; 4]))
    }
    fn serialize_str(self, v: &str) -> R {
        self.str(v)
    }
    fn serialize_bytes(self, v: &[u8]) -> R {
        self.begin_array()?;
        for b in v {
            self.u64(u64::from(*b))?;
        }
        self.end_array()
    }
    fn serialize_none(self) -> R {
        self.null()
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> R {
        v.serialize(self)
    }
    fn serialize_unit(self) -> R {
        self.null()
    }
    fn serialize_unit_struct(self, _: &'static str) -> R {
        self.null()
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, variant: &'static str) -> R {
        self.str(variant)
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, name: &'static str, v: &T) -> R {
        if name == RAW_VALUE {
            let text = v.serialize(Text)?;
            return crate::json::transcode_strict(&text, self).map_err(|e| match e {
                crate::json::TranscodeError::Json(e) => {
                    CanonicalError::Unsupported(format!("raw JSON text: {e}"))
                }
                crate::json::TranscodeError::Sink(e) => e,
            });
        }
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> R {
        self.begin_object()?;
        member(self, variant)?;
        v.serialize(&mut *self)?;
        self.end_object().map(drop)
    }
    fn serialize_seq(self, _: Option<usize>) -> R<Self> {
        self.begin_array()?;
        Ok(self)
    }
    fn serialize_tuple(self, _: usize) -> R<Self> {
        self.serialize_seq(None)
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> R<Self> {
        self.serialize_seq(None)
    }
    fn serialize_tuple_variant(self, _: Name, _: u32, variant: Name, _: usize) -> R<Self> {
        open_variant(self, variant)?;
        self.serialize_seq(None)
    }
    fn serialize_map(self, _: Option<usize>) -> R<Self> {
        self.begin_object()?;
        Ok(self)
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> R<Self> {
        self.serialize_map(None)
    }
    fn serialize_struct_variant(self, _: Name, _: u32, variant: Name, _: usize) -> R<Self> {
        open_variant(self, variant)?;
        self.serialize_map(None)
    }
}

/// An enum variant's value opens an object whose one member is the variant's name.
fn open_variant<W: Write>(w: &mut Writer<W>, variant: &str) -> R {
    w.begin_object()?;
    member(w, variant)
}

/// A member's key, refused if the open object has it already.
fn member<W: Write>(w: &mut Writer<W>, key: &str) -> R {
    if w.key(key)? {
        Ok(())
    } else {
        Err(CanonicalError::DuplicateKey {
            key: key.to_string(),
        })
    }
}

/// The lists: each item in turn, then `]`.
macro_rules! lists {
    ($($trait:ident::$method:ident,)*) => {
        $(impl<W: Write> ser::$trait for &mut Writer<W> {
            type Ok = ();
            type Error = CanonicalError;
            fn $method<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
                v.serialize(&mut **self)
            }
            fn end(self) -> R {
                self.end_array()
            }
        })*
    };
}

lists! {
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
}

impl<W: Write> ser::SerializeTupleVariant for &mut Writer<W> {
    type Ok = ();
    type Error = CanonicalError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        v.serialize(&mut **self)
    }
    fn end(self) -> R {
        self.end_array()?;
        self.end_object().map(drop)
    }
}

impl<W: Write> ser::SerializeMap for &mut Writer<W> {
    type Ok = ();
    type Error = CanonicalError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> R {
        let key = key.serialize(Text)?;
        member(self, &key)
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        v.serialize(&mut **self)
    }
    fn end(self) -> R {
        self.end_object().map(drop)
    }
}

/// A struct is the map of its fields.
impl<W: Write> ser::SerializeStruct for &mut Writer<W> {
    type Ok = ();
    type Error = CanonicalError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, v: &T) -> R {
        member(self, key)?;
        ser::SerializeMap::serialize_value(self, v)
    }
    fn end(self) -> R {
        ser::SerializeMap::end(self)
    }
}

/// A struct variant is `{"variant": the struct}`.
impl<W: Write> ser::SerializeStructVariant for &mut Writer<W> {
    type Ok = ();
    type Error = CanonicalError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, v: &T) -> R {
        ser::SerializeStruct::serialize_field(self, key, v)
    }
    fn end(self) -> R {
        self.end_object()?;
        self.end_object().map(drop)
    }
}

/// The text of a map key or of a `RawValue`: a string (a char, or a unit
/// variant's name); anything else is no key.
struct Text;

/// The serializer methods of [`Text`] that refuse a value.
macro_rules! refuse {
    ($($method:ident($($arg:ty),*) -> $ret:ty;)*) => {
        $(fn $method(self, $(_: $arg),*) -> R<$ret> {
            Err(CanonicalError::Unsupported(format!("{}: a map key must be a string", stringify!($method))))
        })*
    };
}

impl ser::Serializer for Text {
    type Ok = String;
    type Error = CanonicalError;
    type SerializeSeq = ser::Impossible<String, CanonicalError>;
    type SerializeTuple = ser::Impossible<String, CanonicalError>;
    type SerializeTupleStruct = ser::Impossible<String, CanonicalError>;
    type SerializeTupleVariant = ser::Impossible<String, CanonicalError>;
    type SerializeMap = ser::Impossible<String, CanonicalError>;
    type SerializeStruct = ser::Impossible<String, CanonicalError>;
    type SerializeStructVariant = ser::Impossible<String, CanonicalError>;
    refuse! {
        serialize_bool(bool) -> String;
        serialize_i8(i8) -> String;
        serialize_i16(i16) -> String;
        serialize_i32(i32) -> String;
        serialize_i64(i64) -> String;
        serialize_u8(u8) -> String;
        serialize_u16(u16) -> String;
        serialize_u32(u32) -> String;
        serialize_u64(u64) -> String;
        serialize_f32(f32) -> String;
        serialize_f64(f64) -> String;
        serialize_bytes(&[u8]) -> String;
        serialize_none() -> String;
        serialize_unit() -> String;
        serialize_unit_struct(&'static str) -> String;
        serialize_seq(Option<usize>) -> Self::SerializeSeq;
        serialize_tuple(usize) -> Self::SerializeTuple;
        serialize_tuple_struct(&'static str, usize) -> Self::SerializeTupleStruct;
        serialize_tuple_variant(&'static str, u32, &'static str, usize) -> Self::SerializeTupleVariant;
        serialize_map(Option<usize>) -> Self::SerializeMap;
        serialize_struct(&'static str, usize) -> Self::SerializeStruct;
        serialize_struct_variant(&'static str, u32, &'static str, usize) -> Self::SerializeStructVariant;
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> R<String> {
        v.serialize(self)
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> R<String> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> R<String> {
        Err(CanonicalError::Unsupported(
            "a map key must be a string".into(),
        ))
    }
    fn serialize_str(self, v: &str) -> R<String> {
        Ok(v.to_string())
    }
    fn serialize_char(self, v: char) -> R<String> {
        Ok(v.to_string())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, variant: &'static str) -> R<String> {
        Ok(variant.to_string())
    }
}
