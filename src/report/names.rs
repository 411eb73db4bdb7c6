//! The scenario's agents by name, built once per report: a figure that
//! looks up every tube's agent then costs `O(N)` for a fleet of `N`, not the
//! `O(N²)` of [`Scenario::agent`]'s search per tube.

use std::collections::HashMap;

use crate::scenario::{Agent, Scenario};

/// The scenario's agents by name (the first of a repeated name, as
/// [`Scenario::agent`] answers).
pub(crate) struct Agents<'s>(HashMap<&'s str, &'s Agent>);

impl<'s> Agents<'s> {
    /// Indexes `scenario`'s agents.
    pub(crate) fn of(scenario: &'s Scenario) -> Agents<'s> {
        let mut by_name = HashMap::with_capacity(scenario.agents.len());
        for a in &scenario.agents {
            by_name.entry(a.name.as_str()).or_insert(a);
        }
        Agents(by_name)
    }

    /// The agent named `name`.
    pub(crate) fn get(&self, name: &str) -> Option<&'s Agent> {
        self.0.get(name).copied()
    }
}
