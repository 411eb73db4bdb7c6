//! UNTRUSTED (the prover's). The work budgets searches are charged against,
//! in deterministic kernel operations (the unit is documented at
//! [`super::Settings::max_work`]): one obligation's ([`Budget`]), and the
//! whole check's, shared by all obligations ([`decide_shared`]) in the order
//! of a deterministic cost estimate ([`Costs`]).
//!
//! A budget only ever stops work: what it leaves undecided is inconclusive,
//! never certified (`proofs/soundness.md`, "Termination and budgets"); and
//! the kernel re-verifies whatever the search proposes within it.

use std::cell::Cell;

use rayon::prelude::*;

use super::model::Kind;
use super::problem::Problem;
use crate::scenario::Shape;
use crate::tube::Tube;

/// Work units charged per coefficient entry (hull point × dimension) for one
/// untrusted proposal search over a convex obstacle's points
/// ([`crate::geometry`]'s `separating_normal` by parry's GJK,
/// `hull_weights_in_box` by an LP): such a search costs far more than one
/// interval operation per entry.
pub(crate) const LP_UNITS_PER_ENTRY: u64 = 1_000;

/// The work budget of one obligation, in deterministic kernel operations
/// (the unit is documented at [`super::Settings::max_work`]).
///
/// Every charge is made *before* the operation it pays for, and refused if
/// it would take the total above the maximum: then the operation is not
/// done, the budget is marked exhausted, and the search leaves the slab and
/// every later one unresolved. So `spent ≤ max` always, and since one
/// obligation's search is sequential, the count is the same with any number
/// of threads.
#[derive(Debug)]
pub(crate) struct Budget {
    max: u64,
    spent: Cell<u64>,
    exhausted: Cell<bool>,
}

impl Budget {
    /// A budget of `max` units.
    pub(crate) fn new(max: u64) -> Budget {
        Budget {
            max,
            spent: Cell::new(0),
            exhausted: Cell::new(false),
        }
    }

    /// No limit (re-checking a witness, whose size the file bounds).
    #[cfg(test)]
    pub(crate) fn unlimited() -> Budget {
        Budget::new(u64::MAX)
    }

    /// Pays `units` if they fit in what is left; `false` (and exhausted from
    /// then on) if not.
    pub(crate) fn charge(&self, units: u64) -> bool {
        if self.exhausted.get() {
            return false;
        }
        if self.max == u64::MAX {
            self.spent.set(self.spent.get().saturating_add(units));
            return true;
        }
        match self.spent.get().checked_add(units) {
            Some(total) if total <= self.max => {
                self.spent.set(total);
                true
            }
            _ => {
                self.exhausted.set(true);
                false
            }
        }
    }

    /// Units spent.
    pub(crate) fn spent(&self) -> u64 {
        self.spent.get()
    }

    /// A charge was refused.
    pub(crate) fn exhausted(&self) -> bool {
        self.exhausted.get()
    }
}

/// Most obligations decided at once under the whole-check budget (a
/// constant, never the thread count: the chunks, hence every cap and
/// verdict, are the same on any machine).
pub(crate) const CHUNK: u64 = 256;

/// How one item fared under the shared budget ([`decide_shared`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Share {
    /// Decided with this cap on its own work: the per-item maximum, or
    /// less when the shared budget had less left (then the cap is what
    /// was left).
    Cap(u64),
    /// Not examined: the shared budget was spent before its turn.
    Spent,
}

