//! Tampered variants of a valid certificate, each with the verdict
//! `verify` must reach on it (issue 7, `certificates/tampered/`).
//!
//! Not part of the trusted path: this is test tooling that makes the
//! adversarial inputs. [`variants`] takes the text of a certificate that
//! verifies and returns, for each kind of tampering, the edited text and the
//! [`Rejection::code`] it must be rejected with (or that it must still
//! verify, for the pretty-printed and key-reordered copies). The edits need
//! no secret key: "another key" re-signs with a fixed, publicly derived
//! throw-away key ([`other_key`]). Run it on a file with
//! `cargo run --example tamper -- CERT.json OUTDIR [--pubkey PUB.pem]`,
//! which also writes [`EXPECTED_FILE`] (file → expected outcome) so that a
//! test can check a committed directory with [`check_dir`].
//!
//! [`Rejection::code`]: tubecert::cert::verify::Rejection::code
//!
//! Test tooling (`tests/support/`), not part of the shipped library: included
//! with `#[path]` by the tests and examples that need it.

#![allow(dead_code)]

use std::path::Path;

use ed25519_dalek::SigningKey;
use serde_json::Value;

use tubecert::cert::keys::key_id;
use tubecert::cert::model::canonical_sha256;
use tubecert::cert::sign::{sign_value, to_file_text};

/// What `verify` must do with a variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expect {
    /// Accept it (same content, other layout).
    Verifies,
    /// Reject it with this [`tubecert::cert::verify::Rejection::code`].
    Rejected(&'static str),
}

impl Expect {
    /// `verifies` or the rejection code (the manifest's `expect` field).
    pub fn as_str(self) -> &'static str {
        match self {
            Expect::Verifies => "verifies",
            Expect::Rejected(code) => code,
        }
    }
}

/// One tampered (or merely reformatted) certificate.
#[derive(Debug, Clone)]
pub struct Variant {
    /// File stem, e.g. `verdict-flipped`.
    pub name: &'static str,
    /// What was done.
    pub description: String,
    /// The certificate text.
    pub text: String,
    /// What `verify` must do with it.
    pub expect: Expect,
}

/// Why the variants could not be made.
#[derive(Debug, thiserror::Error)]
pub enum TamperError {
    /// The input is not JSON.
    #[error("the input is not JSON: {0}")]
    NotJson(String),
    /// The input lacks a part that a variant edits.
    #[error("the input has no {0}: is it a tubecert certificate with tubes and obligations?")]
    Missing(&'static str),
    /// Re-signing failed.
    #[error("re-signing failed: {0}")]
    Sign(#[from] tubecert::cert::sign::SignError),
    /// Writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
}

/// The throw-away "another key": its seed is the SHA-256 of a fixed
/// public string, so the tampered files are reproducible. It is not secret
/// and must never sign anything real.
pub fn other_key() -> SigningKey {
    use sha2::{Digest, Sha256};
    let seed: [u8; 32] =
        Sha256::digest(b"tubecert tamper tooling: another key (public, test only)").into();
    SigningKey::from_bytes(&seed)
}

fn get_mut<'a>(
    v: &'a mut Value,
    pointer: &str,
    what: &'static str,
) -> Result<&'a mut Value, TamperError> {
    v.pointer_mut(pointer).ok_or(TamperError::Missing(what))
}

fn body_of(cert: &Value) -> Value {
    let mut body = cert.clone();
    if let Value::Object(m) = &mut body {
        m.remove("signature");
    }
    body
}

fn rehash(cert: &mut Value, part: &str) -> Result<(), TamperError> {
    let content = cert
        .pointer(&format!("/{part}/content"))
        .ok_or(TamperError::Missing("embedded content"))?;
    let h = canonical_sha256(content).map_err(|e| TamperError::NotJson(e.to_string()))?;
    *get_mut(cert, &format!("/{part}/sha256"), "embedded sha256")? = Value::String(h);
    Ok(())
}

/// A copy of `cert` whose value at `pointer` (`what`, for the error) is
/// replaced by `f` of it.
fn edited(
    cert: &Value,
    pointer: &str,
    what: &'static str,
    f: impl FnOnce(&Value) -> Result<Value, TamperError>,
) -> Result<Value, TamperError> {
    let mut c = cert.clone();
    let x = get_mut(&mut c, pointer, what)?;
    *x = f(x)?;
    Ok(c)
}

