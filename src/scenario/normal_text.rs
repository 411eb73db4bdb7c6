//! The normalised scenario as canonical text, for the producers, the tests
//! and the `verify` command (untrusted: the trusted path hashes the
//! scenario as it is serialised, [`Scenario::canonical_sha256`], and never
//! holds the text).

use super::model::Scenario;

impl Scenario {
    /// The normalised scenario as a JSON value (the hashed form).
    pub fn to_json_value(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("a validated scenario has only finite numbers")
    }

    /// RFC 8785 canonical JSON of the normalised scenario.
    ///
    /// Written as serialised ([`crate::canonical::write_canonical`]), without
    /// the [`serde_json::Value`] tree of [`Scenario::to_json_value`], which
    /// cost some 100 bytes a hull point (issue 12); the bytes are the same
    /// (a test compares them on every bundled and generated scenario).
    pub fn canonical_json(&self) -> String {
        let mut out = String::new();
        match crate::canonical::write_canonical(self, &mut out) {
            Ok(()) => out,
            Err(_) => self.canonical_json_from_tree(),
        }
    }

    /// [`Scenario::canonical_json`] through the [`serde_json::Value`] tree.
    pub fn canonical_json_from_tree(&self) -> String {
        crate::canonical::to_canonical_string(&self.to_json_value())
            .expect("a validated scenario has only finite, f64-exact numbers")
    }
}
