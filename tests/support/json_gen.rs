//! Arbitrary JSON documents for the loaders' never-panic property tests.

use proptest::prelude::*;
use proptest::strategy::Union;
use serde_json::Value;

/// How deep and how large [`any_json`] grows a document.
pub struct Growth {
    /// Levels of arrays and objects.
    pub depth: u32,
    /// About how many nodes in all.
    pub size: u32,
    /// Members of an object, at the most (less one).
    pub members: usize,
}

/// Null, booleans, any `f64`, `i64`, the `extra` leaves (in that order,
/// each as likely as the others) and any string; arrays of up to five
/// values and objects whose names `key` draws.
pub fn any_json(
    extra: Vec<BoxedStrategy<Value>>,
    key: BoxedStrategy<String>,
    growth: Growth,
) -> impl Strategy<Value = Value> {
    let mut leaves = vec![
        Just(Value::Null).boxed(),
        any::<bool>().prop_map(Value::Bool).boxed(),
        any::<f64>().prop_map(Value::from).boxed(),
        any::<i64>().prop_map(Value::from).boxed(),
    ];
    leaves.extend(extra);
    leaves.push(any::<String>().prop_map(Value::String).boxed());
    Union::new(leaves).prop_recursive(growth.depth, growth.size, 6, move |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::vec((key.clone(), inner), 0..growth.members)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}
