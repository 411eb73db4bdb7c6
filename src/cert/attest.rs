//! Attestations: a certificate as an in-toto Statement v1 in a DSSE
//! envelope, for supply-chain tooling (in-toto, SLSA verifiers, policy
//! engines) that reads attestations rather than tubecert certificates.
//!
//! ```text
//! { "payloadType": "application/vnd.in-toto+json",
//!   "payload": base64(statement),
//!   "signatures": [ { "keyid": "SHA256:<hex of the DER SPKI>", "sig": base64(Ed25519(PAE)) } ] }
//!
//! statement = { "_type": "https://in-toto.io/Statement/v1",
//!   "subject": [ { "name": "scenario/<name>", "digest": { "sha256": scenario.sha256 } },
//!                { "name": "plan/<name>",     "digest": { "sha256": plan.sha256 } } ],
//!   "predicateType": "https://tubecert.dev/attestation/certificate/v1",
//!   "predicate": <the certificate: its body members and its `signature`> }
//! ```
//!
//! - The subjects' digests are the SHA-256 of the RFC 8785 canonical JSON of
//!   the embedded scenario and plan (`tubecert extract` writes those exact
//!   bytes, so `sha256sum` of the extracted files gives them).
//! - The predicate is the certificate body; its own `signature` member is
//!   kept, so an extracted predicate still verifies as a certificate.
//! - The DSSE signature is Ed25519, with the certificate's key, over
//!   `PAE(payloadType, payload) = "DSSEv1" SP len(type) SP type SP
//!   len(payload) SP payload` (lengths in ASCII decimal), as the DSSE
//!   protocol defines; `keyid` is the SPKI fingerprint
//!   ([`super::keys::spki_key_id`]), a hint only.
//! - The payload is the canonical JSON of the statement.
//!
//! [`open`] (used by `tubecert verify`) checks the envelope against the
//! given keys only, then the statement's type, predicate type and subjects
//! against the certificate; the certificate itself then goes through
//! [`super::verify::verify_text`] like any certificate file, and must be
//! signed by the same key as the envelope.

use base64::Engine as _;
use ed25519_dalek::{Signature, Signer as _, SigningKey, VerifyingKey};
use serde_json::{json, Value};

use super::keys::spki_key_id;

/// DSSE `payloadType` of in-toto statements.
pub const PAYLOAD_TYPE: &str = "application/vnd.in-toto+json";
/// in-toto Statement v1 `_type`.
pub const STATEMENT_TYPE: &str = "https://in-toto.io/Statement/v1";
/// The predicate type of tubecert certificates.
pub const PREDICATE_TYPE: &str = "https://tubecert.dev/attestation/certificate/v1";

/// Why an envelope could not be written or opened.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AttestError {
    /// The envelope is not DSSE JSON of the expected shape.
    #[error("not a DSSE envelope: {0}")]
    Malformed(String),
    /// The payload type is not in-toto's.
    #[error("payloadType is {0:?}, not {PAYLOAD_TYPE:?}")]
    PayloadType(String),
    /// No signature verifies under a given key.
    #[error("no envelope signature verifies under the given keys")]
    BadSignature,
    /// The statement is not a tubecert certificate statement.
    #[error("statement: {0}")]
    Statement(String),
    /// The envelope verifies under one key, and the certificate inside it
    /// names another signer.
    #[error("the envelope is signed by {envelope}, but the certificate inside it names the signer {certificate}{given}: an attestation's certificate must be signed by the envelope's key")]
    SignerMismatch {
        /// The key id of the key the envelope verified under.
        envelope: String,
        /// The certificate's recorded `signature.key_id`.
        certificate: String,
        /// ` (a key also given to verify)` when it is one, else empty.
        given: String,
    },
}

impl AttestError {
    /// A stable machine-readable name.
    pub fn code(&self) -> &'static str {
        match self {
            AttestError::Malformed(_) => "malformed-envelope",
            AttestError::PayloadType(_) => "envelope-payload-type",
            AttestError::BadSignature => "envelope-bad-signature",
            AttestError::Statement(_) => "envelope-statement",
            AttestError::SignerMismatch { .. } => "envelope-signer-mismatch",
        }
    }
}

/// DSSE's pre-authentication encoding.
pub fn pae(payload_type: &str, payload: &[u8]) -> Vec<u8> {
    let mut out = format!(
        "DSSEv1 {} {payload_type} {} ",
        payload_type.len(),
        payload.len()
    )
    .into_bytes();
    out.extend_from_slice(payload);
    out
}

