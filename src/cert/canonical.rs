//! TEMPORARY placeholder until the RFC 8785 encoder lands.
#![allow(missing_docs)]
#[derive(Debug, thiserror::Error)]
#[error("canonical")]
pub struct CanonicalError;
pub fn to_canonical_string(v: &serde_json::Value) -> Result<String, CanonicalError> {
    Ok(serde_json::to_string(v).unwrap_or_default())
}
