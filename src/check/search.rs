//! UNTRUSTED (the prover's). Branch-and-bound over time (docs/design.md §3.3):
//! it proposes; the kernel re-verifies what it reports ([`super::check_proposed`]).
//!
//! The window is cut at the merged segment breakpoints of the tubes involved;
//! each piece is a slab that lies inside one segment of every tube. A slab is
//! *proved* when the claim's slab routine succeeds; otherwise the claim is
//! tested for a certain violation at the slab midpoint (an instant); otherwise
//! the slab is bisected, until the depth limit, the minimum slab width, the
//! slab budget or the work budget ([`Budget`]) is reached, and what is left is
//! *unresolved*. The search only ever reports what the slab and point routines
//! established: no slab is dropped silently.

use super::budget::Budget;
use super::model::{Counterexample, Sep, Settings, SlabProof};

/// What to do after a certain violation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Mode {
    /// Stop: one counterexample decides the obligation.
    FirstRefutation,
    /// Keep going, bisecting refuted slabs down to `resolution` seconds, so
    /// that every window not certified is delimited (pairwise query). A
    /// refuted slab on which the claim is violated throughout (the
    /// `throughout` test of [`branch_and_bound`]) is a leaf at once: none of
    /// its parts could be proved, so bisecting it would only tile it with
    /// refuted leaves of the same union.
    Exhaustive {
        /// Refuted slabs narrower than this are not bisected further.
        resolution: f64,
    },
}

/// The result of one search.
#[derive(Debug, Default)]
pub(crate) struct Outcome {
    /// Proved slabs, in time order, tiling everything that is not in
    /// `unresolved` or `refuted`.
    pub proofs: Vec<SlabProof>,
    /// Leaf slabs neither proved nor refuted.
    pub unresolved: Vec<[f64; 2]>,
    /// Leaf slabs with a certain violation (and the violation found).
    pub refuted: Vec<([f64; 2], Counterexample)>,
    /// Every certain violation found, also on slabs bisected further.
    pub violations: Vec<Counterexample>,
    /// Slabs examined.
    pub examined: u64,
    /// Work units spent (at most `settings.max_work`).
    pub work: u64,
    /// The work budget ended the search (a charge was refused).
    pub exhausted: bool,
}

/// The cuts of window `[w0, w1]`: `w0`, the breakpoints strictly inside, `w1`
/// (one value if the window is an instant).
pub(crate) fn cuts(w0: f64, w1: f64, breakpoints: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut c: Vec<f64> = breakpoints
        .into_iter()
        .filter(|&t| w0 < t && t < w1)
        .collect();
    c.push(w0);
    c.push(w1);
    c.sort_by(f64::total_cmp);
    c.dedup();
    c
}

/// Runs the search over the slabs between consecutive `cuts` (or the single
/// instant if there is one cut). `prove(s0, s1)` returns the separation data
/// of a proved slab; `refute(s0, s1, t)` a certain violation at `t ∈ [s0, s1]`;
/// `throughout(s0, s1)` whether the claim is certainly violated at every
/// instant of the slab (asked only in [`Mode::Exhaustive`], of a refuted slab
/// that would otherwise be bisected). All charge their work to `budget`; once
/// it is exhausted, the slab being examined and every later one are
/// unresolved.
pub(crate) fn branch_and_bound(
    cuts: &[f64],
    settings: &Settings,
    mode: Mode,
    budget: &Budget,
    mut prove: impl FnMut(f64, f64) -> Option<Option<Sep>>,
    mut refute: impl FnMut(f64, f64, f64) -> Option<Counterexample>,
    mut throughout: impl FnMut(f64, f64) -> bool,
) -> Outcome {
    let mut out = Outcome::default();
    let roots: Vec<[f64; 2]> = if cuts.len() == 1 {
        vec![[cuts[0], cuts[0]]]
    } else {
        cuts.windows(2).map(|w| [w[0], w[1]]).collect()
    };
    let mut stack: Vec<([f64; 2], u32)> = Vec::new();
    for root in roots {
        stack.push((root, 0));
        while let Some(([s0, s1], depth)) = stack.pop() {
            if out.examined >= settings.max_slabs || budget.exhausted() {
                // a budget is exhausted: everything left is unresolved, in time order
                out.unresolved.push([s0, s1]);
                continue;
            }
            out.examined += 1;
            if let Some(sep) = prove(s0, s1) {
                out.proofs.push(SlabProof { t: [s0, s1], sep });
                continue;
            }
            if budget.exhausted() {
                // the proof attempt could not be paid for
                out.unresolved.push([s0, s1]);
                continue;
            }
            let m = if s0 == s1 { s0 } else { 0.5 * s0 + 0.5 * s1 };
            let splittable =
                depth < settings.max_depth && s1 - s0 > settings.min_slab && s0 < m && m < s1;
            let refuted = refute(s0, s1, m);
            if refuted.is_none() && budget.exhausted() {
                out.unresolved.push([s0, s1]);
                continue;
            }
            if let Some(ce) = refuted {
                match mode {
                    Mode::FirstRefutation => {
                        out.refuted.push(([s0, s1], ce.clone()));
                        out.violations.push(ce);
                        out.work = budget.spent();
                        return out;
                    }
                    Mode::Exhaustive { resolution } => {
                        out.violations.push(ce.clone());
                        if splittable && s1 - s0 > resolution && !throughout(s0, s1) {
                            stack.push(([m, s1], depth + 1));
                            stack.push(([s0, m], depth + 1));
                        } else {
                            out.refuted.push(([s0, s1], ce));
                        }
                    }
                }
                continue;
            }
            if splittable {
                // right half first on the stack so the left half is examined first
                stack.push(([m, s1], depth + 1));
                stack.push(([s0, m], depth + 1));
            } else {
                out.unresolved.push([s0, s1]);
            }
        }
    }
    out.work = budget.spent();
    out.exhausted = budget.exhausted();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_exhausted_budget_leaves_every_remaining_slab_unresolved_in_time_order() {
        let settings = Settings::default();
        let budget = Budget::new(3);
        // each proof attempt costs 1 and fails; refutations find nothing
        let out = branch_and_bound(
            &[0.0, 1.0, 2.0, 3.0],
            &settings,
            Mode::FirstRefutation,
            &budget,
            |_, _| {
                budget.charge(1);
                None
            },
            |_, _, _| None,
            |_, _| false,
        );
        assert!(out.proofs.is_empty() && out.refuted.is_empty());
        assert_eq!(out.work, 3);
        assert_eq!(out.examined, 4, "the fourth attempt is refused");
        let starts: Vec<f64> = out.unresolved.iter().map(|w| w[0]).collect();
        assert!(starts.windows(2).all(|w| w[0] <= w[1]), "{starts:?}");
        assert_eq!(out.unresolved.first().map(|w| w[0]), Some(0.0));
        assert_eq!(out.unresolved.last().map(|w| w[1]), Some(3.0));
    }
}