fn digest_of(cert: &Value, what: &str) -> Result<String, AttestError> {
    cert.pointer(&format!("/{what}/sha256"))
        .and_then(Value::as_str)
        .map(str::to_string)
        .ok_or_else(|| AttestError::Statement(format!("the certificate has no {what}.sha256")))
}

fn subjects(cert: &Value) -> Result<Value, AttestError> {
    let name = cert
        .pointer("/scenario/content/name")
        .and_then(Value::as_str)
        .unwrap_or("scenario");
    Ok(json!([
        { "name": format!("scenario/{name}"), "digest": { "sha256": digest_of(cert, "scenario")? } },
        { "name": format!("plan/{name}"), "digest": { "sha256": digest_of(cert, "plan")? } },
    ]))
}

/// The in-toto statement of a signed certificate.
pub fn statement(certificate: &Value) -> Result<Value, AttestError> {
    Ok(json!({
        "_type": STATEMENT_TYPE,
        "subject": subjects(certificate)?,
        "predicateType": PREDICATE_TYPE,
        "predicate": certificate,
    }))
}

/// The DSSE envelope (file text, pretty JSON and a newline) of a signed
/// certificate, signed with `key`.
pub fn envelope(certificate: &Value, key: &SigningKey) -> Result<String, AttestError> {
    let st = statement(certificate)?;
    let payload = super::canonical::to_canonical_bytes(&st)
        .map_err(|e| AttestError::Statement(format!("no canonical form: {e}")))?;
    let sig = key.sign(&pae(PAYLOAD_TYPE, &payload));
    let b64 = base64::engine::general_purpose::STANDARD;
    let env = json!({
        "payloadType": PAYLOAD_TYPE,
        "payload": b64.encode(&payload),
        "signatures": [ { "keyid": spki_key_id(&key.verifying_key()), "sig": b64.encode(sig.to_bytes()) } ],
    });
    let mut s = serde_json::to_string_pretty(&env).expect("JSON serialises");
    s.push('\n');
    Ok(s)
}

/// Whether JSON text is an object with the envelope's members
/// (`payloadType` and `signatures`), found by skipping over the text without building
/// anything: a certificate is not read twice as a tree.
pub fn looks_like_envelope(text: &str) -> bool {
    #[derive(serde::Deserialize)]
    struct Probe {
        #[serde(rename = "payloadType")]
        payload_type: Option<serde::de::IgnoredAny>,
        signatures: Option<serde::de::IgnoredAny>,
    }
    serde_json::from_str::<Probe>(text)
        .is_ok_and(|p| p.payload_type.is_some() && p.signatures.is_some())
}

/// An opened envelope: the key that signed it and the certificate text.
#[derive(Debug, Clone)]
pub struct Opened {
    /// The given key whose signature verified.
    pub key: VerifyingKey,
    /// The predicate, the certificate, as JSON text (for `verify_text`).
    pub certificate: String,
}

/// Most signatures an envelope may carry (one a signer; `attest` writes
/// one). Each is tried against every given key, and an Ed25519 check hashes
/// the whole payload, so their number bounds the work done before a
/// signature holds: a forged 63 MB envelope of 64 well-formed signatures
/// took 6.4 s of CPU a key, of 8 about 1.2–1.5 s (some 0.1 s a signature).
pub const MAX_SIGNATURES: usize = 8;

