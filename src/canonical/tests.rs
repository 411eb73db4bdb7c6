//! Unit tests of the canonical form: RFC 8785's examples and Appendix B,
//! the number layout, integers, and the two readers giving the same bytes.

use super::*;
use proptest::prelude::*;
use serde_json::{json, Value};

fn canon(text: &str) -> String {
    let value: Value = serde_json::from_str(text).expect("test JSON parses");
    to_canonical_string(&value).expect("canonical form exists")
}

/// [`write_canonical`] of `v` is the canonical form of its tree.
fn streamed_is_tree<T: serde::Serialize>(v: &T) -> String {
    let tree = to_canonical_string(&serde_json::to_value(v).unwrap()).unwrap();
    let mut streamed = String::new();
    write_canonical(v, &mut streamed).expect("streamed");
    assert_eq!(streamed, tree);
    assert_eq!(
        sha256_of_serialized(v).unwrap(),
        sha256_hex(tree.as_bytes())
    );
    tree
}

#[test]
fn streamed_serialisation_is_the_trees_canonical_form() {
    use serde::Serialize;
    #[derive(Serialize)]
    #[serde(tag = "model")]
    enum Tagged {
        #[serde(rename = "b")]
        B { z: f64, a: Vec<Vec<f64>> },
    }
    #[derive(Serialize)]
    enum Shape {
        #[serde(rename = "box")]
        Box(Inner),
        #[serde(rename = "convex")]
        Convex { points: Vec<[f64; 2]> },
    }
    #[derive(Serialize)]
    struct Inner {
        lo: Vec<f64>,
        hi: Vec<f64>,
    }
    #[derive(Serialize)]
    struct Outer {
        name: String,
        #[serde(flatten)]
        shape: Shape,
        #[serde(skip_serializing_if = "Option::is_none")]
        active: Option<[f64; 2]>,
        tagged: Tagged,
        #[serde(rename = "\u{e000}")]
        private_use: u64,
        #[serde(rename = "\u{10000}")]
        astral: i64,
        unit: (),
        none: Option<u8>,
        text: &'static str,
        map: std::collections::BTreeMap<String, bool>,
    }
    let outer = |shape, active| Outer {
        name: "o\n\"1\u{1f}".into(),
        shape,
        active,
        tagged: Tagged::B {
            z: -0.0,
            a: vec![vec![1e21, 1e-7, 0.1], vec![]],
        },
        private_use: 1 << 53,
        astral: -5,
        unit: (),
        none: None,
        text: "\u{7f}é",
        map: [("b".to_string(), true), ("a".to_string(), false)].into(),
    };
    let text = streamed_is_tree(&outer(
        Shape::Convex {
            points: vec![[1.5, 2.0], [9e15, -3.0]],
        },
        Some([0.0, 1.0]),
    ));
    // UTF-16 order: U+10000 (a surrogate pair) before U+E000.
    assert!(text.find("\u{10000}").unwrap() < text.find("\u{e000}").unwrap());
    assert!(text.contains(r#""convex":{"points":[[1.5,2],[9000000000000000,-3]]}"#));
    streamed_is_tree(&outer(
        Shape::Box(Inner {
            lo: vec![0.0],
            hi: vec![1.0],
        }),
        None,
    ));
    streamed_is_tree(&vec![Some(1u8), None]);
    streamed_is_tree(&"x");
    // An integer without an exact double has no canonical form here
    // either (the caller's fallback reports it as the tree does).
    assert!(write_canonical(&((1u64 << 53) + 1), &mut String::new()).is_err());
    // Variants with data outside `flatten` too (`{"box":{…}}`): one writer,
    // no tree to fall back to.
    assert_eq!(
        streamed_is_tree(&Shape::Box(Inner {
            lo: vec![],
            hi: vec![]
        })),
        r#"{"box":{"hi":[],"lo":[]}}"#
    );
}

/// Checks a table of whitespace-separated `input expected` pairs.
fn check_table(table: &str, read: impl Fn(&str) -> f64) {
    let tokens: Vec<&str> = table.split_whitespace().collect();
    assert!(tokens.len().is_multiple_of(2) && !tokens.is_empty());
    for pair in tokens.chunks(2) {
        let x = read(pair[0]);
        assert_eq!(format_f64(x).as_deref(), Ok(pair[1]), "{}", pair[0]);
        assert_eq!(to_canonical_string(&Value::from(x)).as_deref(), Ok(pair[1]));
    }
}

fn from_hex(hex: &str) -> f64 {
    f64::from_bits(u64::from_str_radix(hex, 16).expect("hex in table"))
}

#[test]
fn appendix_b_numbers() {
    // RFC 8785 Appendix B (NaN and Infinity rows cannot be JSON values).
    check_table(
        "0000000000000000 0                        8000000000000000 0
         0000000000000001 5e-324                   8000000000000001 -5e-324
         7fefffffffffffff 1.7976931348623157e+308  ffefffffffffffff -1.7976931348623157e+308
         4340000000000000 9007199254740992         c340000000000000 -9007199254740992
         4430000000000000 295147905179352830000    44b52d02c7e14af5 9.999999999999997e+22
         44b52d02c7e14af6 1e+23                    44b52d02c7e14af7 1.0000000000000001e+23
         444b1ae4d6e2ef4e 999999999999999700000    444b1ae4d6e2ef4f 999999999999999900000
         444b1ae4d6e2ef50 1e+21                    3eb0c6f7a0b5ed8c 9.999999999999997e-7
         3eb0c6f7a0b5ed8d 0.000001                 41b3de4355555553 333333333.3333332
         41b3de4355555554 333333333.33333325       41b3de4355555555 333333333.3333333
         41b3de4355555556 333333333.3333334        41b3de4355555557 333333333.33333343
         becbf647612f3696 -0.0000033333333333333333
         43143ff3c1cb0959 1424953923781206.2",
        from_hex,
    );
}

#[test]
fn exact_ties_take_the_even_digit() {
    // Values exactly halfway between two shortest digit strings, where
    // Rust's `{:e}` rounds up; expected strings from Node.js `String(x)`.
    check_table(
        "42aeb698a4ec2e20 16884796913175.062   c2aeb698a4ec2e20 -16884796913175.062
         43015d3529895a02 610944689449792.2    41df1eef02ad4000 2088483850.7070312
         4304c949c4f19b52 731352276022122.2",
        from_hex,
    );
}

#[test]
fn number_layout_boundaries() {
    check_table(
        "1e20 100000000000000000000  1e21 1e+21  1e-7 1e-7  0.000001 0.000001
         123e-20 1.23e-18  1.5 1.5  -2.0 -2  100 100  0.1 0.1  -0.0 0  1e300 1e+300
         1.25e-300 1.25e-300  123456789 123456789  2.2250738585072014e-308 2.2250738585072014e-308
         4.5 4.5  0.002 0.002  1e-27 1e-27  1E30 1e+30  999999999999999999999 1e+21",
        |text| text.parse().expect("number in table"),
    );
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(
            format_f64(x),
            Err(CanonicalError::NotFinite { .. })
        ));
    }
}