/// The number of `x` (`what`, for the error).
fn number(x: &Value, what: &'static str) -> Result<f64, TamperError> {
    x.as_f64().ok_or(TamperError::Missing(what))
}

/// A variant whose text is `value` as a certificate file.
fn variant(name: &'static str, description: &str, value: &Value, expect: Expect) -> Variant {
    Variant {
        name,
        description: description.to_string(),
        text: to_file_text(value),
        expect,
    }
}

/// The tampered variants of `text` (a certificate that verifies), in a fixed
/// order. See the module documentation.
pub fn variants(text: &str) -> Result<Vec<Variant>, TamperError> {
    let cert =
        tubecert::json::parse_strict(text).map_err(|e| TamperError::NotJson(e.to_string()))?;
    let mut out = Vec::new();
    const COEFF: &str = "/plan/content/tubes/0/segments/0/lower/0/0";

    // A tube coefficient moved outwards by 0.25, the plan hash left alone.
    let mut c = edited(&cert, COEFF, "tube coefficient", |x| {
        Ok(Value::from(number(x, "numeric tube coefficient")? - 0.25))
    })?;
    out.push(variant(
        "tube-coefficient-edited",
        "plan: tubes[0].segments[0].lower[0][0] decreased by 0.25, plan.sha256 kept",
        &c,
        Expect::Rejected("plan-hash-mismatch"),
    ));
    // The same with the plan hash recomputed: only the signature catches it.
    rehash(&mut c, "plan")?;
    out.push(variant(
        "tube-coefficient-edited-rehashed",
        "plan: tubes[0].segments[0].lower[0][0] decreased by 0.25, plan.sha256 recomputed",
        &c,
        Expect::Rejected("bad-signature"),
    ));

    // Another scenario (renamed, redescribed) with its own correct hash.
    let mut c = cert.clone();
    *get_mut(&mut c, "/scenario/content/name", "scenario name")? =
        Value::String("swapped-scenario".into());
    *get_mut(
        &mut c,
        "/scenario/content/description",
        "scenario description",
    )? = Value::String("a different scenario swapped in".into());
    rehash(&mut c, "scenario")?;
    out.push(variant(
        "scenario-swapped",
        "scenario.content replaced by another scenario, scenario.sha256 recomputed",
        &c,
        // The plan is matched to the scenario only after the signature
        // holds (issue 12: no content-proportional work before it).
        Expect::Rejected("bad-signature"),
    ));

    // One obligation removed.
    let mut c = cert.clone();
    let obligations = get_mut(&mut c, "/obligations", "obligations")?
        .as_array_mut()
        .ok_or(TamperError::Missing("obligations array"))?;
    if obligations.is_empty() {
        return Err(TamperError::Missing("obligation"));
    }
    obligations.remove(0);
    out.push(variant(
        "obligation-removed",
        "obligations[0] deleted",
        &c,
        Expect::Rejected("bad-signature"),
    ));

    // v3: an agent dropped from a bulk record, the signature kept.
    let mut c = cert.clone();
    let bulk = c["obligations"]
        .as_array_mut()
        .and_then(|obs| obs.iter_mut().find(|o| o["kind"] == "bulk"));
    if let Some(agents) = bulk.and_then(|o| o["agents"].as_array_mut()) {
        agents.pop();
        out.push(variant(
            "bulk-agent-removed",
            "the last agent dropped from the first bulk record (its obligation held by nothing)",
            &c,
            Expect::Rejected("bad-signature"),
        ));
    }

    // v3: the bound campaign's plan hash replaced, the signature kept.
    let mut c = cert.clone();
    if let Some(h) = c.pointer_mut("/falsification/campaign/plan_sha256") {
        *h = Value::String("0".repeat(64));
        out.push(variant(
            "campaign-plan-hash-edited",
            "falsification.campaign.plan_sha256 replaced (a campaign of another plan)",
            &c,
            Expect::Rejected("bad-signature"),
        ));
    }

    // The verdict flipped.
    let c = edited(&cert, "/verdict", "verdict", |v| {
        let flipped = if v == "certified" {
            "refuted"
        } else {
            "certified"
        };
        Ok(Value::String(flipped.into()))
    })?;
    out.push(variant(
        "verdict-flipped",
        "verdict flipped (certified <-> refuted), the signature kept",
        &c,
        Expect::Rejected("bad-signature"),
    ));

    // Re-signed by a key that is not given to verify.
    let other = other_key();
    let c = sign_value(&body_of(&cert), &other)?;
    out.push(variant(
        "other-key",
        "body re-signed by a throw-away key that is not given to verify",
        &c,
        Expect::Rejected("unknown-key"),
    ));

    // The genuine signature, but key_id naming another key.
    let c = edited(&cert, "/signature/key_id", "signature.key_id", |_| {
        Ok(Value::String(key_id(&other.verifying_key())))
    })?;
    out.push(variant(
        "key-id-edited",
        "signature.key_id replaced by the id of another key, signature kept",
        &c,
        Expect::Rejected("key-id-mismatch"),
    ));

    // The signature truncated by its last 4 base64 characters (64 -> 63 bytes).
    let c = edited(&cert, "/signature/value", "signature.value", |s| {
        let t = s
            .as_str()
            .ok_or(TamperError::Missing("signature.value string"))?;
        Ok(Value::String(t[..t.len().saturating_sub(4)].to_string()))
    })?;
    out.push(variant(
        "signature-truncated",
        "signature.value cut short by 4 base64 characters",
        &c,
        Expect::Rejected("malformed-signature"),
    ));

    // Another algorithm named.
    let c = edited(&cert, "/signature/alg", "signature.alg", |_| {
        Ok(Value::String("rsa-pss".into()))
    })?;
    out.push(variant(
        "signature-alg-changed",
        "signature.alg changed to rsa-pss",
        &c,
        Expect::Rejected("unsupported-algorithm"),
    ));

    // An unknown field.
    let c = edited(&cert, "/tool", "tool", |t| {
        let mut t = t.clone();
        t.as_object_mut()
            .ok_or(TamperError::Missing("tool object"))?
            .insert("comment".into(), Value::String("an extra field".into()));
        Ok(t)
    })?;
    out.push(variant(
        "unknown-field",
        "tool.comment added",
        &c,
        Expect::Rejected("unknown-field"),
    ));

    // A duplicated key: a second top-level "verdict" before the genuine one.
    let recorded = cert
        .get("verdict")
        .and_then(Value::as_str)
        .unwrap_or("certified");
    let other_verdict = if recorded == "certified" {
        "refuted"
    } else {
        "certified"
    };
    let pretty = to_file_text(&cert);
    let dup = match pretty.strip_prefix("{\n") {
        Some(rest) => format!("{{\n  \"verdict\": \"{other_verdict}\",\n{rest}"),
        None => return Err(TamperError::Missing("top-level object")),
    };
    out.push(Variant {
        name: "duplicate-key",
        description: format!(
            "a second top-level \"verdict\": \"{other_verdict}\" inserted before the genuine one"
        ),
        text: dup,
        expect: Expect::Rejected("duplicate-key"),
    });

    // A number rewritten to the nearest other double (one ulp up).
    let c = edited(
        &cert,
        "/scenario/content/arena/hi/0",
        "scenario arena",
        |x| Ok(Value::from(number(x, "numeric arena bound")?.next_up())),
    )?;
    out.push(variant(
        "number-nearest-float",
        "scenario.content.arena.hi[0] rewritten to the next double up",
        &c,
        Expect::Rejected("scenario-hash-mismatch"),
    ));

    // The format version changed.
    let c = edited(&cert, "/format", "format", |_| {
        Ok(Value::String("tubecert-certificate/v99".into()))
    })?;
    out.push(variant(
        "format-changed",
        "format changed to tubecert-certificate/v99",
        &c,
        Expect::Rejected("bad-format"),
    ));

    // Same content, other layouts: these must verify.
    let mut indented = Vec::new();
    {
        use serde::Serialize as _;
        let fmt = serde_json::ser::PrettyFormatter::with_indent(b"\t");
        let mut ser = serde_json::Serializer::with_formatter(&mut indented, fmt);
        cert.serialize(&mut ser)
            .expect("writing JSON to memory cannot fail");
    }
    out.push(Variant {
        name: "pretty-printed",
        description: "re-indented with tabs (same content)".into(),
        text: String::from_utf8(indented).expect("serde_json writes UTF-8"),
        expect: Expect::Verifies,
    });
    let mut reordered = String::new();
    write_reversed(&mut reordered, &cert);
    reordered.push('\n');
    out.push(Variant {
        name: "key-reordered",
        description: "every object's members in reverse order, no whitespace (same content)".into(),
        text: reordered,
        expect: Expect::Verifies,
    });
    Ok(out)
}