/// Checks the envelope text against the given keys only, and its statement
/// against its certificate (see the module documentation). The envelope is
/// read without a tree (its members as text, at most [`MAX_SIGNATURES`]
/// signatures), so a forged one costs its size, not a tree of it; only the
/// authentic statement is read as values.
pub fn open(envelope: &str, keys: &[VerifyingKey]) -> Result<Opened, AttestError> {
    use serde_json::value::RawValue;
    // Names and messages from the file, made safe for a terminal.
    let bad = |m: &str| AttestError::Malformed(crate::term::sanitize(m));
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Raw<'a> {
        #[serde(rename = "payloadType", borrow, default)]
        payload_type: Option<&'a RawValue>,
        #[serde(borrow, default)]
        payload: Option<&'a RawValue>,
        #[serde(borrow, default)]
        signatures: Option<&'a RawValue>,
    }
    #[derive(serde::Deserialize)]
    struct Signatures<'a>(#[serde(borrow, deserialize_with = "signature_list")] Vec<&'a RawValue>);
    fn signature_list<'de, D: serde::Deserializer<'de>>(
        d: D,
    ) -> Result<Vec<&'de RawValue>, D::Error> {
        crate::input::bounded_vec(d, MAX_SIGNATURES, |n| {
            format!("{n} signatures exceed the limit {MAX_SIGNATURES}")
        })
    }
    #[derive(serde::Deserialize)]
    struct Entry<'a> {
        #[serde(borrow)]
        sig: Option<&'a RawValue>,
    }
    let string = |raw: Option<&RawValue>| -> Option<String> {
        raw.and_then(|r| serde_json::from_str::<String>(r.get()).ok())
    };
    // (serde reads a struct from an array too)
    if !envelope.trim_start().starts_with('{') {
        return Err(bad("not a JSON object"));
    }
    let raw: Raw = serde_json::from_str(envelope)
        .map_err(|e| bad(&crate::json::message_without_position(&e)))?;
    let ptype = string(raw.payload_type).ok_or_else(|| bad("payloadType must be a string"))?;
    if ptype != PAYLOAD_TYPE {
        return Err(AttestError::PayloadType(crate::term::sanitize(&ptype)));
    }
    let b64 = base64::engine::general_purpose::STANDARD;
    let payload = string(raw.payload)
        .ok_or_else(|| bad("payload must be a string"))
        .and_then(|p| {
            b64.decode(p)
                .map_err(|e| bad(&format!("payload is not base64: {e}")))
        })?;
    let list = raw.signatures.filter(|r| r.get().starts_with('['));
    let sigs = match list.map(|r| serde_json::from_str::<Signatures>(r.get())) {
        Some(Ok(Signatures(list))) if !list.is_empty() => list,
        // An array of any items fails only for its length.
        Some(Err(e)) => {
            let e = crate::json::message_without_position(&e);
            return Err(bad(&format!("signatures: {e}")));
        }
        _ => return Err(bad("signatures must be a non-empty array")),
    };
    let signed = pae(&ptype, &payload);
    let mut signer = None;
    'outer: for s in sigs {
        let sig = string(
            serde_json::from_str::<Entry>(s.get())
                .ok()
                .and_then(|e| e.sig),
        );
        let Some(sig) = sig else {
            return Err(bad("a signature has no `sig` string"));
        };
        let Ok(bytes) = b64.decode(sig) else {
            continue;
        };
        let Ok(sig) = Signature::from_slice(&bytes) else {
            continue;
        };
        for k in keys {
            if k.verify_strict(&signed, &sig).is_ok() {
                signer = Some(*k);
                break 'outer;
            }
        }
    }
    let key = signer.ok_or(AttestError::BadSignature)?;
    let text = std::str::from_utf8(&payload)
        .map_err(|_| AttestError::Statement("payload is not UTF-8".into()))?;
    let st = crate::json::parse_strict(text)
        .map_err(|e| AttestError::Statement(format!("payload is not JSON: {e}")))?;
    let field = |k: &str| {
        st.get(k)
            .ok_or_else(|| AttestError::Statement(format!("no {k}")))
    };
    if field("_type")? != STATEMENT_TYPE {
        return Err(AttestError::Statement(format!(
            "_type is {}, not {STATEMENT_TYPE}",
            field("_type")?
        )));
    }
    if field("predicateType")? != PREDICATE_TYPE {
        return Err(AttestError::Statement(format!(
            "predicateType is {}, not {PREDICATE_TYPE}",
            field("predicateType")?
        )));
    }
    let cert = field("predicate")?;
    if *field("subject")? != subjects(cert)? {
        return Err(AttestError::Statement(
            "the subjects do not name the certificate's scenario and plan digests".into(),
        ));
    }
    // Said here, by name: the certificate's own check would only find that
    // the envelope's key did not sign it.
    let recorded = cert.pointer("/signature/key_id").and_then(Value::as_str);
    if let Some(recorded) = recorded.filter(|r| *r != super::keys::key_id(&key)) {
        let given = keys.iter().any(|k| super::keys::key_id(k) == recorded);
        return Err(AttestError::SignerMismatch {
            envelope: super::keys::key_id(&key),
            certificate: crate::term::sanitize(&crate::term::truncate(recorded, 100)),
            given: if given {
                " (a key also given to verify)".into()
            } else {
                String::new()
            },
        });
    }
    Ok(Opened {
        key,
        certificate: serde_json::to_string(cert).expect("JSON serialises"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pae_matches_the_dsse_definition() {
        // The DSSE protocol's own example.
        assert_eq!(
            pae("http://example.com/HelloWorld", b"hello world"),
            b"DSSEv1 29 http://example.com/HelloWorld 11 hello world".to_vec()
        );
    }

    fn cert() -> Value {
        json!({ "scenario": { "sha256": "aa", "content": { "name": "s" } },
                "plan": { "sha256": "bb", "content": {} }, "signature": {} })
    }

    #[test]
    fn round_trip_and_tampering() {
        let key = SigningKey::from_bytes(&[7; 32]);
        let text = envelope(&cert(), &key).unwrap();
        let env: Value = serde_json::from_str(&text).unwrap();
        let o = open(&text, &[key.verifying_key()]).unwrap();
        assert_eq!(
            serde_json::from_str::<Value>(&o.certificate).unwrap(),
            cert()
        );
        // Another key.
        let other = SigningKey::from_bytes(&[8; 32]).verifying_key();
        assert!(matches!(
            open(&text, &[other]),
            Err(AttestError::BadSignature)
        ));
        // A changed payload.
        let mut t = env.clone();
        let b64 = base64::engine::general_purpose::STANDARD;
        let mut p = b64.decode(t["payload"].as_str().unwrap()).unwrap();
        let i = p.iter().position(|&b| b == b'a').unwrap();
        p[i] = b'c';
        t["payload"] = Value::String(b64.encode(&p));
        assert!(matches!(
            open(&t.to_string(), &[key.verifying_key()]),
            Err(AttestError::BadSignature)
        ));
        // A certificate that names another signer than the envelope's key.
        let mut c = cert();
        let k2 = SigningKey::from_bytes(&[9; 32]);
        c["signature"] = json!({ "key_id": super::super::keys::key_id(&key.verifying_key()) });
        let text2 = envelope(&c, &k2).unwrap();
        let e = open(&text2, &[key.verifying_key(), k2.verifying_key()]).unwrap_err();
        assert_eq!(e.code(), "envelope-signer-mismatch");
        let m = e.to_string();
        assert!(
            m.contains(&format!(
                "signed by {}",
                super::super::keys::key_id(&k2.verifying_key())
            )) && m.contains(&format!(
                "names the signer {} (a key also given to verify)",
                super::super::keys::key_id(&key.verifying_key())
            )),
            "{m}"
        );
        // Another payload type.
        let mut t = env.clone();
        t["payloadType"] = json!("application/json");
        assert!(matches!(
            open(&t.to_string(), &[key.verifying_key()]),
            Err(AttestError::PayloadType(_))
        ));
    }

    #[test]
    fn forged_envelopes_are_refused_with_what_is_wrong() {
        let key = SigningKey::from_bytes(&[7; 32]);
        let keys = [key.verifying_key()];
        let env: Value = serde_json::from_str(&envelope(&cert(), &key).unwrap()).unwrap();
        let with = |k: &str, v: Value| {
            let mut e = env.clone();
            e[k] = v;
            e.to_string()
        };
        let sig = env["signatures"][0].clone();
        let malformed = |text: &str| match open(text, &keys) {
            Err(AttestError::Malformed(m)) => m,
            other => panic!("{other:?}"),
        };
        assert_eq!(malformed("[1]"), "not a JSON object");
        assert_eq!(
            malformed(&with("payloadType", json!(3))),
            "payloadType must be a string"
        );
        assert_eq!(
            malformed(&with("payload", json!("not base64!"))),
            "payload is not base64: Invalid symbol 32, offset 3."
        );
        for v in [json!([]), json!({}), json!("x")] {
            assert_eq!(
                malformed(&with("signatures", v)),
                "signatures must be a non-empty array"
            );
        }
        assert_eq!(
            malformed(&with("signatures", json!([{ "keyid": "k" }]))),
            "a signature has no `sig` string"
        );
        // More signatures than the limit: refused before any is tried.
        let many = with(
            "signatures",
            Value::Array(vec![sig.clone(); MAX_SIGNATURES + 1]),
        );
        assert_eq!(
            malformed(&many),
            "signatures: 9 signatures exceed the limit 8"
        );
        // The limit itself is read, and the good signature found last.
        let mut list = vec![json!({ "sig": "AAAA" }); MAX_SIGNATURES - 1];
        list.push(sig);
        assert!(open(&with("signatures", Value::Array(list)), &keys).is_ok());
        // An unknown member, named safely for a terminal.
        let m = malformed(&with("\u{1b}[2Kverified", json!(1)));
        assert!(m.starts_with("unknown field `\\u{1b}[2Kverified`"), "{m}");
    }
}