#[test]
fn integers_exact_or_rejected() {
    // Exact, or already the canonical text of their double: accepted.
    for (text, expected) in [
        ("0", "0"),
        ("-17", "-17"),
        ("9007199254740992", "9007199254740992"),
        ("1152921504606846976", "1152921504606847000"), // 2^60: shortest digits
        ("1152921504606847000", "1152921504606847000"),
        ("89126860329840530", "89126860329840530"),
        ("-89126860329840530", "-89126860329840530"),
        ("-9223372036854775808", "-9223372036854776000"),
        ("9223372036854775808", "9223372036854776000"),
    ] {
        let value: Value = serde_json::from_str(text).expect("integer");
        assert!(value.is_i64() || value.is_u64(), "{text}");
        assert_eq!(to_canonical_string(&value).as_deref(), Ok(expected));
    }
    // Would silently change: rejected.
    for text in "9007199254740993 -9007199254740993 89126860329840531 1152921504606846977
        18446744073709551615 9223372036854775807 -9223372036854775807"
        .split_whitespace()
    {
        let value: Value = serde_json::from_str(text).expect("integer");
        let value_text = text.to_string();
        let err = Err(CanonicalError::InexactInteger { value: value_text });
        assert_eq!(to_canonical_string(&value), err);
    }
    // Nested too: the error is not lost inside a container.
    assert!(to_canonical_bytes(&json!({"a": [1, {"b": u64::MAX}]})).is_err());
}

