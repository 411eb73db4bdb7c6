//! Queries the producers and the tests ask of the checker, outside the
//! trusted core: where two tubes are **not** certified disjoint (the
//! pairwise query negotiation is built on, [`pair_conflicts`]), and the
//! obligation of an id ([`super::Problem::obligation_by_id`]). Their answers
//! come from the same kernel as `check` — the same claims and
//! branch-and-bound — but no certificate depends on them: whatever a
//! producer makes of them, `check` decides every obligation anew.

use serde::Serialize;

use super::broad::{self, verify_broad};
use super::bulk;
use super::claims::Claim;
use super::details::margin;
use super::model::{CheckError, Counterexample, Kind, Obligation, Settings};
use super::problem::Problem;
use super::prover::run_claim;
use super::search::{Mode, Outcome};
use crate::tube::Tube;

impl Problem<'_> {
    /// The obligation with this id (as written in reports and certificates).
    pub fn obligation_by_id(&self, id: &str) -> Option<Obligation> {
        let s = self.scenario();
        let agent = |n: &str| s.agents.iter().position(|a| a.name == n);
        if id == bulk::ID {
            let agents = s.agents.iter().map(|a| a.name.clone()).collect();
            return Some(self.obligation(Kind::PairsBroad, id.to_string(), agents));
        }
        let parts: Vec<&str> = id.split('/').collect();
        let kind = match parts.as_slice() {
            ["wellformed", a] => Kind::Wellformed { agent: agent(a)? },
            ["start", a] => Kind::Start { agent: agent(a)? },
            ["reach-stay", a] => Kind::ReachStay { agent: agent(a)? },
            ["arena", a] => Kind::Arena { agent: agent(a)? },
            ["max-width", a] => {
                let agent = agent(a)?;
                if !s.agents[agent].check_max_width {
                    return None;
                }
                Kind::MaxWidth { agent }
            }
            ["window", a, k] => {
                let agent = agent(a)?;
                let window: usize = k.parse().ok()?;
                // the canonical spelling only (`01`, `+1` are not ids)
                if window.to_string() != *k || window >= s.agents[agent].windows.len() {
                    return None;
                }
                Kind::Window { agent, window }
            }
            ["obstacle", a, o] => Kind::Obstacle {
                agent: agent(a)?,
                obstacle: s.obstacles.iter().position(|x| x.name == *o)?,
            },
            ["pair", a, b] => {
                let (a, b) = (agent(a)?, agent(b)?);
                if a >= b {
                    return None;
                }
                Kind::Pair { a, b }
            }
            _ => return None,
        };
        let agents = parts[1..parts.len().min(if kind.name() == "pair" { 3 } else { 2 })]
            .iter()
            .map(|x| x.to_string())
            .collect();
        Some(self.obligation(kind, id.to_string(), agents))
    }
}

/// The answer of the pairwise query [`pair_conflicts`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairReport {
    /// Maximal time windows `[t0, t1]` not certified disjoint, in time order
    /// and disjoint from each other (adjacent slabs merged). Everything
    /// outside them is certified disjoint.
    pub conflicts: Vec<[f64; 2]>,
    /// Certain collisions found (time and both boxes), in the order found.
    pub collisions: Vec<Counterexample>,
    /// Slabs examined.
    pub slabs: u64,
    /// Work units spent ([`Settings::max_work`]).
    pub work: u64,
}

impl PairReport {
    /// Certified disjoint over the whole window.
    pub fn is_disjoint(&self) -> bool {
        self.conflicts.is_empty()
    }

    /// The hull `[t_lo, t_hi]` of the conflict windows (negotiation's
    /// collision interval), if any.
    pub fn window(&self) -> Option<[f64; 2]> {
        Some([self.conflicts.first()?[0], self.conflicts.last()?[1]])
    }
}

/// Pairwise query for negotiation: where are the tubes `a` (body radius `ra`)
/// and `b` (radius `rb`) **not** certified disjoint with clearance
/// `clearance`, over `[0, min(H_a, H_b)]`? ([`TubePair::conflicts_within`]
/// over the whole common horizon.)
pub fn pair_conflicts(
    a: &Tube,
    ra: f64,
    b: &Tube,
    rb: f64,
    clearance: f64,
    settings: &Settings,
) -> Result<PairReport, CheckError> {
    let h = a.horizon().min(b.horizon());
    TubePair::new(a, ra, b, rb, clearance).conflicts_within([0.0, h], settings)
}

