//! Signing a certificate body (docs/formats.md §3). Used by `certify` and by the
//! tampering tooling (which re-signs with another key).
//!
//! The signature is Ed25519 over the RFC 8785 canonical JSON of the body;
//! it is added as the `signature` member. The file is written pretty-printed
//! ([`to_file_text`]): the verifier re-canonicalises, so the layout does not
//! matter.

use base64::Engine as _;
use ed25519_dalek::{Signer as _, SigningKey};
use serde_json::{Map, Value};

use super::key_id::key_id;
use super::model::{CertificateBody, SignatureRecord, SIGNATURE_ALG};
use crate::canonical::{self, CanonicalError};

/// Why a body could not be signed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SignError {
    /// The body is not a JSON object.
    #[error("a certificate body must be a JSON object")]
    NotAnObject,
    /// The body already has a `signature` member.
    #[error("the body already has a `signature` member")]
    AlreadySigned,
    /// The body has no canonical form.
    #[error("the body has no canonical JSON form: {0}")]
    NotCanonical(#[from] CanonicalError),
}

/// Signs a typed body: the certificate as a JSON object.
pub fn sign(body: &CertificateBody, key: &SigningKey) -> Result<Value, SignError> {
    sign_value(&body.to_json_value(), key)
}

/// Signs any body object (the tamper tooling signs edited bodies): returns
/// the body with `signature {alg, key_id, value}` added.
pub fn sign_value(body: &Value, key: &SigningKey) -> Result<Value, SignError> {
    let Value::Object(members) = body else {
        return Err(SignError::NotAnObject);
    };
    if members.contains_key("signature") {
        return Err(SignError::AlreadySigned);
    }
    let bytes = canonical::to_canonical_bytes(body)?;
    let signature = key.sign(&bytes);
    let record = SignatureRecord {
        alg: SIGNATURE_ALG.to_string(),
        key_id: key_id(&key.verifying_key()),
        value: base64::engine::general_purpose::STANDARD.encode(signature.to_bytes()),
        spki_sha256: Some(super::key_id::spki_key_id(&key.verifying_key())),
    };
    let mut out: Map<String, Value> = members.clone();
    out.insert(
        "signature".into(),
        serde_json::to_value(record).expect("a signature record serialises"),
    );
    Ok(Value::Object(out))
}

/// The text of a certificate file: pretty-printed JSON (two-space indent,
/// arrays of numbers, strings and literals kept on one line, so that a
/// plan's coefficients do not take a line each) and a final newline.
pub fn to_file_text(certificate: &Value) -> String {
    let mut s = String::new();
    write_pretty(&mut s, certificate, 0);
    s.push('\n');
    s
}

fn scalar(v: &Value) -> bool {
    !matches!(v, Value::Array(_) | Value::Object(_))
}

fn write_pretty(out: &mut String, v: &Value, depth: usize) {
    let indent = |out: &mut String, d: usize| {
        out.push('\n');
        out.extend(std::iter::repeat_n(' ', 2 * d));
    };
    match v {
        Value::Array(items) if !items.is_empty() => {
            out.push('[');
            if items.iter().all(scalar) {
                for (i, x) in items.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    out.push_str(&x.to_string());
                }
            } else {
                for (i, x) in items.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    indent(out, depth + 1);
                    write_pretty(out, x, depth + 1);
                }
                indent(out, depth);
            }
            out.push(']');
        }
        Value::Object(members) if !members.is_empty() => {
            out.push('{');
            for (i, (k, x)) in members.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                indent(out, depth + 1);
                out.push_str(&Value::String(k.clone()).to_string());
                out.push_str(": ");
                write_pretty(out, x, depth + 1);
            }
            indent(out, depth);
            out.push('}');
        }
        other => out.push_str(&other.to_string()),
    }
}