/// Compact JSON with every object's members in reverse key order.
fn write_reversed(out: &mut String, v: &Value) {
    match v {
        Value::Object(m) => {
            out.push('{');
            let members: Vec<(&String, &Value)> = m.iter().rev().collect();
            for (i, (k, v)) in members.into_iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(k.clone()).to_string());
                out.push(':');
                write_reversed(out, v);
            }
            out.push('}');
        }
        Value::Array(a) => {
            out.push('[');
            for (i, v) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_reversed(out, v);
            }
            out.push(']');
        }
        other => out.push_str(&other.to_string()),
    }
}

/// The error of reading or writing `path`.
fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> TamperError {
    let path = path.display().to_string();
    move |source| TamperError::Io { path, source }
}

/// Name of the expectations file [`write_variants`] writes next to the
/// variants (not `.json`, so that `verify DIR/*.json` does not pick it up).
pub const EXPECTED_FILE: &str = "expected.tsv";

/// Writes each variant as `dir/NAME.json` and the expectations file
/// `dir/expected.tsv`: one line per variant, `FILE<TAB>EXPECT<TAB>DESCRIPTION`,
/// `EXPECT` being `verifies` or a rejection code.
pub fn write_variants(dir: &Path, variants: &[Variant]) -> Result<(), TamperError> {
    std::fs::create_dir_all(dir).map_err(io_error(dir))?;
    let mut expected = String::from(
        "# file\texpect (verifies or the tubecert verify rejection code)\tdescription\n",
    );
    for v in variants {
        let file = format!("{}.json", v.name);
        let path = dir.join(&file);
        std::fs::write(&path, &v.text).map_err(io_error(&path))?;
        expected.push_str(&format!(
            "{file}\t{}\t{}\n",
            v.expect.as_str(),
            v.description.replace(['\t', '\n'], " ")
        ));
    }
    let path = dir.join(EXPECTED_FILE);
    std::fs::write(&path, expected).map_err(io_error(&path))?;
    Ok(())
}

