//! UNTRUSTED. The paper's Algorithm 1 ("NEGOTIATECOLLISION"): token passing,
//! each hub resolving its first connected conflict with one of its moves
//! ([`super::moves`]), every pair re-checked every pass, rounds bounded and
//! repeated states detected (docs/design.md §5, `proofs/negotiation.md`).

use std::collections::HashSet;
use std::time::Instant;

use super::moves::{freeze_move, reroute_move, spacetime_move};
use super::pairs::Pairs;
use super::{round_of, token_order, Method, Outcome, Progress, Services, Settings};
use crate::plan::{Collision, Failure, Negotiation, NegotiationStatus, Round};
use crate::scenario::Scenario;
use crate::tube::Tube;

/// Runs Algorithm 1 on the initial tubes (scenario order).
///
/// Each hub turn: find the collision interval; if there is one, try the
/// moves in order — freeze and redefine (the paper's move), then reroute
/// around the other tubes' sweep over the collision window (a hub that has
/// already been redefined twice tries the reroute first, which breaks
/// head-on ping-pong). If neither is possible the hub *waits*: the conflict
/// is left to the other agents' turns. A pass in which nobody changed while
/// conflicts remain is a stalemate.
pub fn negotiate(
    scenario: &Scenario,
    initial: Vec<Tube>,
    services: &Services,
    settings: &Settings,
) -> Outcome {
    let order = token_order(scenario, settings.order);
    let mut pairs = Pairs::new(scenario, services, settings.method == Method::Paper);
    negotiate_fresh(scenario, initial, &order, services, settings, &mut pairs)
}

/// [`negotiate_from`] the initial tubes (version 0, nothing logged yet,
/// passes numbered from 1) in the given token order.
pub(crate) fn negotiate_fresh(
    scenario: &Scenario,
    initial: Vec<Tube>,
    order: &[usize],
    services: &Services,
    settings: &Settings,
    pairs: &mut Pairs,
) -> Outcome {
    let n = initial.len();
    negotiate_from(
        scenario,
        initial,
        vec![0; n],
        Vec::new(),
        order,
        1,
        services,
        settings,
        pairs,
    )
}

