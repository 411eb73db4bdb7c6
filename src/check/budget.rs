//! TRUSTED. The work budget searches are charged against, in deterministic
//! kernel operations (the unit is documented at
//! [`super::Settings::max_work`]).

use std::cell::Cell;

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

#[cfg(test)]
mod tests {
    use super::*;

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