/// The question of the pairwise queries: the tubes `a` (body radius `ra`)
/// and `b` (radius `rb`), to be disjoint with clearance `clearance`.
#[derive(Clone, Copy, Debug)]
pub struct TubePair<'a> {
    a: &'a Tube,
    ra: f64,
    b: &'a Tube,
    rb: f64,
    clearance: f64,
}

impl<'a> TubePair<'a> {
    /// The pair `a` (radius `ra`) and `b` (radius `rb`) with `clearance`.
    pub fn new(a: &'a Tube, ra: f64, b: &'a Tube, rb: f64, clearance: f64) -> TubePair<'a> {
        TubePair {
            a,
            ra,
            b,
            rb,
            clearance,
        }
    }

    /// Where the tubes are **not** certified disjoint within the time
    /// window `[w0, w1]` (clamped to both horizons): everything in the window
    /// outside the returned conflicts is certified disjoint. Negotiation uses
    /// it to check a frozen box over `[t_f, t_hi]` only.
    ///
    /// The answer comes from the same continuous-time branch-and-bound as the
    /// `pair` obligation (never from sampling): the conflict windows are unions
    /// of slabs that could not be certified — each either holds a certain
    /// collision (listed in `collisions`, with its time and both boxes) or was
    /// left unresolved at the settings' limits. Refuted slabs are bisected down to
    /// `settings.conflict_resolution` seconds, so the windows are tight to about
    /// that width; a refuted slab on which the bodies certainly meet throughout
    /// is not bisected (no part of it could be certified), so only a window's
    /// ends cost bisections. A disjoint answer (`conflicts` empty) is as rigorous as a
    /// certified `pair` obligation.
    ///
    /// `Err` for bad input: different dimensions, or radii or clearance that
    /// are negative or not finite.
    pub fn conflicts_within(
        &self,
        window: [f64; 2],
        settings: &Settings,
    ) -> Result<PairReport, CheckError> {
        let mode = Mode::Exhaustive {
            resolution: settings.conflict_resolution,
        };
        self.conflicts_by(window, settings, mode)
    }

    /// Are the tubes certified disjoint over the window `[w0, w1]`? Like
    /// [`TubePair::conflicts_within`], but stops at the first slab that is
    /// refuted or left unresolved (negotiation's check of a candidate frozen
    /// box).
    pub fn disjoint_within(
        &self,
        window: [f64; 2],
        settings: &Settings,
    ) -> Result<bool, CheckError> {
        let report = self.conflicts_by(window, settings, Mode::FirstRefutation)?;
        Ok(report.conflicts.is_empty())
    }

    fn conflicts_by(
        &self,
        window: [f64; 2],
        settings: &Settings,
        mode: Mode,
    ) -> Result<PairReport, CheckError> {
        let TubePair {
            a,
            ra,
            b,
            rb,
            clearance,
        } = *self;
        if a.dim() != b.dim() {
            return Err(CheckError::Input(format!(
                "tubes of {} and {} have dimensions {} and {}",
                a.agent(),
                b.agent(),
                a.dim(),
                b.dim()
            )));
        }
        for (what, x) in [
            ("radius of a", ra),
            ("radius of b", rb),
            ("clearance", clearance),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(CheckError::Input(format!(
                    "{what} must be a non-negative finite number, found {x}"
                )));
            }
        }
        let empty = PairReport {
            conflicts: Vec::new(),
            collisions: Vec::new(),
            slabs: 0,
            work: 0,
        };
        if verify_broad(
            a,
            broad::half_margin(ra, clearance),
            b,
            broad::half_margin(rb, clearance),
        ) {
            return Ok(empty);
        }
        let claim = Claim::Pair {
            a,
            b,
            m: margin(&[ra, rb, clearance]),
        };
        let h = a.horizon().min(b.horizon());
        let (w0, w1) = (window[0].max(0.0), window[1].min(h));
        if w0.is_nan() || w1.is_nan() || w0 > w1 {
            return Err(CheckError::Input(format!(
                "window [{}, {}] is empty or outside [0, {h}]",
                window[0], window[1]
            )));
        }
        let out = run_claim(&claim, [w0, w1], settings, mode);
        Ok(PairReport {
            conflicts: conflict_windows(&out),
            collisions: out.violations,
            slabs: out.examined,
            work: out.work,
        })
    }
}