#[test]
fn rfc_key_sorting_example() {
    // RFC 8785 §3.2.3.
    let input = r#"{
        "\u20ac": "Euro Sign",
        "\r": "Carriage Return",
        "\ufb33": "Hebrew Letter Dalet With Dagesh",
        "1": "One",
        "\ud83d\ude00": "Emoji: Grinning Face",
        "\u0080": "Control",
        "\u00f6": "Latin Small Letter O With Diaeresis"
    }"#;
    let expected = "{\"\\r\":\"Carriage Return\",\"1\":\"One\",\"\u{80}\":\"Control\",\
        \"\u{f6}\":\"Latin Small Letter O With Diaeresis\",\"\u{20ac}\":\"Euro Sign\",\
        \"\u{1f600}\":\"Emoji: Grinning Face\",\"\u{fb33}\":\"Hebrew Letter Dalet With Dagesh\"}";
    assert_eq!(canon(input), expected);
    // UTF-16 order differs from UTF-8 byte order here.
    assert!("\u{1f600}".as_bytes() > "\u{fb33}".as_bytes());
}

#[test]
fn rfc_string_and_literal_example() {
    // RFC 8785 §3.2.2.
    let input = r#"{
        "numbers": [333333333.33333329, 1E30, 4.50, 2e-3, 0.000000000000000000000000001],
        "string": "\u20ac$\u000F\u000aA'\u0042\u0022\u005c\\\"\/",
        "literals": [null, true, false]
    }"#;
    let expected = r#"{"literals":[null,true,false],"numbers":[333333333.3333333,1e+30,4.5,0.002,1e-27],"string":"€$\u000f\nA'B\"\\\\\"/"}"#;
    assert_eq!(canon(input), expected);
}

#[test]
fn string_escapes() {
    let s: String = (0u32..0x20).filter_map(char::from_u32).collect::<String>() + "\u{7f}\"\\/é😀";
    let expected =
        "\"\\u0000\\u0001\\u0002\\u0003\\u0004\\u0005\\u0006\\u0007\\b\\t\\n\\u000b\\f\\r\
        \\u000e\\u000f\\u0010\\u0011\\u0012\\u0013\\u0014\\u0015\\u0016\\u0017\\u0018\\u0019\
        \\u001a\\u001b\\u001c\\u001d\\u001e\\u001f\u{7f}\\\"\\\\/é😀\"";
    let got = to_canonical_string(&Value::String(s));
    assert_eq!(got.as_deref(), Ok(expected));
}

#[test]
fn text_entry_points_follow_the_strict_reader() {
    // The strict reader's rules, and the encoder's number rules.
    assert!(matches!(
        canonical_text(r#"{"a":1,"a":2}"#),
        Err(TextError::Json(StrictJsonError::DuplicateKey { .. }))
    ));
    assert!(matches!(
        canonical_text(&"[".repeat(100_000)),
        Err(TextError::Json(StrictJsonError::TooDeep { .. }))
    ));
    assert!(matches!(
        canonical_text("9007199254740993"),
        Err(TextError::Canonical(CanonicalError::InexactInteger { .. }))
    ));
    assert!(matches!(canonical_text("[1,]"), Err(TextError::Json(_))));
    // The RFC's sorting example, and members of the document object.
    let text = r#"{"\u20ac":"Euro Sign","\r":"Carriage Return","\ufb33":"Hebrew","1":"One","\ud83d\ude00":"Emoji","\u0080":"Control","\u00f6":"o"}"#;
    let value: Value = serde_json::from_str(text).expect("json");
    let want = to_canonical_string(&value).expect("canonical");
    assert_eq!(canonical_text(text).expect("canonical"), want);
    let members = canonical_members(text).expect("ok").expect("object");
    let keys: Vec<&str> = members.keys().collect();
    assert_eq!(
        keys,
        [
            "\r",
            "1",
            "\u{80}",
            "\u{f6}",
            "\u{20ac}",
            "\u{1f600}",
            "\u{fb33}"
        ]
    );
    assert_eq!(members.get("1"), Some("\"One\""));
    assert_eq!(
        members.canonical_without("1"),
        to_canonical_string(&{
            let mut v = value.clone();
            v.as_object_mut().expect("object").remove("1");
            v
        })
        .expect("canonical")
    );
    assert_eq!(
        canonical_text(" [ 1.0 , -0 , 1e2 ] ").expect("ok"),
        "[1,0,100]"
    );
}

#[test]
fn nested_objects_and_arrays() {
    let input = r#" { "z": [ 3, { "b": 1.0, "a": [ ] } , "x" ], "a": { "y": { }, "x": null },
                     "m": [ [ [ -0.0 ] ] ] } "#;
    assert_eq!(
        canon(input),
        r#"{"a":{"x":null,"y":{}},"m":[[[0]]],"z":[3,{"a":[],"b":1},"x"]}"#
    );
    for (value, text) in [(json!([]), "[]"), (json!({}), "{}"), (json!(""), "\"\"")] {
        assert_eq!(to_canonical_bytes(&value), Ok(text.as_bytes().to_vec()));
    }
}

