//! How tubecert writes numbers that may be infinite (bottom layer).
//!
//! JSON has no infinity, and `serde_json` silently writes `±∞` as `null`,
//! which no reader then accepts as a number. An outward-rounded enclosure
//! bound or a side-condition bound can legitimately be infinite (a huge
//! obstacle, an overflowing drift bound), so fields that may hold one are
//! written through these helpers: a finite value as a JSON number, `+∞` as
//! the string `"+inf"`, `−∞` as `"-inf"`. Readers accept exactly these
//! forms; NaN is never written (it is an error) and `null` is never read.

use serde::de::{self, Deserializer};
use serde::ser::{SerializeSeq, Serializer};
use serde::Deserialize;

/// `+∞` as written.
pub const POS_INF: &str = "+inf";
/// `−∞` as written.
pub const NEG_INF: &str = "-inf";

#[derive(Deserialize)]
#[serde(untagged)]
enum Repr {
    Num(f64),
    Text(String),
}

fn from_repr<E: de::Error>(r: Repr) -> Result<f64, E> {
    match r {
        Repr::Num(x) => Ok(x),
        Repr::Text(s) if s == POS_INF => Ok(f64::INFINITY),
        Repr::Text(s) if s == NEG_INF => Ok(f64::NEG_INFINITY),
        Repr::Text(s) => Err(E::custom(format!(
            "{:?} is not a number, \"{POS_INF}\" or \"{NEG_INF}\"",
            crate::term::sanitize(&crate::term::truncate(&s, 40))
        ))),
    }
}

fn ser_one<S: Serializer>(x: f64, s: S) -> Result<S::Ok, S::Error> {
    if x.is_finite() {
        s.serialize_f64(x)
    } else if x == f64::INFINITY {
        s.serialize_str(POS_INF)
    } else if x == f64::NEG_INFINITY {
        s.serialize_str(NEG_INF)
    } else {
        Err(serde::ser::Error::custom("NaN has no JSON form"))
    }
}

/// One `f64` (`#[serde(with = "crate::nonfinite::one")]`).
pub mod one {
    use super::*;

    /// Writes `x`.
    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        ser_one(*x, s)
    }

    /// Reads a number, `"+inf"` or `"-inf"`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        from_repr(Repr::deserialize(d)?)
    }
}

/// A `Vec<f64>` (`#[serde(with = "crate::nonfinite::vec")]`).
pub mod vec {
    use super::*;

    struct One(f64);
    impl serde::Serialize for One {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            ser_one(self.0, s)
        }
    }

    /// Writes `xs`.
    pub fn serialize<S: Serializer>(xs: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(xs.len()))?;
        for &x in xs {
            seq.serialize_element(&One(x))?;
        }
        seq.end()
    }

    /// Reads numbers, `"+inf"` or `"-inf"`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Vec::<Repr>::deserialize(d)?
            .into_iter()
            .map(from_repr)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    #[derive(Serialize, Deserialize, PartialEq, Debug)]
    struct T {
        #[serde(with = "super::one")]
        x: f64,
        #[serde(with = "super::vec")]
        v: Vec<f64>,
    }

    #[test]
    fn infinities_round_trip_and_are_never_null() {
        let t = T {
            x: f64::INFINITY,
            v: vec![f64::NEG_INFINITY, 1.5, f64::INFINITY],
        };
        let j = serde_json::to_value(&t).unwrap();
        assert_eq!(
            j,
            serde_json::json!({"x": "+inf", "v": ["-inf", 1.5, "+inf"]})
        );
        assert_eq!(serde_json::from_value::<T>(j).unwrap(), t);
        assert!(serde_json::from_str::<T>(r#"{"x": null, "v": []}"#).is_err());
        assert!(serde_json::from_str::<T>(r#"{"x": "inf", "v": []}"#).is_err());
        assert!(serde_json::to_value(T {
            x: f64::NAN,
            v: vec![]
        })
        .is_err());
    }
}
