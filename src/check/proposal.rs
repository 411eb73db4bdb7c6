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

/// What a [`Prover`] works from: the problem, the search settings and the
/// advice for convex obstacles (the kernel re-verifies with the same).
#[derive(Clone, Copy)]
pub struct Task<'a> {
    /// The scenario and plan.
    pub problem: &'a Problem<'a>,
    /// Limits and budgets of the search.
    pub settings: &'a Settings,
    /// Advice for convex obstacles.
    pub advice: &'a dyn Advice,
}

/// Proposed verdicts for obligations (see the module documentation). A
/// proposal the kernel cannot re-verify becomes inconclusive, so **any**
/// implementation is sound; its counts (`slabs`, `work`) and reasons are
/// reported as it gives them.
pub trait Prover: Sync {
    /// A result for each of `obligations` (the kernel's list for the task's
    /// problem and its piece `sweep`), in their order.
    fn propose(
        &self,
        task: Task<'_>,
        sweep: &Sweep,
        obligations: &[Obligation],
    ) -> Vec<ObligationResult>;

    /// A result for the one obligation `ob` (no broad phase).
    fn propose_one(&self, task: Task<'_>, ob: &Obligation) -> ObligationResult;
}