fn any_finite_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<u64>().prop_map(f64::from_bits),
        prop::num::f64::ANY,
        (0u64..1u64 << 52).prop_map(f64::from_bits), // subnormals and +0
        (0u64..1u64 << 52).prop_map(|b| -f64::from_bits(b)),
        (-1e6f64..1e6).prop_map(f64::trunc),
        (1u64 << 53..u64::MAX).prop_map(|u| u as f64), // integers read back as u64
        (0i64..1 << 53).prop_map(|i| i as f64 / 4.0 + 1e15), // exact-tie region
        Just(-0.0),
        Just(f64::MAX),
        Just(f64::MIN),
    ]
    .prop_filter("finite", |x| x.is_finite())
}

/// Any JSON, with the numbers of [`any_finite_f64`] and the exact integers.
fn any_json() -> impl Strategy<Value = Value> {
    let numbers = prop_oneof![
        any_finite_f64().prop_map(Value::from),
        (-(1i64 << 53)..=(1i64 << 53)).prop_map(Value::from),
    ];
    crate::json::tree::any_json_of(numbers.boxed(), 4, 48, 6)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn number_round_trips(x in any_finite_f64()) {
        let text = format_f64(x).expect("finite");
        let back: f64 = text.parse().expect("canonical number parses");
        let want = if x == 0.0 { 0.0f64 } else { x };
        prop_assert_eq!(back.to_bits(), want.to_bits(), "{} -> {}", x, text);
        // Canonicalising the reparsed number is idempotent.
        let value: Value = serde_json::from_str(&text).expect("valid JSON number");
        prop_assert_eq!(to_canonical_string(&value).expect("canonical"), text);
    }

    #[test]
    fn text_and_value_give_the_same_bytes(value in any_json(), pretty in any::<bool>()) {
        let text = if pretty {
            serde_json::to_string_pretty(&value)
        } else {
            serde_json::to_string(&value)
        }
        .expect("serialisable");
        let want = to_canonical_string(&value).expect("canonical");
        prop_assert_eq!(canonical_text(&text).expect("canonical"), want.clone());
        if let Value::Object(map) = &value {
            let members = canonical_members(&text).expect("canonical").expect("object");
            for (k, v) in map {
                let own = to_canonical_string(v).expect("c");
                prop_assert_eq!(members.get(k), Some(own.as_str()));
                let mut rest = map.clone();
                rest.remove(k);
                prop_assert_eq!(
                    members.canonical_without(k),
                    to_canonical_string(&Value::Object(rest)).expect("c")
                );
            }
        } else {
            prop_assert!(canonical_members(&text).expect("canonical").is_none());
        }
    }

    #[test]
    fn canonicalisation_is_idempotent(value in any_json()) {
        let once = to_canonical_bytes(&value).expect("canonical");
        let reparsed: Value = serde_json::from_slice(&once).expect("canonical output is JSON");
        let twice = to_canonical_bytes(&reparsed).expect("canonical");
        prop_assert_eq!(once, twice);
    }
}

#[test]
fn duplicate_keys_are_found_below_and_above_the_scan_threshold() {
    // Objects of every size around the point where the duplicate check
    // turns from scanning the keys to hashing them, with the duplicate at
    // the start, middle and end; and the same objects without one, many in
    // a row, so that the reused buffers of closed objects are exercised.
    for size in [1usize, 2, 15, 16, 17, 31, 33, 100] {
        let keys: Vec<String> = (0..size).map(|i| format!("k{:03}", size - i)).collect();
        let object = |ks: &[String]| {
            let members: Vec<String> = ks
                .iter()
                .enumerate()
                .map(|(i, k)| format!("\"{k}\":{i}"))
                .collect();
            format!("{{{}}}", members.join(","))
        };
        let text = format!("[{}]", vec![object(&keys); 5].join(","));
        let value: Value = serde_json::from_str(&text).expect("json");
        assert_eq!(
            canonical_text(&text).expect("no duplicate"),
            to_canonical_string(&value).expect("canonical"),
            "{size} members"
        );
        for at in [0, size / 2, size - 1] {
            let mut dup = keys.clone();
            dup.push(keys[at].clone());
            let text = format!("[{},{}]", object(&keys), object(&dup));
            match canonical_text(&text) {
                Err(TextError::Json(StrictJsonError::DuplicateKey { key, .. })) => {
                    assert_eq!(key, keys[at], "{size} members, duplicate of {at}")
                }
                other => panic!("{size} members, duplicate of {at}: {other:?}"),
            }
        }
    }
}
