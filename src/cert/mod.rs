//! Certificates (docs/formats.md §3): RFC 8785 canonical JSON, SHA-256 and Ed25519.
//!
//! | module | role |
//! |---|---|
//! | [`attest`] | a certificate as an in-toto Statement v1 in a signed DSSE envelope |
//! | [`keys`] | Ed25519 keys as PKCS#8 / SPKI PEM files |
//! | [`mod@key_id`] | key ids: of the raw key and of its SPKI (TRUSTED) |
//! | [`model`] | the certificate format, field by field (TRUSTED) |
//! | [`body`] | building a body: embedded documents, hashes, verdict, default seed, bulk records |
//! | [`export`] | the signed bytes and the signature for other tools; the recorded settings |
//! | [`mod@sign`] | signing a body |
//! | [`verify`] | verification (TRUSTED): signature by a given key, hashes, the proof's records consistent, the evidence and witness re-check hooks |
//! | [`evidence`] | the checks of what a certificate records beside its proof: falsification campaign, negotiation log, side conditions (the commands' evidence hook) |
//! | [`obligations`] | the trusted witness checker `verify` plugs in (TRUSTED); records and `verify --full`'s re-derivation are re-exported from `body` and `advised` |
//! | [`policy`] | what a verifier demands beyond the signature (scenario hash, signer, campaign size, adversaries, settings) and the facts `verify` prints (TRUSTED) |
//! | [`time`] | `issued_at` from the clock or `SOURCE_DATE_EPOCH` |
//! | [`timestamp`] | the form of `issued_at` that `verify` accepts (TRUSTED) |
//!
//! RFC 8785 canonical JSON and SHA-256 live in [`crate::canonical`] (re-exported
//! here as [`canonical`] and [`sha256_hex`]); issuing (check, falsify, sign)
//! is orchestration, in [`crate::pipeline::certify`].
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

mod advised;
pub mod attest;
pub mod body;
pub mod evidence;
pub mod export;
pub mod key_id;
pub mod keys;
pub mod model;
pub mod obligations;
pub mod policy;
pub mod sign;
pub mod time;
pub mod timestamp;
pub mod verify;

pub use crate::canonical::{self, sha256_hex};
pub use model::{
    CertificateBody, CertificateVerdict, FalsificationRecord, ObligationRecord, ObligationVerdict,
};
pub use sign::sign;
pub use verify::{
    verify_text, NoWitnessChecker, Proof, Rejection, Verified, WitnessChecker, WitnessOutcome,
};