/// Decides every item under a budget of `total` units shared by all of
/// them (`None`: no shared budget, every item gets `per_item`), each item
/// capped at `per_item`. `decide(item, share)` returns the result and the
/// units it spent, at most its cap ([`Share::Cap`]; it is also called with
/// [`Share::Spent`] for the items past the budget, to build their
/// inconclusive result without work). Results come back in `items` order.
///
/// Deterministic for any thread count: items are taken in canonical order,
/// by `estimate` and then by position, cheap ones first (so that a hostile
/// item cannot starve the rest), in chunks of `k = min(CHUNK, left /
/// per_item)` items (at least 1); every item of a chunk gets the cap
/// `min(per_item, left)` (with `k > 1`, `k · per_item ≤ left`), the chunk is
/// decided in parallel, and its spends are charged in canonical order. So
/// the caps depend only on the spends of earlier chunks, never on timing,
/// and the total spent is at most `total`.
pub(crate) fn decide_shared<T: Sync, R: Send>(
    items: &[T],
    estimate: impl Fn(&T) -> u64 + Sync,
    per_item: u64,
    total: Option<u64>,
    decide: impl Fn(&T, Share) -> (R, u64) + Sync,
) -> Vec<R> {
    let Some(total) = total else {
        return items
            .par_iter()
            .map(|it| decide(it, Share::Cap(per_item)).0)
            .collect();
    };
    let mut order: Vec<(u64, usize)> = items
        .par_iter()
        .enumerate()
        .map(|(i, it)| (estimate(it), i))
        .collect();
    order.par_sort_unstable();
    let mut out: Vec<Option<R>> = (0..items.len()).map(|_| None).collect();
    let mut left = total;
    let mut next = 0;
    while next < order.len() {
        if left == 0 {
            for &(_, i) in &order[next..] {
                out[i] = Some(decide(&items[i], Share::Spent).0);
            }
            break;
        }
        let k = (left / per_item.max(1)).clamp(1, CHUNK) as usize;
        let chunk = &order[next..(next + k).min(order.len())];
        let cap = per_item.min(left);
        let decided: Vec<(R, u64)> = chunk
            .par_iter()
            .map(|&(_, i)| decide(&items[i], Share::Cap(cap)))
            .collect();
        for (&(_, i), (r, spent)) in chunk.iter().zip(decided) {
            // at most the cap, and the caps of a chunk fit in what is left
            left = left.saturating_sub(spent.min(cap));
            out[i] = Some(r);
        }
        next += chunk.len();
    }
    out.into_iter()
        .map(|r| r.expect("every item is decided or marked spent"))
        .collect()
}

/// `Σ (d + 1)³` over the bound polynomials of a tube's segments (degree
/// `d`): what restricting each of them to a slab costs once.
fn tube_cost(tube: &Tube) -> u64 {
    tube.segments()
        .iter()
        .flat_map(|s| s.lower_all().iter().chain(s.upper_all()))
        .map(|c| (c.len() as u64).pow(3))
        .fold(0, u64::saturating_add)
}

/// The figures the whole check's budget is scheduled by: per agent, the
/// cost of restricting every bound of every segment once ([`tube_cost`]:
/// an estimate that orders obligations, cheap first; never a limit), and
/// the plan's coefficients with the scenario's hull coordinates.
#[derive(Clone, Debug)]
pub(crate) struct Costs {
    tube_costs: Vec<u64>,
    numbers: u64,
}

impl Costs {
    /// The figures of `problem`.
    pub(crate) fn of(problem: &Problem<'_>) -> Costs {
        let scenario = problem.scenario();
        let tubes: Vec<&Tube> = (0..scenario.agents.len())
            .map(|i| problem.tube(i))
            .collect();
        let coefficients = tubes
            .iter()
            .flat_map(|t| t.segments())
            .flat_map(|s| s.lower_all().iter().chain(s.upper_all()))
            .fold(0u64, |acc, c| acc.saturating_add(c.len() as u64));
        let numbers = scenario
            .obstacles
            .iter()
            .map(|o| match &o.shape {
                Shape::Convex { points } => points
                    .iter()
                    .fold(0u64, |acc, p| acc.saturating_add(p.len() as u64)),
                _ => 0,
            })
            .fold(coefficients, u64::saturating_add);
        Costs {
            tube_costs: tubes.iter().map(|t| tube_cost(t)).collect(),
            numbers,
        }
    }

    /// The input's size in the unit of the whole check's budget
    /// ([`crate::check::Settings::total_work_per_unit`]): the plan's
    /// coefficients, the scenario's hull coordinates, and the
    /// `obligations` of the check.
    pub(crate) fn size_units(&self, obligations: usize) -> u64 {
        self.numbers.saturating_add(obligations as u64)
    }

