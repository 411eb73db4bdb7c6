//! Exporting what a certificate's signature is over, for other tools
//! (`verify --dump-canonical`, `--dump-signature`, the demo's openssl
//! check), and reading its recorded checker settings before it is verified
//! (`verify --full`). Not part of the trusted core: nothing here decides
//! whether a certificate is accepted ([`super::verify`] does).

use serde_json::Value;

use super::model::{FormatVersion, SignatureRecord};
use super::verify::{decode_signature, read_settings, typed, Rejection};
use crate::canonical::canonical_members;
use crate::json::StrictJsonError;

/// The exact bytes a certificate's signature is over: the RFC 8785 canonical
/// JSON of the parsed object without its `signature` member (for
/// `--dump-canonical`; it checks nothing else).
pub fn signed_bytes(text: &str) -> Result<Vec<u8>, Rejection> {
    let members = canonical_members(text)?.ok_or_else(|| Rejection::BadFormat {
        found: "not a JSON object".into(),
    })?;
    Ok(members.canonical_without("signature").into_bytes())
}

/// The signature bytes of a certificate (for exporting to other tools).
pub fn signature_bytes(text: &str) -> Result<Vec<u8>, Rejection> {
    let value = some_members(text, &["signature"])?;
    let sig = value
        .get("signature")
        .cloned()
        .ok_or(Rejection::MissingSignature)?;
    let record: SignatureRecord = typed(&sig, "signature")?;
    decode_signature(&record.value).map(|s| s.to_bytes().to_vec())
}

/// The object of the named top-level members of JSON text, read strictly;
/// the other members are read (and checked) as text only, never as values.
fn some_members(text: &str, names: &[&str]) -> Result<Value, Rejection> {
    let members = canonical_members(text)?.ok_or_else(|| Rejection::BadFormat {
        found: "not a JSON object".into(),
    })?;
    let mut out = serde_json::Map::new();
    for name in names {
        if let Some(t) = members.get(name) {
            out.insert(name.to_string(), parse(t)?);
        }
    }
    Ok(Value::Object(out))
}

/// The recorded checker settings of certificate text, read strictly (for
/// `verify --full`, before the certificate is verified).
pub fn recorded_settings(text: &str) -> Result<crate::check::Settings, Rejection> {
    let value = some_members(text, &["format", "checker"])?;
    let version = value
        .get("format")
        .and_then(Value::as_str)
        .and_then(FormatVersion::of)
        .ok_or_else(|| Rejection::BadFormat {
            found: "no known `format` member".into(),
        })?;
    let settings = value
        .pointer("/checker/settings")
        .ok_or_else(|| Rejection::BadField {
            path: "checker.settings".into(),
            detail: "missing".into(),
        })?;
    read_settings(settings, version)
}

/// Strict JSON (duplicate keys refused) as a tree, the reader's errors as
/// rejections.
fn parse(text: &str) -> Result<Value, Rejection> {
    crate::json::parse_strict(text).map_err(|e| match e {
        StrictJsonError::DuplicateKey { key, path } => Rejection::DuplicateKey { key, path },
        other => Rejection::Syntax {
            detail: other.to_string(),
        },
    })
}
