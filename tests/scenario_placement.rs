//! The placement rules (sets inside the arena and clear of obstacles,
//! disjoint starts and targets, windows reachable in time) are user help:
//! the commands' loaders run them, `verify`'s reader (`scenario::from_json`)
//! does not (`proofs/soundness.md` §6), and `scenario::placement_issues`
//! finds them on a scenario read that way.

use tubecert::scenario::{self, Syntax};

const GOOD: &str = include_str!("../scenarios/head-on-swap.toml");

/// head-on-swap with both starts moved into the pillar, overlapping each
/// other.
fn misplaced() -> String {
    GOOD.replace(
        "start  = { lo = [0.5, 1.75], hi = [1.0, 2.25] }",
        "start  = { lo = [4.6, 1.75], hi = [5.0, 2.25] }",
    )
    .replace(
        "start  = { lo = [9.0, 1.75], hi = [9.5, 2.25] }",
        "start  = { lo = [4.8, 1.75], hi = [5.2, 2.25] }",
    )
}

#[test]
fn loaders_reject_misplaced_sets_and_verifys_reader_leaves_them_to_the_obligations() {
    let text = misplaced();
    assert_ne!(text, GOOD, "the replacements apply");
    let err = scenario::from_str(&text, Syntax::Toml).expect_err("the loader rejects it");
    let issues = err.issues();
    let rules: Vec<&str> = issues.iter().map(|i| i.rule.as_str()).collect();
    assert!(
        rules
            .iter()
            .any(|r| r.contains("start set intersects obstacle \"pillar\"")),
        "{rules:?}"
    );
    assert!(
        rules
            .iter()
            .any(|r| r.contains("start sets must be disjoint")),
        "{rules:?}"
    );

    // The same scenario as JSON through the trusted reader: valid (every
    // rule the obligations need holds), and the placement issues, asked
    // for apart, are exactly the loader's.
    let value: toml::Value = toml::from_str(&text).expect("TOML");
    let json = serde_json::to_string(&value).expect("TOML values are JSON values");
    let s = scenario::from_json(&json).expect("verify's reader accepts it");
    assert_eq!(scenario::placement_issues(&s), issues);

    // A well-placed scenario has none.
    let good = scenario::from_str(GOOD, Syntax::Toml).expect("head-on-swap is valid");
    assert!(scenario::placement_issues(&good).is_empty());
}