/// One line of a checked directory: the file, what was expected, what
/// `verify` said (`verifies` or the rejection code).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Checked {
    /// File name inside the directory.
    pub file: String,
    /// From `expected.tsv`.
    pub expected: String,
    /// What verification gave.
    pub got: String,
}

impl Checked {
    /// Whether the outcome is the expected one.
    pub fn ok(&self) -> bool {
        self.expected == self.got
    }
}

/// Verifies every file listed in `dir/expected.tsv` with `keys` and
/// `checker` (for a test over a committed `certificates/tampered/`).
pub fn check_dir(
    dir: &Path,
    keys: &[ed25519_dalek::VerifyingKey],
    checker: &dyn tubecert::cert::verify::WitnessChecker,
) -> Result<Vec<Checked>, TamperError> {
    let list = dir.join(EXPECTED_FILE);
    let text = std::fs::read_to_string(&list).map_err(io_error(&list))?;
    let mut out = Vec::new();
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let mut cols = line.split('\t');
        let (Some(file), Some(expected)) = (cols.next(), cols.next()) else {
            return Err(TamperError::Missing(
                "FILE<TAB>EXPECT columns in expected.tsv",
            ));
        };
        let path = dir.join(file);
        let cert = std::fs::read_to_string(&path).map_err(io_error(&path))?;
        let got = match tubecert::cert::verify::verify_text(&cert, keys, checker) {
            Ok(_) => "verifies".to_string(),
            Err(r) => r.code().to_string(),
        };
        out.push(Checked {
            file: file.to_string(),
            expected: expected.to_string(),
            got,
        });
    }
    Ok(out)
}
