//! UNTRUSTED. What producers, simulators and plots read off a tube in plain
//! `f64`: the breakpoints, the largest degree, the time derivatives of the
//! bounds. No trusted file names this one; the checker reads tubes through
//! [`Segment`]'s interval enclosures.

use super::{Segment, Tube};
use crate::poly;

impl Segment {
    /// Largest degree of any bound.
    pub fn max_degree(&self) -> usize {
        self.lower
            .iter()
            .chain(&self.upper)
            .map(|c| c.len() - 1)
            .max()
            .unwrap_or(0)
    }
}

impl Tube {
    /// Time derivatives `(dγ_L/dt, dγ_U/dt)` per dimension in plain `f64`
    /// (untrusted; for producers and simulators).
    pub fn eval_derivative(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let s = &self.segments[self.segment_index(t)];
        let tau = s.tau_f64(t);
        let len = s.t1 - s.t0;
        let d = |c: &Vec<f64>| poly::eval_f64(&poly::derivative_f64(c), tau) / len;
        (
            s.lower.iter().map(d).collect(),
            s.upper.iter().map(d).collect(),
        )
    }

    /// Breakpoints `t_0 = 0, t_1, …, H`.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = self.segments.iter().map(|s| s.t0).collect();
        b.push(self.horizon());
        b
    }
}
