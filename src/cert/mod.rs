//! Certificates (DESIGN §6.3): RFC 8785 canonical JSON, SHA-256 and Ed25519.
//!
//! | module | role |
//! |---|---|
//! | [`attest`] | a certificate as an in-toto Statement v1 in a signed DSSE envelope |
//! | [`canonical`] | RFC 8785 canonical JSON: the bytes that are hashed and signed |
//! | [`keys`] | Ed25519 keys as PKCS#8 / SPKI PEM files, key ids |
//! | [`model`] | the certificate format, field by field, and the body builder |
//! | [`mod@sign`] | signing a body |
//! | [`verify`] | verification (TRUSTED): signature by a given key, hashes, consistency, witness re-check hook |
//! | [`certify`] | issuing: check, falsify, build the body, sign (a producer) |
//! | [`obligations`] | checker results as records, and the trusted witness checker `verify` plugs in (TRUSTED) |
//! | [`time`] | `issued_at` from the clock or `SOURCE_DATE_EPOCH` |
//! | [`tamper`] | tampered variants of a certificate, each with the rejection it must get |
//!
//! Users: `certify` builds a [`model::CertificateBody`] and signs it with
//! [`sign::sign`]; `verify` calls [`verify::verify_text`]; `keygen` calls
//! [`keys::write_key_pair`].
//!
//! ## Checking a signature without tubecert
//! ```text
//! tubecert verify CERT.json --pubkey tubecert.pub \
//!     --dump-canonical body.bin --dump-signature sig.bin
//! openssl pkeyutl -verify -pubin -inkey tubecert.pub -rawin -in body.bin -sigfile sig.bin
//! ```
//! `body.bin` is the RFC 8785 canonical JSON of the certificate without its
//! `signature` member; `sig.bin` is `signature.value` base64-decoded
//! (`jq -r .signature.value CERT.json | base64 -d > sig.bin` does the same).

pub mod attest;
pub mod canonical;
pub mod certify;
pub mod keys;
pub mod model;
pub mod obligations;
pub mod sign;
pub mod tamper;
pub mod time;
pub mod verify;

pub use model::{
    CertificateBody, CertificateVerdict, FalsificationRecord, ObligationRecord, ObligationVerdict,
};
pub use sign::sign;
pub use verify::{
    verify_text, NoWitnessChecker, Rejection, Verified, WitnessChecker, WitnessOutcome,
};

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
