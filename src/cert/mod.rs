//! Certificates (DESIGN §6.3): RFC 8785 canonical JSON, SHA-256 and Ed25519.
//!
//! This module so far holds the pieces the scenario and plan formats need:
//! the canonical JSON encoder ([`canonical`]) and hashing.

pub mod canonical;

use sha2::{Digest, Sha256};

/// Lower-case hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in digest {
        s.push_str(&format!("{b:02x}"));
    }
    s
}
