//! TRUSTED interface, UNTRUSTED answers. How the kernel takes a whole
//! obligation's verdict from a producer: a [`Prover`] proposes it (the
//! branch-and-bound search of the untrusted `prover` file,
//! [`Search`](super::Search), is the one the commands use), and the kernel
//! re-verifies the proposal without search before it becomes the verdict
//! ([`check_proposed`](super::check_proposed): a witness slab by slab, a
//! counterexample at its instant; `proofs/soundness.md` §7), as it
//! re-proves the [`Advice`] for convex obstacles.

use super::advice::Advice;
use super::bulk::Sweep;
use super::model::{Obligation, ObligationResult, Settings};
use super::problem::Problem;

/// Proposed verdicts for obligations (see the module documentation). A
/// proposal the kernel cannot re-verify becomes inconclusive, so **any**
/// implementation is sound; its counts (`slabs`, `work`) and reasons are
/// reported as it gives them.
pub trait Prover: Sync {
    /// A result for each of `obligations` (the kernel's list for `problem`
    /// and its piece `sweep`), in their order, searched with `settings` and
    /// `advice`.
    fn propose(
        &self,
        problem: &Problem<'_>,
        sweep: &Sweep,
        obligations: &[Obligation],
        settings: &Settings,
        advice: &dyn Advice,
    ) -> Vec<ObligationResult>;

    /// A result for the one obligation `ob` (no broad phase).
    fn propose_one(
        &self,
        problem: &Problem<'_>,
        ob: &Obligation,
        settings: &Settings,
        advice: &dyn Advice,
    ) -> ObligationResult;
}
