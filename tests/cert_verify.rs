//! Signing and verification of certificates: round trip, every tampering
//! rejected for its own reason, layout independence, and the property that
//! any change to any value of a body is rejected.

#[path = "cert_common/mod.rs"]
mod common;
#[path = "../examples/support/fleet.rs"]
mod fleet;

use serde_json::Value;
use tubecert::cert::export::signed_bytes;
use tubecert::cert::model::{CertificateVerdict, ObligationVerdict};
use tubecert::cert::verify::{
    verify_text, NoWitnessChecker, Proof, Rejection, WitnessChecker, WitnessOutcome,
};
use tubecert::cert::{canonical, ObligationRecord};

#[path = "support/tamper.rs"]
mod tamper;
use tubecert::{Plan, Scenario};

fn verify(text: &str) -> Result<tubecert::cert::Verified, Rejection> {
    verify_text(text, &[common::key(1).verifying_key()], &NoWitnessChecker)
}

fn code(r: Result<tubecert::cert::Verified, Rejection>) -> &'static str {
    match r {
        Ok(_) => "verifies",
        Err(e) => e.code(),
    }
}

/// A body as the bytes that are signed: `verify` returns the body read from
/// them, so it equals the signed body as canonical JSON (where `1.0` and `1`
/// are one number), not necessarily as a tree of `Value`s.
fn signed_form(body: &tubecert::cert::model::CertificateBody) -> String {
    tubecert::canonical::to_canonical_string(&body.to_json_value()).expect("canonical")
}

/// What `verify` proved was signed: the body it returns, with the embedded
/// documents (which it leaves `null`) put back from the re-loaded scenario
/// and plan, whose normal form it proved to be the signed content.
fn verified_form(v: &tubecert::cert::Verified) -> String {
    let mut body = v.body.clone();
    assert!(body.scenario.content.is_null() && body.plan.content.is_null());
    body.scenario.content = v.scenario.to_json_value();
    body.plan.content = v.plan.to_json_value();
    signed_form(&body)
}

#[test]
fn sign_then_verify_round_trip() {
    let body = common::body();
    assert_eq!(body.verdict, CertificateVerdict::Certified);
    let text = common::certificate_text(&body, &common::key(1));
    let v = verify(&text).expect("a fresh certificate verifies");
    assert_eq!(verified_form(&v), signed_form(&body));
    assert_eq!(v.scenario, common::scenario());
    assert_eq!(v.plan, common::plan(&v.scenario));
    assert_eq!(
        v.key_id,
        tubecert::cert::keys::key_id(&common::key(1).verifying_key())
    );
    assert!(matches!(v.witnesses, WitnessOutcome::NotRechecked { .. }));
    // The seed above 2^53 survives exactly.
    assert_eq!(v.body.falsification.seed, 12_345_678_901_234_567_890);
}

#[test]
fn same_inputs_and_key_give_identical_bytes() {
    let a = common::certificate_text(&common::body(), &common::key(1));
    let b = common::certificate_text(&common::body(), &common::key(1));
    assert_eq!(a, b);
}

#[test]
fn verify_accepts_any_of_several_given_keys() {
    let text = common::certificate_text(&common::body(), &common::key(2));
    let keys = [
        common::key(1).verifying_key(),
        common::key(2).verifying_key(),
    ];
    assert!(verify_text(&text, &keys, &NoWitnessChecker).is_ok());
}

#[test]
fn signature_by_a_key_not_given_is_rejected() {
    let text = common::certificate_text(&common::body(), &common::key(2));
    let err = verify(&text).unwrap_err();
    assert_eq!(err.code(), "unknown-key", "{err}");
    assert!(err.to_string().contains("not given to verify"), "{err}");
}

#[test]
fn truncated_signature_is_rejected() {
    let mut cert: Value =
        serde_json::from_str(&common::certificate_text(&common::body(), &common::key(1))).unwrap();
    let s = cert["signature"]["value"].as_str().unwrap().to_string();
    // 2 = just the `==` padding: unpadded base64 is not accepted either.
    for cut in [1, 2, 4, s.len() - 4, s.len()] {
        cert["signature"]["value"] = Value::String(s[..s.len() - cut].to_string());
        let err = verify(&cert.to_string()).unwrap_err();
        assert_eq!(err.code(), "malformed-signature", "cut {cut}: {err}");
    }
}

#[test]
fn signature_of_another_body_is_bad_signature() {
    // A genuine signature by the given key, but over a different body.
    let other = common::body_with(ObligationVerdict::Certified, {
        let mut f = common::falsification();
        f.cases = 65;
        f
    });
    let good: Value =
        serde_json::from_str(&common::certificate_text(&common::body(), &common::key(1))).unwrap();
    let mut moved: Value =
        serde_json::from_str(&common::certificate_text(&other, &common::key(1))).unwrap();
    moved["signature"] = good["signature"].clone();
    let err = verify(&moved.to_string()).unwrap_err();
    assert_eq!(err.code(), "bad-signature", "{err}");
}

#[test]
fn duplicated_key_is_rejected() {
    let text = common::certificate_text(&common::body(), &common::key(1));
    let dup = text.replacen(
        "\"issued_at\":",
        "\"issued_at\": \"2020-01-01T00:00:00Z\",\n  \"issued_at\":",
        1,
    );
    assert_ne!(dup, text);
    match verify(&dup) {
        Err(Rejection::DuplicateKey { key, path }) => {
            assert_eq!(key, "issued_at");
            assert_eq!(path, "");
        }
        other => panic!("expected a duplicate-key rejection, got {other:?}"),
    }
}

#[test]
fn unknown_fields_are_rejected_with_their_path() {
    let cert: Value =
        serde_json::from_str(&common::certificate_text(&common::body(), &common::key(1))).unwrap();
    for (pointer, path) in [
        ("", "extra"),
        ("/tool", "tool.extra"),
        ("/signature", "signature.extra"),
        ("/falsification", "falsification.extra"),
        ("/obligations/3", "obligations[3].extra"),
        ("/scenario", "scenario.extra"),
    ] {
        let mut c = cert.clone();
        c.pointer_mut(pointer)
            .unwrap()
            .as_object_mut()
            .unwrap()
            .insert("extra".into(), Value::Bool(true));
        match verify(&c.to_string()) {
            Err(Rejection::UnknownField { path: p }) => assert_eq!(p, path),
            other => panic!("{pointer}: expected unknown-field, got {other:?}"),
        }
    }
}

