//! Signing a certificate body (docs/formats.md §3). Used by `certify` and by the
//! tampering tooling (which re-signs with another key).
//!
//! The signature is Ed25519 over the RFC 8785 canonical JSON of the body;
//! it is added as the `signature` member. The file is written a line per
//! record ([`to_file_text`]): the verifier re-canonicalises, so the layout
//! does not matter.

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

/// The text of a certificate file: JSON with a line per member of the top
/// level and of its members, and per element or member of any larger
/// object or array down to the fourth level (an obligation record, a tube, a
/// scenario agent); everything deeper, or shorter than 200 characters, is
/// compact on one line. Then a final newline. The verifier
/// re-canonicalises, so the layout does not matter; this one keeps a file
/// near its compact size (a plan's coefficients are never indented) and a
/// diff readable.
pub fn to_file_text(certificate: &Value) -> String {
    let mut s = String::new();
    write_lines(&mut s, certificate, 0);
    s.push('\n');
    s
}

/// Containers deeper than this are written compact.
const LINE_DEPTH: usize = 3;

fn write_lines(out: &mut String, v: &Value, depth: usize) {
    let compact = serde_json::to_string(v).expect("a JSON value serialises");
    let long = compact.len() > 200 || depth <= 1;
    let indent = |out: &mut String, d: usize| {
        out.push('\n');
        out.extend(std::iter::repeat_n(' ', 2 * d));
    };
    match v {
        Value::Array(items) if long && depth <= LINE_DEPTH && !items.is_empty() => {
            out.push('[');
            for (i, x) in items.iter().enumerate() {
                out.push_str(if i > 0 { "," } else { "" });
                indent(out, depth + 1);
                write_lines(out, x, depth + 1);
            }
            indent(out, depth);
            out.push(']');
        }
        Value::Object(members) if long && depth <= LINE_DEPTH && !members.is_empty() => {
            out.push('{');
            for (i, (k, x)) in members.iter().enumerate() {
                out.push_str(if i > 0 { "," } else { "" });
                indent(out, depth + 1);
                out.push_str(&Value::String(k.clone()).to_string());
                out.push_str(": ");
                write_lines(out, x, depth + 1);
            }
            indent(out, depth);
            out.push('}');
        }
        _ => out.push_str(&compact),
    }
}