/// [`negotiate`] from given tube versions, after the rounds already logged,
/// with an explicit token order and numbering passes from `first`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn negotiate_from(
    scenario: &Scenario,
    initial: Vec<Tube>,
    mut versions: Vec<u32>,
    mut rounds: Vec<Round>,
    order: &[usize],
    first: u32,
    services: &Services,
    settings: &Settings,
    pairs: &mut Pairs,
) -> Outcome {
    let n = initial.len();
    let mut tubes = initial;
    let mut seen: HashSet<Vec<u64>> = HashSet::new();
    seen.insert(fingerprint(&tubes));
    let all: Vec<usize> = (0..n).collect();
    let name = |i: usize| scenario.agents[i].name.clone();
    let order_name = match settings.method {
        Method::Paper => settings.order.name(),
        m => m.name(),
    };
    let log = |rounds: Vec<Round>, status, failure| Negotiation {
        status,
        order: order_name.to_string(),
        rounds,
        failure,
        repair: None,
    };

    for iteration in first..first + settings.max_iterations {
        let mut updated = false;
        // The first unresolved conflict of this pass: (agents, window, cause).
        let mut stuck: Option<Failure> = None;
        let mut hubs_in_conflict = 0;
        for (turn, &i) in order.iter().enumerate() {
            if settings.out_of_time() {
                let left = open_conflicts(scenario, &tubes, &versions, pairs, settings);
                let status = if left.is_some() {
                    NegotiationStatus::Unresolved
                } else {
                    NegotiationStatus::Resolved
                };
                return Outcome {
                    tubes,
                    log: log(rounds, status, left),
                };
            }
            services.tell(Progress {
                placed: turn,
                agents: n,
                conflicts: hubs_in_conflict,
                stage: "repair",
            });
            // Collision interval: the first connected part of the union of
            // every window not certified disjoint (see `first_conflict`).
            let per_agent = pairs.windows(&tubes, &versions, i, &all);
            let (window, with) = match first_conflict(&per_agent) {
                Some((w, with)) => (Some(w), with),
                None => (None, Vec::new()),
            };
            let others = (0..n).filter(|&j| j != i);
            let mut round = round_of(scenario, iteration, i, others, &versions);
            let Some((t_lo, t_hi)) = window else {
                rounds.push(round);
                continue;
            };
            round.collision = Some(Collision {
                with: with.iter().map(|&j| name(j)).collect(),
                t_lo,
                t_hi,
            });
            hubs_in_conflict += 1;
            let reroute_first = versions[i] >= 2;
            let mut causes = Vec::new();
            let mut result: Option<(Tube, &'static str, Option<f64>)> = None;
            let mut attempts: Vec<u8> = Vec::new();
            if services.spacetime.is_some() {
                attempts.push(2);
            }
            attempts.extend(if reroute_first { [1, 0] } else { [0, 1] });
            for attempt in attempts {
                let r = match attempt {
                    0 => freeze_move(
                        scenario, &tubes, i, &with, &all, t_lo, t_hi, services, settings,
                    )
                    .map(|(t, t_f)| (t, "freeze", Some(t_f))),
                    1 => reroute_move(scenario, &tubes, i, &with, t_lo, t_hi, services)
                        .map(|t| (t, "reroute", None)),
                    _ => spacetime_move(scenario, &tubes, i, services)
                        .map(|t| (t, "spacetime", None)),
                };
                match r {
                    Ok(x) => {
                        result = Some(x);
                        break;
                    }
                    Err(c) => causes.push(c),
                }
            }
            match result {
                Some((tube, action, t_f)) => {
                    tubes[i] = tube;
                    versions[i] += 1;
                    updated = true;
                    round.updated.version = versions[i];
                    round.t_freeze = t_f;
                    round.action = Some(action.to_string());
                }
                None => {
                    round.action = Some("wait".to_string());
                    if stuck.is_none() {
                        let mut agents = vec![name(i)];
                        agents.extend(with.iter().map(|&j| name(j)));
                        stuck = Some(Failure {
                            agents,
                            window: [t_lo, t_hi],
                            cause: causes.join("; "),
                        });
                    }
                }
            }
            rounds.push(round);
        }
        if !updated {
            return match stuck {
                None => Outcome {
                    tubes,
                    log: log(rounds, NegotiationStatus::Resolved, None),
                },
                Some(mut f) => {
                    f.cause = format!(
                        "stalemate: no agent can resolve its conflicts ({})",
                        f.cause
                    );
                    Outcome {
                        tubes,
                        log: log(rounds, NegotiationStatus::Failed, Some(f)),
                    }
                }
            };
        }
        if !seen.insert(fingerprint(&tubes)) {
            let f = stuck.unwrap_or(Failure {
                agents: Vec::new(),
                window: [0.0, scenario.horizon],
                cause: String::new(),
            });
            return Outcome {
                tubes,
                log: log(
                    rounds,
                    NegotiationStatus::Failed,
                    Some(Failure {
                        cause: "stalemate: the tubes returned to an earlier state (negotiation would cycle)".into(),
                        ..f
                    }),
                ),
            };
        }
    }
    let last = rounds.iter().rev().find(|r| r.collision.is_some());
    let failure = Failure {
        agents: last
            .map(|r| {
                let mut a = vec![r.hub.clone()];
                a.extend(r.collision.iter().flat_map(|c| c.with.iter().cloned()));
                a
            })
            .unwrap_or_default(),
        window: last
            .and_then(|r| r.collision.as_ref().map(|c| [c.t_lo, c.t_hi]))
            .unwrap_or([0.0, scenario.horizon]),
        cause: format!(
            "round limit: conflicts remain after {} iterations",
            first + settings.max_iterations - 1
        ),
    };
    Outcome {
        tubes,
        log: log(rounds, NegotiationStatus::Failed, Some(failure)),
    }
}

/// The conflicts left among `tubes` (every pair the certifier's query does
/// not certify disjoint), as the failure of a negotiation stopped at its
/// time limit: the agents in them, the hull of their windows, and the cause;
/// `None` when there are none.
pub(crate) fn open_conflicts(
    scenario: &Scenario,
    tubes: &[Tube],
    versions: &[u32],
    pairs: &mut Pairs,
    settings: &Settings,
) -> Option<Failure> {
    let n = tubes.len();
    let mut agents: Vec<usize> = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut unchecked = false;
    for i in 0..n {
        let later: Vec<usize> = (i + 1..n).collect();
        if !later.is_empty() && settings.finish_by.is_some_and(|t| Instant::now() >= t) {
            // Out of time: the pairs among agents i.. are not checked.
            agents.extend(i..n);
            (lo, hi) = (0.0, scenario.horizon);
            unchecked = true;
            break;
        }
        for (j, w) in pairs.windows(tubes, versions, i, &later) {
            agents.extend([i, j]);
            for (a, b) in w {
                lo = lo.min(a);
                hi = hi.max(b);
            }
        }
    }
    if agents.is_empty() {
        return None;
    }
    agents.sort_unstable();
    agents.dedup();
    let limit = settings
        .stop_at
        .map(|_| "the time limit was reached".to_string())
        .unwrap_or_else(|| "negotiation stopped".to_string());
    Some(Failure {
        agents: agents
            .iter()
            .map(|&i| scenario.agents[i].name.clone())
            .collect(),
        window: [lo.max(0.0), hi.min(scenario.horizon)],
        cause: format!(
            "{limit} with {} agents still in conflict{}: the best plan found is written, unresolved",
            agents.len(),
            if unchecked {
                " or not checked"
            } else {
                ""
            }
        ),
    })
}

/// The hub's collision interval: the first connected part `[t_lo, t_hi]` of
/// the union of its conflict windows with every other agent, and the agents
/// whose windows meet it. (The paper takes the hull of *all* conflicts; a hub
/// with several separate conflicts would then wait through all of them at
/// once, often past its deadline. Later conflicts are resolved in later turns,
/// and every pair is re-checked every pass, so nothing is lost.)
pub(crate) fn first_conflict(
    per_agent: &[(usize, Vec<(f64, f64)>)],
) -> Option<((f64, f64), Vec<usize>)> {
    let mut all: Vec<(f64, f64)> = per_agent
        .iter()
        .flat_map(|(_, w)| w.iter().copied())
        .collect();
    all.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (mut lo, mut hi) = *all.first()?;
    for &(a, b) in &all[1..] {
        if a > hi {
            break;
        }
        hi = hi.max(b);
    }
    let with = per_agent
        .iter()
        .filter(|(_, w)| w.iter().any(|&(a, b)| a <= hi && b >= lo))
        .map(|(j, _)| *j)
        .collect();
    lo = lo.max(0.0);
    Some(((lo, hi), with))
}

/// Bit pattern of every coefficient and breakpoint: equal fingerprints mean
/// equal tubes (used to detect cycles).
fn fingerprint(tubes: &[Tube]) -> Vec<u64> {
    let mut h = Vec::new();
    for t in tubes {
        h.push(t.segments().len() as u64);
        for s in t.segments() {
            h.push(s.t0().to_bits());
            for k in 0..s.dim() {
                h.extend(s.lower_coeffs(k).iter().map(|x| x.to_bits()));
                h.extend(s.upper_coeffs(k).iter().map(|x| x.to_bits()));
            }
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::negotiate::Replanner;
    use crate::scenario::{self, Aabb, Syntax};
    use crate::tube::Segment;

    #[test]
    fn collision_interval_is_the_first_connected_conflict() {
        // Agent 1 conflicts over [1, 2] and [5, 6]; agent 2 over [1.5, 3];
        // agent 3 only later, over [5.5, 7]: the hub first waits for [1, 3]
        // with agents 1 and 2, not through [1, 7] with everyone.
        let per_agent = vec![
            (1, vec![(1.0, 2.0), (5.0, 6.0)]),
            (2, vec![(1.5, 3.0)]),
            (3, vec![(5.5, 7.0)]),
        ];
        let (w, with) = first_conflict(&per_agent).unwrap();
        assert_eq!(w, (1.0, 3.0));
        assert_eq!(with, vec![1, 2]);
        assert!(first_conflict(&[]).is_none());
    }

    /// Two agents on crossing straight lines through (5, 5) at t = 50 s.
    fn crossing() -> Scenario {
        let text = include_str!("../../tests/fixtures/negotiate_algorithm1-cross.toml");
        scenario::from_str(text, Syntax::Toml).unwrap()
    }

    /// A straight tube from box `from` at `t0` to the centre of `to` by `t1`,
    /// then constant until `h` (test replanner).
    fn line(from: &Aabb, to: &Aabb, t0: f64, t1: f64, h: f64) -> Vec<Segment> {
        let half: Vec<f64> = from.size().iter().map(|s| 0.4 * s).collect();
        let end_c = to.center();
        let lo_end: Vec<f64> = end_c
            .iter()
            .zip(&half)
            .map(|(c, w)| c - w.min(0.2))
            .collect();
        let hi_end: Vec<f64> = end_c
            .iter()
            .zip(&half)
            .map(|(c, w)| c + w.min(0.2))
            .collect();
        let start = from.clone();
        let mut v = vec![Segment::new(
            t0,
            t1,
            (0..2).map(|k| vec![start.lo[k], lo_end[k]]).collect(),
            (0..2).map(|k| vec![start.hi[k], hi_end[k]]).collect(),
        )
        .unwrap()];
        if t1 < h {
            v.push(
                Segment::new(
                    t1,
                    h,
                    lo_end.iter().map(|&x| vec![x]).collect(),
                    hi_end.iter().map(|&x| vec![x]).collect(),
                )
                .unwrap(),
            );
        }
        v
    }

    /// Test oracle: dense sampling (adequate for these slow, wide tubes; the
    /// real service is the certifier's continuous-time query).
    fn sampled_conflicts(a: &Tube, ra: f64, b: &Tube, rb: f64, w: [f64; 2]) -> Vec<(f64, f64)> {
        let h = a.horizon();
        let n = 20_000;
        let mut out: Vec<(f64, f64)> = Vec::new();
        for s in 0..=n {
            let t = h * s as f64 / n as f64;
            if t < w[0] || t > w[1] {
                continue;
            }
            let (al, ah) = a.eval(t);
            let (bl, bh) = b.eval(t);
            let hit = (0..al.len()).all(|k| al[k] - ra <= bh[k] + rb && bl[k] - rb <= ah[k] + ra);
            if hit {
                let dt = h / n as f64;
                match out.last_mut() {
                    Some(w) if t - w.1 <= 1.5 * dt => w.1 = t + dt,
                    _ => out.push(((t - dt).max(0.0), t + dt)),
                }
            }
        }
        out
    }

    /// Algorithm 1 with the default settings, the sampling oracle, the
    /// test's replanner and no other moves.
    fn negotiate_sampled(s: &Scenario, tubes: Vec<Tube>, replan: Replanner) -> Outcome {
        let reroute = |_: usize, _: &[Aabb]| -> Result<Vec<Segment>, String> {
            Err("no reroute in this test".into())
        };
        let sampled_disjoint = |a: &Tube, ra: f64, b: &Tube, rb: f64, w: [f64; 2]| {
            sampled_conflicts(a, ra, b, rb, w).is_empty()
        };
        let services = Services {
            conflicts: &sampled_conflicts,
            disjoint: &sampled_disjoint,
            replan,
            reroute: &reroute,
            spacetime: None,
            route: None,
            broad_phase: None,
            crowded: false,
            lattice: None,
            progress: None,
        };
        negotiate(s, tubes, &services, &Settings::default())
    }

    fn initial(s: &Scenario) -> Vec<Tube> {
        s.agents
            .iter()
            .map(|a| {
                Tube::new(
                    &a.name,
                    line(&a.start, &a.target, 0.0, a.deadline, s.horizon),
                )
                .unwrap()
            })
            .collect()
    }

    #[test]
    fn crossing_pair_is_resolved_by_a_continuous_freeze() {
        let s = crossing();
        let replan = |i: usize, from: &Aabb, t: f64| -> Result<Vec<Segment>, String> {
            let a = &s.agents[i];
            if t >= a.deadline {
                return Err("no time left".into());
            }
            Ok(line(from, &a.target, t, a.deadline, s.horizon))
        };
        let out = negotiate_sampled(&s, initial(&s), &replan);
        assert!(out.resolved(), "{:?}", out.log.failure);
        // The first hub met the other around t = 50 s and froze before it.
        let r = &out.log.rounds[0];
        let c = r.collision.as_ref().expect("a collision in round 1");
        assert!(
            c.t_lo > 30.0 && c.t_lo < 50.0 && c.t_hi > 50.0 && c.t_hi < 70.0,
            "{c:?}"
        );
        let t_f = r.t_freeze.expect("froze");
        assert!(t_f < c.t_lo);
        assert_eq!(r.updated.version, 1);
        // No conflicts remain, and the spliced tube has exact joins.
        assert!(sampled_conflicts(&out.tubes[0], 0.0, &out.tubes[1], 0.0, [0.0, 100.0]).is_empty());
        for t in &out.tubes {
            for w in t.segments().windows(2) {
                for k in 0..2 {
                    assert_eq!(w[0].lower_coeffs(k).last(), w[1].lower_coeffs(k).first());
                    assert_eq!(w[0].upper_coeffs(k).last(), w[1].upper_coeffs(k).first());
                }
            }
        }
    }

    #[test]
    fn collision_lasting_past_the_deadline_is_a_stalemate() {
        // b's target lies on a's straight route: once b has arrived it stays
        // there, so a would have to wait past its deadline.
        let mut s = crossing();
        s.agents[1].target = Aabb {
            lo: vec![4.75, 4.75],
            hi: vec![5.25, 5.25],
        };
        s.agents[1].deadline = 20.0;
        let tubes = initial(&s);
        let replan = |i: usize, from: &Aabb, t: f64| -> Result<Vec<Segment>, String> {
            Ok(line(
                from,
                &s.agents[i].target,
                t,
                s.agents[i].deadline,
                s.horizon,
            ))
        };
        let out = negotiate_sampled(&s, tubes, &replan);
        assert!(!out.resolved());
        let f = out.log.failure.expect("a failure report");
        assert!(f.cause.contains("stalemate"), "{}", f.cause);
        assert!(f.cause.contains("waiting cannot help"), "{}", f.cause);
        assert!(f.agents.contains(&"a".to_string()) && f.agents.contains(&"b".to_string()));
        // The window is where the arrived agent b is met after its deadline.
        assert!(
            f.window[0] < f.window[1] && f.window[1] > s.agents[1].deadline,
            "{f:?}"
        );
    }
}