/// The slabs of a search not proved (unresolved or refuted), in time order,
/// touching ones merged.
fn conflict_windows(out: &Outcome) -> Vec<[f64; 2]> {
    let mut windows: Vec<[f64; 2]> = out
        .unresolved
        .iter()
        .copied()
        .chain(out.refuted.iter().map(|(w, _)| *w))
        .collect();
    windows.sort_by(|x, y| x[0].total_cmp(&y[0]));
    let mut conflicts: Vec<[f64; 2]> = Vec::new();
    for w in windows {
        match conflicts.last_mut() {
            Some(last) if w[0] <= last[1] => last[1] = last[1].max(w[1]),
            _ => conflicts.push(w),
        }
    }
    conflicts
}

#[cfg(test)]
#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::prover::run_claim_with;
    use crate::check::NoAdvice;
    use crate::tube::Segment;

    /// A small deterministic generator (xorshift).
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }
    }

    /// A tube of `n` segments of degree 3 in `dim` dimensions over `[0, 10]`,
    /// continuous at the joins, width between 0.2 and 1 (random centres
    /// inside `[0, 4]`, so random pairs meet often).
    fn random_tube(rng: &mut Rng, name: &str, dim: usize, n: usize) -> Tube {
        let mut segs = Vec::new();
        let mut start: Vec<(f64, f64)> = (0..dim)
            .map(|_| {
                let c = rng.range(0.0, 4.0);
                let r = rng.range(0.1, 0.5);
                (c - r, c + r)
            })
            .collect();
        for i in 0..n {
            let (t0, t1) = (10.0 * i as f64 / n as f64, 10.0 * (i + 1) as f64 / n as f64);
            let (mut lower, mut upper) = (Vec::new(), Vec::new());
            let mut end = Vec::new();
            for &(l0, u0) in start.iter() {
                let mut lo = vec![l0];
                let mut up = vec![u0];
                for _ in 0..3 {
                    let c = rng.range(0.0, 4.0);
                    let r = rng.range(0.1, 0.5);
                    lo.push(c - r);
                    up.push(c + r);
                }
                end.push((lo[3], up[3]));
                lower.push(lo);
                upper.push(up);
            }
            segs.push(Segment::new(t0, t1, lower, upper).unwrap());
            start = end;
        }
        Tube::new(name, segs).unwrap()
    }

    /// Stopping at slabs violated throughout changes no conflict window of
    /// the exhaustive pairwise query (the union of the leaves is the same),
    /// and it examines fewer slabs where a window is long.
    #[test]
    fn stopping_inside_conflict_windows_keeps_every_window() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let settings = Settings::default();
        let mode = Mode::Exhaustive {
            resolution: settings.conflict_resolution,
        };
        let (mut saved, mut conflicting) = (0u64, 0);
        for case in 0..60 {
            let dim = 2 + case % 2;
            let a = random_tube(&mut rng, "a", dim, 1 + case % 3);
            let b = random_tube(&mut rng, "b", dim, 1 + (case / 3) % 3);
            let m = margin(&[rng.range(0.0, 0.3), rng.range(0.0, 0.3), 0.05]);
            let claim = Claim::Pair { a: &a, b: &b, m };
            let fast = run_claim_with(&claim, [0.0, 10.0], &settings, mode, true, &NoAdvice);
            let full = run_claim_with(&claim, [0.0, 10.0], &settings, mode, false, &NoAdvice);
            assert_eq!(
                conflict_windows(&fast),
                conflict_windows(&full),
                "case {case}"
            );
            assert!(fast.examined <= full.examined, "case {case}");
            assert!(fast.refuted.iter().all(|(w, _)| full
                .violations
                .iter()
                .any(|v| w[0] <= v.time && v.time <= w[1])));
            saved += full.examined - fast.examined;
            conflicting += usize::from(!conflict_windows(&full).is_empty());
        }
        assert!(
            conflicting >= 20,
            "the generator makes pairs that meet: {conflicting}"
        );
        assert!(
            saved > 1000,
            "long windows are not tiled: {saved} slabs saved"
        );
    }
}
