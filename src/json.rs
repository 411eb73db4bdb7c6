//! TEMPORARY placeholder until the strict reader lands.
#![allow(missing_docs)]
pub fn parse_strict(text: &str) -> Result<serde_json::Value, serde_json::Error> {
    serde_json::from_str(text)
}
pub const MAX_JSON_BYTES: usize = 64 * 1024 * 1024;