    /// A deterministic estimate of an obligation's work, which orders the
    /// obligations under the whole check's budget, cheap ones first. First
    /// come the few obligations every agent has (`wellformed`, `start`,
    /// `reach-stay`, `arena`, `max-width`), then those whose number grows
    /// with the input (windows, obstacles, pairs), so that many hostile
    /// windows cannot starve an agent's own; within each class, by the cost
    /// of the tubes involved ([`tube_cost`]), a convex obstacle's times its
    /// entries (`points × dimension`, each priced as an untrusted search,
    /// [`LP_UNITS_PER_ENTRY`]), an instant's halved. Only the order depends
    /// on it, never a verdict's soundness.
    pub(crate) fn estimate(&self, problem: &Problem<'_>, kind: &Kind) -> u64 {
        let cost = |i: usize| self.tube_costs[i];
        let instant = |c: u64| {
            let [w0, w1] = problem.window(kind);
            if w0 == w1 {
                c / 2
            } else {
                c
            }
        };
        const GROWS: u64 = 1 << 62;
        let estimate = match *kind {
            Kind::PairsBroad => return 0,
            Kind::Start { agent } => return (cost(agent) / 2).min(GROWS - 1),
            Kind::Pair { a, b } => cost(a).saturating_add(cost(b)),
            Kind::Obstacle { agent, obstacle } => {
                match &problem.scenario().obstacles[obstacle].shape {
                    Shape::Convex { points } => {
                        let entries = points
                            .iter()
                            .fold(0u64, |acc, p| acc.saturating_add(p.len() as u64));
                        cost(agent).saturating_mul(entries.saturating_mul(LP_UNITS_PER_ENTRY))
                    }
                    _ => cost(agent),
                }
            }
            Kind::Window { agent, .. } => instant(cost(agent)),
            Kind::Wellformed { agent }
            | Kind::ReachStay { agent }
            | Kind::Arena { agent }
            | Kind::MaxWidth { agent } => return instant(cost(agent)).min(GROWS - 1),
        };
        GROWS | estimate.min(GROWS - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Items whose work is their value, capped: `(result, spent)`.
    fn spend(item: &u64, share: Share) -> ((u64, Share), u64) {
        match share {
            Share::Cap(cap) => ((*item, share), (*item).min(cap)),
            Share::Spent => ((*item, share), 0),
        }
    }

    #[test]
    fn the_shared_budget_is_charged_cheap_first_and_never_overspent() {
        // two hostile items (1000 each) among cheap ones; per item 1000
        let items: Vec<u64> = vec![1000, 1, 2, 1000, 3, 4];
        let out = decide_shared(&items, |&w| w, 1000, Some(1500), spend);
        // results in item order
        assert_eq!(
            out.iter().map(|r| r.0).collect::<Vec<_>>(),
            items,
            "item order"
        );
        // the cheap ones were decided with the full cap
        for r in [&out[1], &out[2], &out[4], &out[5]] {
            assert_eq!(r.1, Share::Cap(1000), "{r:?}");
        }
        // 1500 - 10 left: the first hostile item (position 0) gets 1000,
        // the second what is left (490), and nothing is left for more
        assert_eq!(out[0].1, Share::Cap(1000));
        assert_eq!(out[3].1, Share::Cap(490));
        let items: Vec<u64> = vec![1000, 1000, 1000, 5];
        let out = decide_shared(&items, |&w| w, 1000, Some(1500), spend);
        assert_eq!(out[3].1, Share::Cap(1000));
        assert_eq!(out[0].1, Share::Cap(1000));
        assert_eq!(out[1].1, Share::Cap(495));
        assert_eq!(out[2].1, Share::Spent);
        // no shared budget: every item gets the per-item cap
        let out = decide_shared(&items, |&w| w, 1000, None, spend);
        assert!(out.iter().all(|r| r.1 == Share::Cap(1000)));
    }

    #[test]
    fn the_shared_budget_gives_the_same_caps_with_any_thread_count() {
        let items: Vec<u64> = (0..2000u64).map(|i| (i * 7919) % 1013).collect();
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| decide_shared(&items, |&w| w / 3, 1000, Some(400_000), spend))
        };
        let one = run(1);
        assert_eq!(one, run(3));
        assert_eq!(one, run(8));
        let spent: u64 = one
            .iter()
            .map(|r| match r.1 {
                Share::Cap(c) => r.0.min(c),
                Share::Spent => 0,
            })
            .sum();
        assert!(spent <= 400_000, "{spent}");
        assert!(one.iter().any(|r| r.1 == Share::Spent));
    }

    #[test]
    fn a_budget_refuses_the_charge_that_does_not_fit_and_stays_spent() {
        let b = Budget::new(10);
        assert!(b.charge(4) && b.charge(6));
        assert_eq!(b.spent(), 10);
        assert!(!b.exhausted());
        assert!(!b.charge(1));
        assert!(b.exhausted());
        // once exhausted, even a charge of 0 is refused: the search stops
        assert!(!b.charge(0));
        assert_eq!(b.spent(), 10);
        let b = Budget::new(5);
        assert!(!b.charge(6));
        assert_eq!(b.spent(), 0);
        let b = Budget::new(u64::MAX - 1);
        assert!(b.charge(u64::MAX - 1));
        assert!(!b.charge(u64::MAX));
        let u = Budget::unlimited();
        assert!(u.charge(u64::MAX) && u.charge(u64::MAX));
        assert!(!u.exhausted());
    }
}
