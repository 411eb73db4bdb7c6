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
/// agent, in scenario order), when the team has one and every pair of it is
/// certified apart; `None` otherwise (no lattice service, no plan, a tube
/// that is malformed, a pair in conflict, or `cancel`: another plan was
/// found). Tells the progress sink whether it was taken (stages `lattice
/// plan …`).
pub(crate) fn lattice_plan(
    scenario: &Scenario,
    initial: &[Tube],
    services: &Services,
    settings: &Settings,
    cancel: &(dyn Fn() -> bool + Sync),
) -> Option<(Vec<Tube>, Vec<u32>, Vec<Round>)> {
    let plan = services.lattice?;
    let n = initial.len();
    let tell = |stage| {
        services.tell(Progress {
            placed: n,
            agents: n,
            conflicts: n,
            stage,
        })
    };
    let segments = plan(cancel);
    if cancel() {
        // Another plan was found: the lattice plan could not be taken.
        return None;
    }
    let Ok(segments) = segments else {
        tell("lattice plan not taken: no plan with every agent on time");
        return None;
    };
    tell("lattice plan: every agent on time, certifying pairs");
    let tubes: Vec<Tube> = initial
        .iter()
        .zip(segments)
        .map(|(t, s)| Tube::new(t.agent(), s).ok())
        .collect::<Option<_>>()?;
    let versions = vec![1u32; tubes.len()];
    let mut pairs = Pairs::new(scenario, services, false);
    let open = open_conflicts(scenario, &tubes, &versions, &mut pairs, settings);
    if open.is_some() {
        tell("lattice plan not taken: a pair is not certified");
        return None;
    }
    tell("lattice plan taken: every agent on time, every pair certified");
    let rounds = (0..tubes.len())
        .map(|i| {
            let mut r = super::round_of(scenario, 1, i, [], &versions);
            r.action = Some("spacetime".into());
            r
        })
        .collect();
    Some((tubes, versions, rounds))
}