#[test]
fn pretty_printed_and_reordered_copies_verify() {
    let text = common::certificate_text(&common::body(), &common::key(1));
    let value: Value = serde_json::from_str(&text).unwrap();
    let compact = serde_json::to_string(&value).unwrap();
    assert!(verify(&compact).is_ok());
    let variants = tamper::variants(&text).expect("variants");
    for name in ["pretty-printed", "key-reordered"] {
        let v = variants
            .iter()
            .find(|v| v.name == name)
            .expect("variant exists");
        assert_ne!(v.text, text);
        assert!(
            verify(&v.text).is_ok(),
            "{name}: {:?}",
            verify(&v.text).err()
        );
        assert_eq!(
            signed_bytes(&v.text).unwrap(),
            signed_bytes(&text).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn signed_bytes_are_the_canonical_body() {
    let body = common::body();
    let text = common::certificate_text(&body, &common::key(1));
    let want = canonical::to_canonical_bytes(&body.to_json_value()).unwrap();
    assert_eq!(signed_bytes(&text).unwrap(), want);
    // And they are what the signature is over.
    use base64::Engine as _;
    let cert: Value = serde_json::from_str(&text).unwrap();
    let sig = base64::engine::general_purpose::STANDARD
        .decode(cert["signature"]["value"].as_str().unwrap())
        .unwrap();
    let sig = ed25519_dalek::Signature::from_slice(&sig).unwrap();
    common::key(1)
        .verifying_key()
        .verify_strict(&want, &sig)
        .expect("signature over the canonical body");
    // Canonical: sorted keys, no whitespace.
    let s = String::from_utf8(want).unwrap();
    assert!(
        s.starts_with(
            "{\"checker\":{\"settings\":{\"conflict_resolution\":0.01,\"max_depth\":40,\"max_slabs\":100000,\"max_work\":250000000,\"min_slab\":1e-9,\"total_work_per_unit\":1000000}},"
        ),
        "{s}"
    );
    assert!(!s.contains('\n'));
}

#[test]
fn every_tampered_variant_gets_its_own_reason() {
    let text = common::certificate_text(&common::body(), &common::key(1));
    let variants = tamper::variants(&text).expect("variants");
    assert!(variants.len() >= 12, "{} variants", variants.len());
    let mut rejected_codes = std::collections::BTreeSet::new();
    for v in &variants {
        let got = code(verify(&v.text));
        assert_eq!(got, v.expect.as_str(), "{}: {}", v.name, v.description);
        if got != "verifies" {
            rejected_codes.insert(got);
        }
    }
    // At least ten different reasons among the tampered ones.
    assert!(rejected_codes.len() >= 10, "{rejected_codes:?}");
}

#[test]
fn tamper_variants_written_to_disk_match_their_expectations() {
    let text = common::certificate_text(&common::body(), &common::key(1));
    let dir = std::env::temp_dir().join(format!("tubecert-tamper-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    tamper::write_variants(&dir, &tamper::variants(&text).unwrap()).unwrap();
    let checked =
        tamper::check_dir(&dir, &[common::key(1).verifying_key()], &NoWitnessChecker).unwrap();
    assert!(checked.len() >= 12);
    for c in &checked {
        assert!(c.ok(), "{c:?}");
    }
    // The check can fail: with another key, nothing verifies as expected.
    let wrong =
        tamper::check_dir(&dir, &[common::key(9).verifying_key()], &NoWitnessChecker).unwrap();
    assert!(wrong.iter().any(|c| !c.ok()));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn refuted_and_falsified_certificates_are_authentic_with_their_verdict() {
    let refuted = common::body_with(ObligationVerdict::Refuted, common::falsification());
    assert_eq!(refuted.verdict, CertificateVerdict::Refuted);
    let v = verify(&common::certificate_text(&refuted, &common::key(1))).expect("authentic");
    assert_eq!(v.body.verdict, CertificateVerdict::Refuted);

    let mut f = common::falsification();
    f.failed = 2;
    f.counterexamples = vec![
        serde_json::json!({"agent": "south", "t": 3.5}),
        serde_json::json!({"agent": "north"}),
    ];
    for a in &mut f.agents {
        a["failures"] = serde_json::json!(1);
    }
    let falsified = common::body_with(ObligationVerdict::Certified, f);
    assert_eq!(falsified.verdict, CertificateVerdict::Falsified);
    assert!(verify(&common::certificate_text(&falsified, &common::key(1))).is_ok());

    let inconclusive = common::body_with(ObligationVerdict::Inconclusive, common::falsification());
    assert_eq!(inconclusive.verdict, CertificateVerdict::Inconclusive);
    assert!(verify(&common::certificate_text(&inconclusive, &common::key(1))).is_ok());
}

#[test]
fn signed_but_inconsistent_records_are_rejected() {
    // A producer bug signed with the genuine key: the verdict does not follow.
    let mut body = common::body_with(ObligationVerdict::Refuted, common::falsification());
    body.verdict = CertificateVerdict::Certified;
    let err = verify(&common::certificate_text(&body, &common::key(1))).unwrap_err();
    assert_eq!(err.code(), "inconsistent", "{err}");

    let mut body = common::body();
    body.falsification.failed = 1; // but no counterexample
    body.verdict = CertificateVerdict::Falsified;
    let err = verify(&common::certificate_text(&body, &common::key(1))).unwrap_err();
    assert_eq!(err.code(), "inconsistent", "{err}");

    let mut body = common::body();
    body.obligations[1].id = body.obligations[0].id.clone();
    let err = verify(&common::certificate_text(&body, &common::key(1))).unwrap_err();
    assert!(err.to_string().contains("appears twice"), "{err}");

    let mut body = common::body();
    body.obligations[0].agents = vec!["nobody".into()];
    let err = verify(&common::certificate_text(&body, &common::key(1))).unwrap_err();
    assert!(err.to_string().contains("no agent \"nobody\""), "{err}");

    let mut body = common::body();
    body.issued_at = "yesterday".into();
    let err = verify(&common::certificate_text(&body, &common::key(1))).unwrap_err();
    assert!(err.to_string().contains("issued_at"), "{err}");
}

#[test]
fn evidence_checks_are_the_checkers_hook_and_can_only_refuse() {
    // A campaign whose counts do not add up: evidence, not proof. Every
    // checker the commands pass refuses it; a checker with the trait's
    // default hook (here a closure) leaves it to the caller.
    let mut body = common::body();
    body.falsification.cases += 1;
    let text = common::certificate_text(&body, &common::key(1));
    let err = verify(&text).unwrap_err();
    assert_eq!(err.code(), "inconsistent", "{err}");
    assert!(err.to_string().contains("add up"), "{err}");
    let keys = [common::key(1).verifying_key()];
    let bare = |_: Proof<'_>| Ok(WitnessOutcome::Rechecked);
    let v = verify_text(&text, &keys, &bare).expect("the proof's checks pass");
    assert_eq!(v.body.falsification.cases, body.falsification.cases);
    // the hook cannot accept what the trusted checks refuse
    let mut body = common::body();
    body.obligations[1].id = body.obligations[0].id.clone();
    let text = common::certificate_text(&body, &common::key(1));
    assert_eq!(
        verify_text(&text, &keys, &bare).unwrap_err().code(),
        "inconsistent"
    );
}

#[test]
fn certificate_for_another_scenario_is_rejected_by_hash() {
    // A signed certificate whose plan is for another scenario cannot be built…
    let s = common::scenario();
    let mut other = s.clone();
    other.name = "another".into();
    let p = common::plan(&other);
    let err = tubecert::cert::CertificateBody::new(
        &s,
        &p,
        Value::Null,
        vec![],
        vec![],
        tubecert::cert::FalsificationRecord::none(0),
        "2023-11-14T22:13:20Z".into(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("another scenario"), "{err}");
    // …and an embedded scenario swapped after signing is caught.
    let text = common::certificate_text(&common::body(), &common::key(1));
    let mut cert: Value = serde_json::from_str(&text).unwrap();
    cert["scenario"]["content"] = other.to_json_value();
    assert_eq!(
        verify(&cert.to_string()).unwrap_err().code(),
        "scenario-hash-mismatch"
    );
    cert["scenario"]["sha256"] = Value::String(other.canonical_sha256());
    // The plan is matched to the scenario only once the signature holds
    // (no content-proportional work before it), so this is the signature.
    assert_eq!(
        verify(&cert.to_string()).unwrap_err().code(),
        "bad-signature"
    );
}

#[test]
fn non_normal_scenario_content_is_rejected() {
    // Drop an explicit default (priority) from the embedded scenario and
    // re-hash and re-sign: it re-validates, but to a different normal form.
    let body = common::body();
    let mut v = body.to_json_value();
    v["scenario"]["content"]["agents"][0]
        .as_object_mut()
        .unwrap()
        .remove("priority");
    let h = tubecert::cert::model::canonical_sha256(&v["scenario"]["content"]).unwrap();
    v["scenario"]["sha256"] = Value::String(h);
    let signed = tubecert::cert::sign::sign_value(&v, &common::key(1)).unwrap();
    let err = verify(&signed.to_string()).unwrap_err();
    assert_eq!(err.code(), "inconsistent", "{err}");
    assert!(err.to_string().contains("normal form"), "{err}");
}

#[test]
fn the_witness_checker_is_consulted_last_and_its_rejection_stands() {
    struct Refuse;
    impl WitnessChecker for Refuse {
        fn recheck(&self, proof: Proof<'_>) -> Result<WitnessOutcome, Rejection> {
            assert_eq!(proof.scenario.name, "cert-test-pair");
            assert_eq!(proof.plan.tubes.len(), 2);
            Err(Rejection::WitnessRejected {
                obligation: proof.obligations[0].id.clone(),
                detail: "slab [0, 10]: no separating dimension".into(),
            })
        }
    }
    struct Accept;
    impl WitnessChecker for Accept {
        fn recheck(&self, _: Proof<'_>) -> Result<WitnessOutcome, Rejection> {
            Ok(WitnessOutcome::Rechecked)
        }
    }
    let text = common::certificate_text(&common::body(), &common::key(1));
    let keys = [common::key(1).verifying_key()];
    let err = verify_text(&text, &keys, &Refuse).unwrap_err();
    assert_eq!(err.code(), "witness-rejected");
    assert!(err.to_string().contains("wellformed/south"), "{err}");
    assert_eq!(
        verify_text(&text, &keys, &Accept).unwrap().witnesses,
        WitnessOutcome::Rechecked
    );
    // A closure plugs in as well.
    let seen = std::cell::Cell::new(0);
    let closure = |proof: Proof<'_>| {
        seen.set(proof.obligations.len());
        Ok(WitnessOutcome::Rechecked)
    };
    assert!(verify_text(&text, &keys, &closure).is_ok());
    assert_eq!(seen.get(), 11);
    // Not consulted for a certificate signed by an unknown key.
    let other = common::certificate_text(&common::body(), &common::key(5));
    assert_eq!(
        verify_text(&other, &keys, &Refuse).unwrap_err().code(),
        "unknown-key"
    );
}

/// A single-point change: JSON pointer of the changed value, what was done,
/// and the new value.
struct Mutation {
    pointer: String,
    what: String,
    new: Value,
}

/// RFC 6901 escaping of one pointer segment.
fn escape(k: &str) -> String {
    k.replace('~', "~0").replace('/', "~1")
}

/// Every single-point change of a body value: each number to the next
/// double up, each bool flipped, each string edited, each null replaced,
/// each array element deleted and one appended, each object member deleted
/// and one added.
fn mutations(v: &Value, pointer: String, out: &mut Vec<Mutation>) {
    let mut at = |what: String, new: Value| {
        out.push(Mutation {
            pointer: pointer.clone(),
            what,
            new,
        })
    };
    match v {
        Value::Number(n) => {
            let x = n.as_f64().expect("finite");
            at("next float".into(), Value::from(x.next_up()));
        }
        Value::Bool(b) => at("flipped".into(), Value::Bool(!b)),
        Value::String(s) => {
            at("appended".into(), Value::String(format!("{s}x")));
            if !s.is_empty() {
                let mut t: Vec<char> = s.chars().collect();
                t[0] = if t[0] == 'a' { 'b' } else { 'a' };
                at("first char".into(), Value::String(t.into_iter().collect()));
            }
        }
        Value::Null => at("null to false".into(), Value::Bool(false)),
        Value::Array(a) => {
            for i in 0..a.len() {
                let mut b = a.clone();
                b.remove(i);
                at(format!("element {i} deleted"), Value::Array(b));
            }
            let mut b = a.clone();
            b.push(a.last().cloned().unwrap_or(Value::Null));
            at("element appended".into(), Value::Array(b));
            for (i, e) in a.iter().enumerate() {
                mutations(e, format!("{pointer}/{i}"), out);
            }
        }
        Value::Object(m) => {
            for k in m.keys() {
                let mut b = m.clone();
                b.remove(k);
                at(format!("member {k:?} deleted"), Value::Object(b));
            }
            let mut b = m.clone();
            b.insert("zz_added".into(), Value::from(1));
            at("member added".into(), Value::Object(b));
            for (k, e) in m {
                mutations(e, format!("{pointer}/{}", escape(k)), out);
            }
        }
    }
}

/// `cert` with the body change `m` applied (the signature kept).
fn apply(cert: &Value, m: &Mutation) -> Value {
    if m.pointer.is_empty() {
        let mut n = m.new.clone();
        n.as_object_mut()
            .unwrap()
            .insert("signature".into(), cert["signature"].clone());
        n
    } else {
        let mut c = cert.clone();
        *c.pointer_mut(&m.pointer)
            .expect("the pointer was built from this tree") = m.new.clone();
        c
    }
}

fn body_mutations(cert: &Value) -> Vec<Mutation> {
    let mut body = cert.clone();
    body.as_object_mut().unwrap().remove("signature");
    let mut muts = Vec::new();
    mutations(&body, String::new(), &mut muts);
    muts
}

#[test]
fn property_any_change_to_any_body_value_is_rejected() {
    let text = common::certificate_text(&common::body(), &common::key(1));
    let cert: Value = serde_json::from_str(&text).unwrap();
    let muts = body_mutations(&cert);
    assert!(muts.len() > 300, "only {} mutations", muts.len());
    let keys = [common::key(1).verifying_key()];
    let mut reasons = std::collections::BTreeMap::<&str, usize>::new();
    for m in &muts {
        let c = apply(&cert, m);
        let pretty = serde_json::to_string_pretty(&c).unwrap();
        match verify_text(&pretty, &keys, &NoWitnessChecker) {
            Ok(_) => panic!("accepted a changed body: {} {}", m.pointer, m.what),
            Err(e) => *reasons.entry(e.code()).or_default() += 1,
        }
    }
    eprintln!("{} mutations, rejected as {reasons:?}", muts.len());
    // The signature is what catches edits of free-form parts.
    assert!(
        reasons.get("bad-signature").copied().unwrap_or(0) > 50,
        "{reasons:?}"
    );
}

mod random_bodies {
    use super::*;
    use proptest::prelude::*;

    /// Arbitrary JSON for the free-form parts: any Unicode strings (keys
    /// too, so `/`, `~` and `:` occur), any finite doubles (including -0,
    /// subnormals, huge and tiny exponents), exact integers.
    fn json_leaf() -> impl Strategy<Value = Value> {
        prop_oneof![
            Just(Value::Null),
            any::<bool>().prop_map(Value::Bool),
            (-(1i64 << 53)..(1i64 << 53)).prop_map(Value::from),
            any::<f64>()
                .prop_filter("finite", |x| x.is_finite())
                .prop_map(Value::from),
            ".{0,12}".prop_map(Value::String),
        ]
    }

    fn json_tree() -> impl Strategy<Value = Value> {
        json_leaf().prop_recursive(3, 24, 4, |inner| {
            prop_oneof![
                prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
                prop::collection::btree_map("[a-z/~:]{0,3}|.{0,6}", inner, 0..4)
                    .prop_map(|m| Value::Object(m.into_iter().collect())),
            ]
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

        #[test]
        fn random_free_form_parts_verify_in_any_layout_and_any_change_is_rejected(
            witness in json_tree(),
            detail in json_tree(),
            pick in any::<prop::sample::Index>(),
        ) {
            // (Checker settings are no longer free-form: they are read
            // strictly, see `checker_settings_are_read_strictly`.)
            let mut body = common::body();
            body.obligations[2].witness = witness;
            body.obligations[5].detail = detail;
            let text = common::certificate_text(&body, &common::key(1));
            let v = verify(&text).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(verified_form(&v), signed_form(&body));
            for variant in tamper::variants(&text).unwrap() {
                if variant.expect == tamper::Expect::Verifies {
                    prop_assert!(verify(&variant.text).is_ok(), "{}", variant.name);
                }
            }
            // One random single-point change anywhere in the body, the
            // random parts included.
            let cert: Value = serde_json::from_str(&text).unwrap();
            let muts = body_mutations(&cert);
            let m = &muts[pick.index(muts.len())];
            let c = apply(&cert, m);
            prop_assert!(verify(&c.to_string()).is_err(), "accepted: {} {}", m.pointer, m.what);
        }
    }
}

/// The strings of a JSON array, sorted.
fn sorted_strings(list: &Value) -> Vec<&str> {
    let mut v: Vec<&str> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    v.sort();
    v
}

/// The member names of a JSON object, sorted (as `Value` keeps them).
fn member_names(object: &Value) -> Vec<&str> {
    let mut v: Vec<&str> = object
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    v.sort();
    v
}

#[test]
fn schema_lists_exactly_the_certificate_members() {
    let schema: Value =
        serde_json::from_str(tubecert::cert::model::SCHEMA).expect("the schema is JSON");
    let cert: Value =
        serde_json::from_str(&common::certificate_text(&common::body(), &common::key(1))).unwrap();
    assert_eq!(sorted_strings(&schema["required"]), member_names(&cert));
    for part in ["falsification", "signature", "tool", "checker"] {
        let req = sorted_strings(&schema["properties"][part]["required"]);
        // Optional members the schema lists (signature.spki_sha256, absent
        // in older certificates) are present but not required.
        let mut got = member_names(&cert[part]);
        got.retain(|k| !(part == "signature" && *k == "spki_sha256"));
        assert_eq!(req, got, "{part}");
        for k in cert[part].as_object().unwrap().keys() {
            assert!(
                schema["properties"][part]["properties"].get(k).is_some(),
                "{part}.{k}"
            );
        }
    }
}

/// The certificate schema's shared definitions are the same as in the
/// schemas of the outputs they come from (`check`, `falsify`, counterexample
/// files), so the certificate cannot drift from what the checker and the
/// falsifier write.
#[test]
fn certificate_schema_shares_the_output_definitions() {
    let read = |text: &str| -> Value { serde_json::from_str(text).expect("the schema is JSON") };
    let cert = read(tubecert::cert::model::SCHEMA);
    let check = read(include_str!("../schemas/check.schema.json"));
    let falsify = read(include_str!("../schemas/falsify.schema.json"));
    let cx = read(include_str!("../schemas/counterexample.schema.json"));
    let defs = &cert["$defs"];
    for name in ["bound", "box", "side", "witness", "sep"] {
        assert_eq!(defs[name], check["$defs"][name], "$defs/{name}");
    }
    assert_eq!(defs["falsify_agent"], falsify["$defs"]["agent"]);
    let ob = &check["$defs"]["obligation"]["properties"];
    for member in ["window", "slabs", "counterexample", "unresolved"] {
        assert_eq!(
            defs["detail"]["properties"][member], ob[member],
            "detail.{member}"
        );
    }
    for (k, v) in cx.as_object().unwrap() {
        if !k.starts_with('$') && k != "title" && k != "description" {
            assert_eq!(&defs["counterexample"][k], v, "counterexample.{k}");
        }
    }
    // Nothing left untyped: the members the issue named have a definition.
    let props = &cert["properties"];
    assert_eq!(
        props["checker"]["properties"]["settings"]["$ref"],
        "#/$defs/settings"
    );
    assert_eq!(props["side_conditions"]["items"]["$ref"], "#/$defs/side");
    assert_eq!(
        props["falsification"]["properties"]["agents"]["items"]["$ref"],
        "#/$defs/falsify_agent"
    );
    let recorded = serde_json::to_value(tubecert::check::Settings::default()).unwrap();
    assert_eq!(
        sorted_strings(&defs["settings"]["required"]),
        member_names(&recorded),
        "checker settings members"
    );
}

#[test]
fn non_normal_plan_content_is_rejected() {
    // An explicit `"negotiation": null` loads as no negotiation, which
    // re-serialises without the member: not the bytes that were hashed.
    let mut v = common::body().to_json_value();
    v["plan"]["content"]
        .as_object_mut()
        .unwrap()
        .insert("negotiation".into(), Value::Null);
    let h = tubecert::cert::model::canonical_sha256(&v["plan"]["content"]).unwrap();
    v["plan"]["sha256"] = Value::String(h);
    let signed = tubecert::cert::sign::sign_value(&v, &common::key(1)).unwrap();
    let err = verify(&signed.to_string()).unwrap_err();
    assert_eq!(err.code(), "inconsistent", "{err}");
    assert!(
        err.to_string()
            .contains("plan.content is not in normal form"),
        "{err}"
    );
}

#[test]
fn every_repository_scenario_round_trips_through_a_certificate() {
    // The verifier re-validates the embedded normalised scenario: that must
    // work for every scenario shape we ship (boxes, balls, hulls, all
    // dynamics models), not only the test one.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let s =
            tubecert::scenario::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let tubes = s
            .agents
            .iter()
            .map(|a| {
                let seg = tubecert::Segment::new(
                    0.0,
                    s.horizon,
                    a.start.lo.iter().map(|&x| vec![x]).collect(),
                    a.start.hi.iter().map(|&x| vec![x]).collect(),
                )
                .unwrap();
                tubecert::Tube::new(a.name.clone(), vec![seg]).unwrap()
            })
            .collect();
        let p = Plan::new(s.name.clone(), Some(s.canonical_sha256()), tubes, None).unwrap();
        // Side conditions as the trusted kernel computes them (verify
        // recomputes and compares them).
        let side: Vec<Value> = s
            .agents
            .iter()
            .map(|a| {
                serde_json::to_value(tubecert::check::side_conditions(
                    a,
                    p.tube(&a.name).unwrap(),
                    &s,
                ))
                .unwrap()
            })
            .collect();
        let body = tubecert::cert::CertificateBody::new(
            &s,
            &p,
            serde_json::to_value(tubecert::check::Settings::default()).unwrap(),
            s.agents
                .iter()
                .map(|a| ObligationRecord {
                    id: format!("start/{}", a.name),
                    kind: "start".into(),
                    agents: vec![a.name.clone()],
                    verdict: ObligationVerdict::Certified,
                    detail: Value::Null,
                    witness: Value::Null,
                })
                .collect(),
            side,
            tubecert::cert::FalsificationRecord::none(7),
            "2023-11-14T22:13:20Z".into(),
        )
        .unwrap();
        let text = common::certificate_text(&body, &common::key(1));
        let v = verify(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(v.scenario, s, "{}", path.display());
        n += 1;
    }
    assert!(n >= 4, "only {n} scenarios found");
}

#[test]
fn checker_settings_are_read_strictly() {
    for (settings, code) in [
        (serde_json::json!(null), "bad-field"),
        (
            serde_json::json!({"max_depth": 40, "min_slab": 1e-9, "max_slabs": 100000,
            "max_work": 250000000, "conflict_resolution": 0.01, "shortcut": true}),
            "unknown-field",
        ),
        // v2 records the work budget: missing, negative, fractional or not a
        // number is a rejection naming the member, never a default
        (
            serde_json::json!({"max_depth": 40, "min_slab": 1e-9, "max_slabs": 100000,
            "conflict_resolution": 0.01}),
            "bad-field",
        ),
        (
            serde_json::json!({"max_depth": 40, "min_slab": 1e-9, "max_slabs": 100000,
            "max_work": -1, "conflict_resolution": 0.01}),
            "bad-field",
        ),
        (
            serde_json::json!({"max_depth": 40, "min_slab": 1e-9, "max_slabs": 100000,
            "max_work": 1.5, "conflict_resolution": 0.01}),
            "bad-field",
        ),
        (
            serde_json::json!({"max_depth": 40, "min_slab": 1e-9, "max_slabs": 100000,
            "max_work": "250000000", "conflict_resolution": 0.01}),
            "bad-field",
        ),
        (
            serde_json::json!({"max_depth": 40, "min_slab": 1e-9}),
            "bad-field",
        ),
        (
            serde_json::json!({"max_depth": 40, "min_slab": -1.0, "max_slabs": 100000,
            "conflict_resolution": 0.01}),
            "bad-field",
        ),
    ] {
        let mut body = common::body();
        body.checker.settings = settings.clone();
        let text = common::certificate_text(&body, &common::key(1));
        assert_eq!(verify(&text).unwrap_err().code(), code, "{settings}");
        // `--full` reads the same settings the same way: no silent default.
        assert_eq!(
            tubecert::cert::export::recorded_settings(&text)
                .unwrap_err()
                .code(),
            code
        );
    }
    let text = common::certificate_text(&common::body(), &common::key(1));
    // v3 records every setting, the whole check's budget included
    assert_eq!(
        tubecert::cert::export::recorded_settings(&text).unwrap(),
        tubecert::check::Settings::default()
    );
}

#[test]
fn v1_settings_have_no_work_budget_and_re_derive_without_one() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("certificates/v1");
    let text = std::fs::read_to_string(dir.join("head-on-swap.json")).unwrap();
    let s = tubecert::cert::export::recorded_settings(&text).unwrap();
    assert_eq!(s.max_work, u64::MAX, "v1 checkers had no work limit");
    assert_eq!(s.max_slabs, tubecert::check::Settings::default().max_slabs);
    assert_eq!(
        s.total_work_per_unit,
        Some(tubecert::check::DEFAULT_TOTAL_WORK_PER_UNIT),
        "no whole-check budget recorded: re-derived under the default one, so verify --full is bounded"
    );
    // one that records a budget (a v1-layout body written by today's
    // checker) is re-derived with exactly that budget; other members stay
    // strict
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["checker"]["settings"]["max_work"] = serde_json::json!(1);
    let s = tubecert::cert::export::recorded_settings(&v.to_string()).unwrap();
    assert_eq!(s.max_work, 1);
    v["checker"]["settings"]["max_work"] = serde_json::json!(-1);
    let e = tubecert::cert::export::recorded_settings(&v.to_string()).unwrap_err();
    assert_eq!(e.code(), "bad-field", "{e}");
    v["checker"]["settings"]["shortcut"] = serde_json::json!(true);
    v["checker"]["settings"]["max_work"] = serde_json::json!(1);
    let e = tubecert::cert::export::recorded_settings(&v.to_string()).unwrap_err();
    assert_eq!(e.code(), "unknown-field", "{e}");
}

#[test]
fn verify_full_re_derives_with_exactly_the_recorded_work_budget() {
    use tubecert::cert::obligations::FullRecheck;
    // a plan checked with no work at all: every slab-searched obligation is
    // inconclusive, and the certificate records max_work = 0
    let s = common::scenario();
    let p = common::plan(&s);
    let settings = tubecert::check::Settings {
        max_work: 0,
        ..tubecert::check::Settings::default()
    };
    let report = tubecert::check::check(&s, &p, &settings).unwrap();
    assert!(report
        .results
        .iter()
        .any(|r| matches!(r.verdict, tubecert::check::Verdict::Inconclusive(_))));
    let mut body = common::body();
    body.checker.settings = serde_json::to_value(&report.settings).unwrap();
    body.obligations = tubecert::cert::obligations::records(&report);
    body.verdict = body.derived_verdict();
    assert_eq!(body.verdict, CertificateVerdict::Inconclusive);
    let text = common::certificate_text(&body, &common::key(1));
    let keys = [common::key(1).verifying_key()];
    let full = |text: &str| {
        let settings = tubecert::cert::export::recorded_settings(text).unwrap();
        verify_text(text, &keys, &FullRecheck { settings })
    };
    let v = full(&text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(v.settings.max_work, 0);
    // the same records re-signed with the default budget: re-derived with
    // that budget the obligations are certified, not inconclusive
    body.checker.settings = serde_json::to_value(tubecert::check::Settings::default()).unwrap();
    let text = common::certificate_text(&body, &common::key(1));
    assert_eq!(full(&text).unwrap_err().code(), "witness-rejected");
}

#[test]
fn a_witness_without_canonical_form_is_a_signing_error_not_a_panic() {
    let mut body = common::body();
    body.obligations[0].witness = serde_json::json!({ "count": u64::MAX });
    let err = tubecert::cert::sign(&body, &common::key(1)).unwrap_err();
    assert!(
        matches!(err, tubecert::cert::sign::SignError::NotCanonical(_)),
        "{err}"
    );
}

#[test]
fn wrongly_typed_members_name_their_path() {
    let cert: Value =
        serde_json::from_str(&common::certificate_text(&common::body(), &common::key(1))).unwrap();
    for (pointer, new, path) in [
        ("/falsification/seed", Value::from(5), "falsification.seed"),
        (
            "/falsification/cases",
            Value::from(-1),
            "falsification.cases",
        ),
        (
            "/obligations/0/verdict",
            Value::from("safe"),
            "obligations[0].verdict",
        ),
        ("/signature/key_id", Value::from(7), "signature.key_id"),
        ("/verdict", Value::Null, "verdict"),
    ] {
        let mut c = cert.clone();
        *c.pointer_mut(pointer).unwrap() = new;
        match verify(&c.to_string()) {
            Err(Rejection::BadField { path: p, .. }) => assert_eq!(p, path, "{pointer}"),
            other => panic!("{pointer}: expected bad-field, got {other:?}"),
        }
    }
    let mut c = cert.clone();
    c.as_object_mut().unwrap().remove("plan");
    match verify(&c.to_string()) {
        Err(Rejection::BadField { detail, .. }) => {
            assert!(detail.contains("missing field `plan`"), "{detail}")
        }
        other => panic!("expected bad-field, got {other:?}"),
    }
    let mut c = cert;
    c.as_object_mut().unwrap().remove("signature");
    assert_eq!(
        verify(&c.to_string()).unwrap_err().code(),
        "missing-signature"
    );
    assert_eq!(verify("[1, 2]").unwrap_err().code(), "bad-format");
    assert_eq!(verify("{\"a\": 1} x").unwrap_err().code(), "syntax");
}

/// A v2 certificate of a real check (pairs in bulk), signed with test key 1,
/// for the `bulk_*` tamper tests; its scenario has candidate pairs.
fn bulk_certificate() -> (Value, Scenario) {
    let golden = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/certificates/v1/example1-four-agents.json"
    ))
    .expect("v1 fixture");
    let v = verify_text(&golden, &[], &NoWitnessChecker).err();
    assert!(v.is_some(), "no key given: the fixture cannot verify");
    let cert: Value = serde_json::from_str(&golden).expect("json");
    let text = serde_json::to_string(&cert["scenario"]["content"]).expect("json");
    let scenario =
        tubecert::scenario::from_str(&text, tubecert::scenario::Syntax::Json).expect("scenario");
    let plan = Plan::from_json_value(cert["plan"]["content"].clone()).expect("plan");
    let settings = tubecert::check::Settings::default();
    let report = tubecert::check::check(&scenario, &plan, &settings).expect("checks");
    let body = fleet::certificate_body(&scenario, &plan, &settings, &report);
    assert_eq!(body.format, "tubecert-certificate/v3");
    (
        tubecert::cert::sign(&body, &common::key(1)).expect("signs"),
        scenario,
    )
}

fn trusted(cert: &Value) -> Result<tubecert::cert::Verified, Rejection> {
    verify_text(
        &tubecert::cert::sign::to_file_text(cert),
        &[common::key(1).verifying_key()],
        &tubecert::cert::obligations::TrustedWitnessChecker,
    )
}

/// Re-derives the verdict from the records and re-signs with test key 1, so
/// only the witness checker can object.
fn resign(cert: &Value) -> Value {
    let mut body = cert.clone();
    body.as_object_mut().expect("object").remove("signature");
    let records: Vec<ObligationRecord> =
        serde_json::from_value(body["obligations"].clone()).expect("records");
    let f = serde_json::from_value(body["falsification"].clone()).expect("falsification");
    let sides: Vec<Value> =
        serde_json::from_value(body["side_conditions"].clone()).expect("side conditions");
    body["verdict"] = serde_json::to_value(tubecert::cert::model::derive_verdict_v2(
        &records, &sides, &f,
    ))
    .expect("verdict");
    let body: tubecert::cert::model::CertificateBody = serde_json::from_value(body).expect("body");
    tubecert::cert::sign(&body, &common::key(1)).expect("signs")
}

fn obligations_mut(cert: &mut Value) -> &mut Vec<Value> {
    cert["obligations"].as_array_mut().expect("array")
}

fn witness_rejected(r: Result<tubecert::cert::Verified, Rejection>, what: &str) -> String {
    match r {
        Err(e @ Rejection::WitnessRejected { .. }) => e.to_string(),
        Err(e) => panic!("{what}: rejected for another reason: {e}"),
        Ok(_) => panic!("{what}: accepted"),
    }
}

#[test]
fn bulk_certificate_verifies_with_candidates_only() {
    let (cert, scenario) = bulk_certificate();
    trusted(&cert).expect("the v2 certificate verifies");
    let records = cert["obligations"].as_array().expect("array");
    let n = scenario.agents.len();
    let pairs = records.iter().filter(|r| r["kind"] == "pair").count();
    let bulk: Vec<&Value> = records
        .iter()
        .filter(|r| r["id"] == "pairs/broad")
        .collect();
    assert_eq!(bulk.len(), 1);
    let w = &bulk[0]["witness"];
    assert_eq!(w["by"], "sweep");
    assert_eq!(w["candidates"].as_u64(), Some(pairs as u64));
    assert_eq!(
        w["pairs"].as_u64().unwrap() + pairs as u64,
        (n * (n - 1) / 2) as u64
    );
    assert!(pairs >= 1, "the scenario has candidate pairs");
    assert!(w["pairs"].as_u64().unwrap() >= 1, "and pairs in bulk");
}

#[test]
fn bulk_removing_a_candidate_record_is_rejected() {
    let (mut cert, _) = bulk_certificate();
    let obs = obligations_mut(&mut cert);
    let i = obs
        .iter()
        .position(|r| r["kind"] == "pair")
        .expect("a candidate");
    let id = obs[i]["id"].as_str().unwrap().to_string();
    obs.remove(i);
    let msg = witness_rejected(trusted(&resign(&cert)), "candidate removed");
    assert!(msg.contains(&id), "{msg}");
}

#[test]
fn bulk_record_for_a_pair_that_is_no_candidate_is_rejected() {
    let (mut cert, scenario) = bulk_certificate();
    let names: Vec<String> = scenario.agents.iter().map(|a| a.name.clone()).collect();
    let obs = obligations_mut(&mut cert);
    let have: Vec<String> = obs
        .iter()
        .map(|r| r["id"].as_str().unwrap().to_string())
        .collect();
    let mut extra = None;
    for i in 0..names.len() {
        for j in i + 1..names.len() {
            let id = format!("pair/{}/{}", names[i], names[j]);
            if !have.contains(&id) && extra.is_none() {
                extra = Some((id, names[i].clone(), names[j].clone()));
            }
        }
    }
    let (id, a, b) = extra.expect("a pair in bulk");
    let template = obs
        .iter()
        .find(|r| r["kind"] == "pair")
        .expect("pair")
        .clone();
    let mut rec = template;
    rec["id"] = Value::String(id);
    rec["agents"] = serde_json::json!([a, b]);
    rec["witness"] = serde_json::json!({"by": "broad-phase"});
    obs.push(rec);
    witness_rejected(trusted(&resign(&cert)), "extra pair record");
}

#[test]
fn bulk_witness_counts_and_piece_length_are_bound() {
    let (cert, _) = bulk_certificate();
    let bulk_index = cert["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .position(|r| r["id"] == "pairs/broad")
        .unwrap();
    for (field, value) in [
        ("pieces", serde_json::json!(1)),
        ("candidates", serde_json::json!(0)),
        ("pairs", serde_json::json!(6)),
        ("max_piece", serde_json::json!(1000.0)),
        ("max_piece", serde_json::json!(-1.0)),
        ("max_piece", serde_json::json!(0.0)),
    ] {
        let mut c = cert.clone();
        obligations_mut(&mut c)[bulk_index]["witness"][field] = value.clone();
        witness_rejected(trusted(&resign(&c)), &format!("{field} = {value}"));
    }
    // not certified, or certified by another witness
    let mut c = cert.clone();
    obligations_mut(&mut c)[bulk_index]["witness"] = serde_json::json!({"by": "broad-phase"});
    witness_rejected(trusted(&resign(&c)), "broad-phase witness for pairs/broad");
    let mut c = cert.clone();
    let rec = &mut obligations_mut(&mut c)[bulk_index];
    rec["verdict"] = Value::String("inconclusive".into());
    rec["witness"] = Value::Null;
    rec["detail"]["unresolved"] =
        serde_json::json!({"t0": 0.0, "t1": 1.0, "pieces": [[0.0, 1.0]], "count": 1});
    witness_rejected(trusted(&resign(&c)), "inconclusive pairs/broad");
}

#[test]
fn bulk_dropping_an_agent_is_rejected() {
    let (cert, scenario) = bulk_certificate();
    let gone = scenario.agents[0].name.clone();
    // the agent's own records removed
    let mut c = cert.clone();
    obligations_mut(&mut c).retain(|r| r["agents"] != serde_json::json!([gone.clone()]));
    witness_rejected(trusted(&resign(&c)), "agent's records dropped");
    // the agent dropped from pairs/broad's agents
    let mut c = cert.clone();
    for r in obligations_mut(&mut c) {
        if r["id"] == "pairs/broad" {
            r["agents"]
                .as_array_mut()
                .unwrap()
                .retain(|a| *a != Value::String(gone.clone()));
        }
    }
    witness_rejected(trusted(&resign(&c)), "agent dropped from pairs/broad");
}

#[test]
fn bulk_a_tube_moved_into_another_is_rejected_after_rehashing() {
    // Move every coefficient of one tube of a pair in bulk onto the other
    // tube: their boxes now meet, so the pair is a candidate without a record.
    let (cert, scenario) = bulk_certificate();
    let records = cert["obligations"].as_array().unwrap();
    let names: Vec<String> = scenario.agents.iter().map(|a| a.name.clone()).collect();
    let mut bulk_pair = None;
    for i in 0..names.len() {
        for j in i + 1..names.len() {
            let id = format!("pair/{}/{}", names[i], names[j]);
            if bulk_pair.is_none() && !records.iter().any(|r| r["id"] == id.as_str()) {
                bulk_pair = Some((i, j));
            }
        }
    }
    let (i, j) = bulk_pair.expect("a pair in bulk");
    let mut c = cert.clone();
    let tubes = c["plan"]["content"]["tubes"].as_array_mut().unwrap();
    let find = |tubes: &Vec<Value>, name: &str| {
        tubes.iter().position(|t| t["agent"] == name).expect("tube")
    };
    let (ti, tj) = (find(tubes, &names[i]), find(tubes, &names[j]));
    let segments = tubes[ti]["segments"].clone();
    tubes[tj]["segments"] = segments;
    let h = tubecert::cert::model::canonical_sha256(&c["plan"]["content"]).expect("canonical");
    c["plan"]["sha256"] = Value::String(h);
    // The forger also restates the side conditions of the moved tube, so only
    // the witness checker can object.
    let plan = Plan::from_json_value(c["plan"]["content"].clone()).expect("plan");
    let sides: Vec<Value> = scenario
        .agents
        .iter()
        .zip(&plan.tubes)
        .map(|(a, t)| {
            serde_json::to_value(tubecert::check::side_conditions(a, t, &scenario)).expect("json")
        })
        .collect();
    c["side_conditions"] = Value::Array(sides);
    let r = trusted(&resign(&c));
    assert!(r.is_err(), "a moved tube must not verify");
    if let Err(e) = r {
        assert!(
            matches!(
                e,
                Rejection::WitnessRejected { .. } | Rejection::PlanScenarioMismatch { .. }
            ),
            "{e}"
        );
    }
}

#[test]
fn layout_is_tied_to_the_format() {
    let (cert, _) = bulk_certificate();
    let mut c = cert.clone();
    c["format"] = Value::String("tubecert-certificate/v1".into());
    let c = {
        let mut body = c;
        body.as_object_mut().unwrap().remove("signature");
        let body: tubecert::cert::model::CertificateBody = serde_json::from_value(body).unwrap();
        tubecert::cert::sign(&body, &common::key(1)).unwrap()
    };
    assert_eq!(code(trusted(&c)), "inconsistent");
}

/// v3 bulk records: verify re-checks every obligation a bulk record holds
/// with its segment witness, so records made for one plan are refused on a
/// plan where a held obligation fails (here the south tube's bounds are
/// swapped: its width is negative, `wellformed/south` fails).
#[test]
fn every_obligation_a_bulk_record_holds_is_rechecked() {
    use tubecert::cert::obligations::TrustedWitnessChecker;
    let s = common::scenario();
    let p = common::plan(&s);
    let report = tubecert::check::check(&s, &p, &tubecert::check::Settings::default()).unwrap();
    let records = tubecert::cert::body::compact_records(&s, &p, &report);
    let bulk: Vec<&str> = records
        .iter()
        .filter(|r| r.kind == "bulk")
        .map(|r| r.id.as_str())
        .collect();
    assert!(bulk.contains(&"bulk/wellformed"), "{bulk:?}");
    assert_eq!(
        TrustedWitnessChecker.recheck(Proof {
            scenario: &s,
            plan: &p,
            obligations: &records
        }),
        Ok(WitnessOutcome::Rechecked)
    );
    let swapped: Vec<tubecert::Segment> = p.tubes[0]
        .segments()
        .iter()
        .map(|g| {
            let (lo, hi) = (g.lower_all().to_vec(), g.upper_all().to_vec());
            tubecert::Segment::new(g.t0(), g.t1(), hi, lo).unwrap()
        })
        .collect();
    let mut tubes = p.tubes.clone();
    tubes[0] = tubecert::Tube::new(p.tubes[0].agent(), swapped).unwrap();
    let bad = Plan::new(p.scenario.clone(), None, tubes, None).unwrap();
    let proof = Proof {
        scenario: &s,
        plan: &bad,
        obligations: &records,
    };
    match TrustedWitnessChecker.recheck(proof) {
        Err(Rejection::WitnessRejected { obligation, .. }) => {
            assert!(obligation.starts_with("wellformed/"), "{obligation}")
        }
        other => panic!("a failing held obligation was not rejected: {other:?}"),
    }
}
