//! TRUSTED. A scenario with a plan that fits it, as the checker sees it:
//! the obligations it requires ([`Problem::obligations`], in their fixed
//! order), each one's time window and its claim ([`Problem::claim`]), and
//! the piece sweep that certifies the pairs in bulk ([`Problem::sweep`]).

use super::broad::{self, segment_boxes, verify_broad_boxes, SegmentBox};
use super::bulk;
use super::claims::Claim;
use super::details::margin;
use super::model::{CheckError, Kind, Obligation};
use crate::interval::Interval;
use crate::plan::Plan;
use crate::scenario::{Scenario, Shape};
use crate::tube::Tube;

/// A scenario with a plan that matches it: the checker's view of the input.
#[derive(Clone, Debug)]
pub struct Problem<'a> {
    scenario: &'a Scenario,
    tubes: Vec<&'a Tube>,
    /// Per agent, the broad-phase boxes inflated by `r + c/2`.
    boxes: Vec<Vec<SegmentBox>>,
}

impl<'a> Problem<'a> {
    /// Checks that the plan belongs to the scenario ([`Plan::validate_against`]).
    pub fn new(scenario: &'a Scenario, plan: &'a Plan) -> Result<Problem<'a>, CheckError> {
        plan.validate_against(scenario)?;
        let by_name: std::collections::HashMap<&str, &Tube> =
            plan.tubes.iter().map(|t| (t.agent(), t)).collect();
        let tubes = scenario
            .agents
            .iter()
            .map(|a| {
                by_name
                    .get(a.name.as_str())
                    .copied()
                    .ok_or_else(|| CheckError::Input(format!("no tube for agent {:?}", a.name)))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let boxes = scenario
            .agents
            .iter()
            .zip(&tubes)
            .map(|(a, t)| segment_boxes(t, broad::half_margin(a.radius, scenario.clearance)))
            .collect();
        Ok(Problem {
            scenario,
            tubes,
            boxes,
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &'a Scenario {
        self.scenario
    }

    /// The tube of agent `i` (scenario order).
    pub fn tube(&self, i: usize) -> &'a Tube {
        self.tubes[i]
    }

    /// Per agent, the broad-phase inflation `r + c/2`.
    pub fn half_margins(&self) -> Vec<Interval> {
        self.scenario
            .agents
            .iter()
            .map(|a| broad::half_margin(a.radius, self.scenario.clearance))
            .collect()
    }

    /// The piece sweep of `pairs/broad` with pieces of at most `max_piece`
    /// seconds ([`bulk`]): the number of pieces and the candidate pairs.
    /// Refused when the pieces would be more than the plan's
    /// [`bulk::piece_limit`].
    pub fn sweep(&self, max_piece: f64) -> Result<bulk::Sweep, String> {
        bulk::sweep(
            &self.tubes,
            &self.half_margins(),
            self.scenario.horizon,
            max_piece,
        )
    }

    /// The piece length the checker sweeps with: the default
    /// ([`bulk::DEFAULT_MAX_PIECE`]), lengthened until the pieces fit the
    /// plan's limit ([`bulk::fitting_max_piece`]).
    pub fn max_piece(&self) -> f64 {
        bulk::fitting_max_piece(&self.tubes, bulk::DEFAULT_MAX_PIECE)
    }

    /// Broad phase: the pair's inflated segment boxes never overlap.
    pub(crate) fn broad_disjoint(&self, a: usize, b: usize) -> bool {
        verify_broad_boxes(&self.boxes[a], &self.boxes[b])
    }

    /// The obligations of [`check`], in a fixed order: the per-agent ones
    /// ([`Problem::agent_obligations`]), `pairs/broad`, then the candidate
    /// pairs of the sweep with the checker's piece length
    /// ([`Problem::max_piece`]), lexicographically. (A plan whose sweep is
    /// refused even so — a horizon beyond 2^1023 s — gets every pair's
    /// obligation instead, [`Problem::obligations_v1`].)
    pub fn obligations(&self) -> Vec<Obligation> {
        match self.sweep(self.max_piece()) {
            Ok(sweep) => self.obligations_for(&sweep),
            Err(_) => self.obligations_v1(),
        }
    }

    /// The obligations when `sweep` certifies the pairs in bulk: per-agent
    /// ones, `pairs/broad`, then `pair/<a>/<b>` for each candidate
    /// (`O(N + K)`, never all pairs).
    pub fn obligations_for(&self, sweep: &bulk::Sweep) -> Vec<Obligation> {
        let s = self.scenario;
        let mut out = self.agent_obligations();
        out.push(self.obligation(
            Kind::PairsBroad,
            bulk::ID.to_string(),
            s.agents.iter().map(|a| a.name.clone()).collect(),
        ));
        for &(i, j) in &sweep.candidates {
            out.push(self.pair_obligation(i as usize, j as usize));
        }
        out
    }

    /// `pair/<a>/<b>` for agents `i < j`.
    fn pair_obligation(&self, i: usize, j: usize) -> Obligation {
        let (a, b) = (&self.scenario.agents[i].name, &self.scenario.agents[j].name);
        self.obligation(
            Kind::Pair { a: i, b: j },
            format!("pair/{a}/{b}"),
            vec![a.clone(), b.clone()],
        )
    }

    /// The obligations of a `tubecert-certificate/v1` certificate: the
    /// per-agent ones, then every pair `(a, b)`, `a < b`, lexicographically
    /// (quadratic; only for reading v1 certificates).
    pub fn obligations_v1(&self) -> Vec<Obligation> {
        let s = self.scenario;
        let mut out = self.agent_obligations();
        for i in 0..s.agents.len() {
            for j in i + 1..s.agents.len() {
                out.push(self.pair_obligation(i, j));
            }
        }
        out
    }

    /// Per agent (scenario order): `wellformed`, `start`, `reach-stay`,
    /// `arena`, `obstacle/…` (scenario order).
    pub fn agent_obligations(&self) -> Vec<Obligation> {
        let s = self.scenario;
        let mut out = Vec::new();
        for (i, a) in s.agents.iter().enumerate() {
            let mut kinds = vec![Kind::Wellformed { agent: i }];
            if a.check_max_width {
                kinds.push(Kind::MaxWidth { agent: i });
            }
            kinds.push(Kind::Start { agent: i });
            let windows = (0..a.windows.len()).map(|k| Kind::Window {
                agent: i,
                window: k,
            });
            kinds.extend(windows);
            kinds.push(Kind::ReachStay { agent: i });
            kinds.push(Kind::Arena { agent: i });
            for kind in kinds {
                let id = match kind {
                    Kind::Window { window, .. } => format!("window/{}/{window}", a.name),
                    _ => format!("{}/{}", kind.name(), a.name),
                };
                out.push(self.obligation(kind, id, vec![a.name.clone()]));
            }
            for (o, obs) in s.obstacles.iter().enumerate() {
                let kind = Kind::Obstacle {
                    agent: i,
                    obstacle: o,
                };
                out.push(self.obligation(
                    kind,
                    format!("obstacle/{}/{}", a.name, obs.name),
                    vec![a.name.clone()],
                ));
            }
        }
        out
    }

    pub(crate) fn obligation(&self, kind: Kind, id: String, agents: Vec<String>) -> Obligation {
        Obligation {
            id,
            kind,
            agents,
            window: self.window(&kind),
        }
    }

    /// The window `[w0, w1]` of an obligation (closed).
    pub fn window(&self, kind: &Kind) -> [f64; 2] {
        let s = self.scenario;
        let h = s.horizon;
        match *kind {
            Kind::Start { .. } => [0.0, 0.0],
            Kind::ReachStay { agent } => [s.agents[agent].deadline.min(h), h],
            Kind::Window { agent, window } => {
                let w = &s.agents[agent].windows[window];
                [w.from, w.to]
            }
            Kind::Obstacle { obstacle, .. } => s.obstacles[obstacle].active_window(h),
            _ => [0.0, h],
        }
    }

    /// The claim of an obligation; `None` for `pairs/broad`, which is
    /// decided by the sweep ([`bulk`]), not by branch-and-bound.
    pub(crate) fn claim(&self, kind: &Kind) -> Option<Claim<'a>> {
        let s = self.scenario;
        let c = s.clearance;
        Some(match *kind {
            Kind::PairsBroad => return None,
            Kind::Wellformed { agent } => Claim::Width {
                tube: self.tubes[agent],
                wmin: Interval::point(s.agents[agent].min_width),
            },
            Kind::Start { agent } => Claim::Contain {
                tube: self.tubes[agent],
                set: s.agents[agent].start.to_ibox(),
                rho: Interval::ZERO,
                set_name: "start set",
            },
            Kind::ReachStay { agent } => Claim::Contain {
                tube: self.tubes[agent],
                set: s.agents[agent].target.to_ibox(),
                rho: Interval::ZERO,
                set_name: "target set",
            },
            Kind::MaxWidth { agent } => Claim::MaxWidth {
                tube: self.tubes[agent],
                wmax: Interval::point(s.agents[agent].max_width),
            },
            Kind::Window { agent, window } => Claim::Contain {
                tube: self.tubes[agent],
                set: s.agents[agent].windows[window].set.to_ibox(),
                rho: Interval::ZERO,
                set_name: "window set",
            },
            Kind::Arena { agent } => Claim::Contain {
                tube: self.tubes[agent],
                set: s.arena.to_ibox(),
                rho: margin(&[s.agents[agent].radius]),
                set_name: "arena",
            },
            Kind::Obstacle { agent, obstacle } => {
                let tube = self.tubes[agent];
                let rho = margin(&[s.agents[agent].radius, c]);
                let o = &s.obstacles[obstacle];
                match &o.shape {
                    Shape::Box(b) => Claim::Box {
                        tube,
                        o: b.to_ibox(),
                        rho,
                        name: &o.name,
                    },
                    Shape::Ball { center, radius } => Claim::Ball {
                        tube,
                        center: center.iter().map(|&x| Interval::point(x)).collect(),
                        radius: Interval::point(*radius),
                        rho,
                        name: &o.name,
                    },
                    Shape::Convex { points } => Claim::Hull {
                        tube,
                        points,
                        rho,
                        name: &o.name,
                    },
                }
            }
            Kind::Pair { a, b } => Claim::Pair {
                a: self.tubes[a],
                b: self.tubes[b],
                m: margin(&[s.agents[a].radius, s.agents[b].radius, c]),
            },
        })
    }
}
