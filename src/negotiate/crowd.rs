//! UNTRUSTED. A crowded team planned whole on a lattice
//! ([`Services::lattice`], [`crate::synth::crowd::crowd_tubes`]): PIBT moves
//! the agents interleaved, in synchronous steps, where no order of
//! prioritized planning places everyone (proofs/negotiation.md, "Crowded
//! teams on a lattice"). The plan is taken only when every pair is
//! certified apart by the certifier's pairwise query; otherwise the
//! portfolio goes on as without it.

use super::algorithm1::open_conflicts;
use super::pairs::Pairs;
use super::{Progress, Services, Settings};
use crate::plan::Round;
use crate::scenario::Scenario;
use crate::tube::Tube;

/// The lattice plan's tubes, versions and log (one `spacetime` round per
/// agent, in scenario order), and whether every pair of it is certified
/// apart: when the team has one, its pairs certified unless `compare` says
/// it is only compared with a complete plan (then [`certified`] checks them
/// if it is the better); `None` otherwise (no lattice service, no plan, a
/// tube that is malformed, or a pair in conflict). Tells the progress sink
/// whether it was taken (stages `lattice plan …`).
pub(crate) fn lattice_plan(
    scenario: &Scenario,
    initial: &[Tube],
    services: &Services,
    settings: &Settings,
    compare: &(dyn Fn() -> bool + Sync),
) -> Option<(Plan, bool)> {
    let plan = services.lattice?;
    let segments = plan(compare);
    let Ok(segments) = segments else {
        tell(
            services,
            initial.len(),
            "lattice plan not taken: no plan with every agent on time",
        );
        return None;
    };
    let tubes: Vec<Tube> = initial
        .iter()
        .zip(segments)
        .map(|(t, s)| Tube::new(t.agent(), s).ok())
        .collect::<Option<_>>()?;
    if compare() {
        tell(
            services,
            tubes.len(),
            "lattice plan: every agent on time, compared with the first order's",
        );
        let versions = vec![1u32; tubes.len()];
        let rounds = rounds(scenario, &versions);
        return Some(((tubes, versions, rounds), false));
    }
    certified(scenario, tubes, services, settings).map(|p| (p, true))
}

/// A lattice plan's tubes, versions and log.
pub(crate) type Plan = (Vec<Tube>, Vec<u32>, Vec<Round>);

/// Tells the progress sink a lattice plan's `stage`.
fn tell(services: &Services, n: usize, stage: &'static str) {
    services.tell(Progress {
        placed: n,
        agents: n,
        conflicts: n,
        stage,
    })
}

/// The log of a lattice plan: one `spacetime` round per agent.
fn rounds(scenario: &Scenario, versions: &[u32]) -> Vec<Round> {
    (0..versions.len())
        .map(|i| {
            let mut r = super::round_of(scenario, 1, i, [], versions);
            r.action = Some("spacetime".into());
            r
        })
        .collect()
}

/// The lattice plan `tubes` when every pair of it is certified apart by the
/// certifier's pairwise query (its versions and log), else `None`.
pub(crate) fn certified(
    scenario: &Scenario,
    tubes: Vec<Tube>,
    services: &Services,
    settings: &Settings,
) -> Option<Plan> {
    let n = tubes.len();
    tell(
        services,
        n,
        "lattice plan: every agent on time, certifying pairs",
    );
    let versions = vec![1u32; n];
    let mut pairs = Pairs::new(scenario, services, false);
    let open = open_conflicts(scenario, &tubes, &versions, &mut pairs, settings);
    if open.is_some() {
        tell(
            services,
            n,
            "lattice plan not taken: a pair is not certified",
        );
        return None;
    }
    tell(
        services,
        n,
        "lattice plan taken: every agent on time, every pair certified",
    );
    let rounds = rounds(scenario, &versions);
    Some((tubes, versions, rounds))
}
