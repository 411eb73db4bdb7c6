//! Counterexample files (`tubecert-counterexample/v1`, JSON) and their replay.
//!
//! A counterexample holds **values**, not only a seed: the initial state, the
//! drawn model parameters, the realised disturbance trace (piecewise
//! constant: `w` from each point's `t` to the next point's), the simulation
//! settings, which agent and tube (SHA-256 of the tube's canonical JSON), the
//! scenario and plan hashes, and the violation found (time, component,
//! normalised error). The shrunk adversary program and the seed/case that
//! produced it are kept for the record; replay does not need them.
//!
//! ```json
//! { "format": "tubecert-counterexample/v1",
//!   "scenario": "paper-robots-2d", "scenario_sha256": "…", "plan_sha256": "…",
//!   "agent": "robot-1", "tube_sha256": "…", "model": "omni",
//!   "kappa": 1.0, "disturbance_bound": 0.05,
//!   "settings": { "step": 0.007, "stiffness": 1.0, "min_step": 1e-18,
//!                 "sample_period": 0.5, "input_bound": null, "max_substeps": 2000000,
//!                 "settle_time": 0.7 },
//!   "initial_state": [5.2, 9.7, 0.1], "gains": [],
//!   "disturbance": [ { "t": 0.0, "w": [0.05, -0.05, 0.05] }, … ],
//!   "violation": { "t": 0.5, "dim": 0, "e": 1.7 },
//!   "seed": 0, "case": 3, "adversary": "all", "initial_errors": [0.1, 0.4, 0.2],
//!   "program": [ … ] }
//! ```
//!
//! [`replay`] re-simulates from these values (the trace played open loop) and
//! reports whether the same violation occurs at the same time. The recorded
//! trace marks every switch the original run stepped onto, so the replay
//! takes the same substeps; the property tests check that the violation
//! (time, component, error) comes out identical.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::adversary::{AdversaryKind, CaseInput, Piece, TraceDisturbance, TracePoint};
use super::{
    check_settings, finite, model_name, plan_sha256, tube_sha256s, AgentSetup, CampaignConfig,
    FalsifyError,
};
use crate::control::{simulate, SimResult, SimSettings, State, MAX_STATE_DIM};
use crate::plan::Plan;
use crate::scenario::Scenario;

/// The format tag of counterexample files.
pub const COUNTEREXAMPLE_FORMAT: &str = "tubecert-counterexample/v1";

/// The default directory for counterexamples (relative to the working directory).
pub const DEFAULT_DIR: &str = "tubecert-counterexamples";

/// Most trace points accepted in a file.
pub const MAX_TRACE_POINTS: usize = 10_000_000;

/// Where and how the state left its tube.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViolationRecord {
    /// Time (s).
    pub t: f64,
    /// Component (for omni, 2 is the heading).
    pub dim: usize,
    /// Normalised error (`None` when not finite).
    pub e: Option<f64>,
}

/// Which campaign case a counterexample came from (kept for the record).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Origin {
    /// The campaign's seed.
    pub seed: u64,
    /// The case index.
    pub case: u64,
    /// The campaign's adversary.
    pub adversary: AdversaryKind,
}

impl Origin {
    /// Case `case` of the campaign `cfg`.
    pub fn of(cfg: &CampaignConfig, case: u64) -> Origin {
        Origin {
            seed: cfg.seed,
            case,
            adversary: cfg.adversary,
        }
    }
}

/// A saved counterexample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Counterexample {
    /// Always [`COUNTEREXAMPLE_FORMAT`].
    pub format: String,
    /// Scenario name.
    pub scenario: String,
    /// Scenario canonical SHA-256.
    pub scenario_sha256: String,
    /// Plan canonical SHA-256.
    pub plan_sha256: String,
    /// The agent.
    pub agent: String,
    /// SHA-256 of the agent's tube.
    pub tube_sha256: String,
    /// Model name.
    pub model: String,
    /// κ.
    pub kappa: f64,
    /// `w̄`.
    pub disturbance_bound: f64,
    /// Simulation settings.
    pub settings: SimSettings,
    /// Initial state (one entry per controlled component).
    #[serde(deserialize_with = "crate::falsify::adversary::components")]
    pub initial_state: Vec<f64>,
    /// Single-integrator gains (empty for the other models).
    #[serde(deserialize_with = "crate::falsify::adversary::components")]
    pub gains: Vec<f64>,
    /// The realised disturbance, piecewise constant.
    pub disturbance: Vec<TracePoint>,
    /// The violation.
    pub violation: ViolationRecord,
    /// Campaign seed, written as a decimal string (canonical JSON numbers
    /// are exact only up to 2^53, and reports and certificates that embed
    /// a counterexample are hashed as canonical JSON); a JSON number (older
    /// files) is read too.
    #[serde(with = "seed_text")]
    pub seed: u64,
    /// Case index.
    pub case: u64,
    /// Adversary of the campaign.
    pub adversary: AdversaryKind,
    /// The shrunk case's initial normalised errors.
    #[serde(deserialize_with = "crate::falsify::adversary::components")]
    pub initial_errors: Vec<f64>,
    /// The shrunk case's adversary program.
    pub program: Vec<Piece>,
}

impl Counterexample {
    /// A counterexample from a shrunk case and its recorded run; `origin`
    /// says which campaign case it came from.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        scenario: &Scenario,
        scenario_sha256: &str,
        plan_sha256: &str,
        s: &AgentSetup,
        origin: Origin,
        input: &CaseInput,
        run: &SimResult,
        trace: Vec<TracePoint>,
    ) -> Counterexample {
        let x0 = s.initial_state(input);
        let v = run.violation.unwrap_or(crate::control::Violation {
            t: run.t_end,
            dim: 0,
            e: f64::NAN,
        });
        Counterexample {
            format: COUNTEREXAMPLE_FORMAT.to_string(),
            scenario: scenario.name.clone(),
            scenario_sha256: scenario_sha256.to_string(),
            plan_sha256: plan_sha256.to_string(),
            agent: s.agent.name.clone(),
            tube_sha256: s.tube_sha256.clone(),
            model: model_name(&s.agent.dynamics).to_string(),
            kappa: s.agent.controller.gain,
            disturbance_bound: s.agent.disturbance,
            settings: s.settings,
            initial_state: (0..s.state_dim()).map(|k| x0[k]).collect(),
            gains: input.gains.clone(),
            disturbance: trace,
            violation: ViolationRecord {
                t: v.t,
                dim: v.dim,
                e: finite(v.e),
            },
            seed: origin.seed,
            case: origin.case,
            adversary: origin.adversary,
            initial_errors: input.e0.clone(),
            program: input.program.clone(),
        }
    }

    /// The file name it is saved under.
    pub fn file_name(&self) -> String {
        let clean = |s: &str| -> String {
            s.chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                        c
                    } else {
                        '_'
                    }
                })
                .collect()
        };
        format!(
            "{}-{}-seed{}-case{}.json",
            clean(&self.scenario),
            clean(&self.agent),
            self.seed,
            self.case
        )
    }

    /// Pretty JSON (shortest round-trip numbers, so values read back are
    /// bit-identical).
    pub fn to_json_string(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("counterexample numbers are finite");
        s.push('\n');
        s
    }

    /// Writes it into `dir` (created if needed) and returns the path: the
    /// file is claimed among the command's `outputs` first (never one of
    /// its inputs) and written whole ([`crate::output`]).
    pub fn save(
        &self,
        dir: &Path,
        outputs: &mut crate::output::Outputs,
    ) -> Result<PathBuf, crate::output::OutputError> {
        crate::output::create_dir(dir)?;
        let path = dir.join(self.file_name());
        outputs.claim("a counterexample", &path)?;
        crate::output::write(&path, self.to_json_string())?;
        Ok(path)
    }

    /// Parses a counterexample file's text.
    pub fn from_json_str(text: &str) -> Result<Counterexample, FalsifyError> {
        let cx: Counterexample = crate::json::read_strict(text).map_err(|e| match e {
            crate::json::ReadError::Strict(e) => {
                FalsifyError::Counterexample(format!("JSON error: {e}"))
            }
            crate::json::ReadError::Typed(e) => {
                FalsifyError::Counterexample(format!("{}: {}", e.path(), e.inner()))
            }
        })?;
        if cx.format != COUNTEREXAMPLE_FORMAT {
            return Err(FalsifyError::Counterexample(format!(
                "unsupported format {:?}: expected {COUNTEREXAMPLE_FORMAT:?}",
                cx.format
            )));
        }
        Ok(cx)
    }

    /// Reads a counterexample file.
    pub fn load(path: &Path) -> Result<Counterexample, FalsifyError> {
        let text = crate::input::read_text(path, crate::json::MAX_JSON_BYTES as u64)
            .map_err(|e| FalsifyError::Counterexample(format!("cannot read {e}")))?;
        Counterexample::from_json_str(&text)
    }
}

/// The result of a replay.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayOutcome {
    /// The re-simulation.
    pub result: SimResult,
    /// A violation occurred at the recorded time, in the recorded component.
    pub reproduced: bool,
}

/// Re-simulates a counterexample against its scenario and plan (checked by
/// hash), from the stored values alone.
pub fn replay(
    scenario: &Scenario,
    plan: &Plan,
    cx: &Counterexample,
) -> Result<ReplayOutcome, FalsifyError> {
    let bad = |m: String| FalsifyError::Counterexample(m);
    plan.validate_against(scenario)?;
    let sh = scenario.canonical_sha256();
    if cx.scenario_sha256 != sh {
        return Err(bad(format!(
            "made for another scenario: recorded scenario_sha256 {}, this scenario hashes to {sh}",
            cx.scenario_sha256
        )));
    }
    let ph = plan_sha256(plan);
    if cx.plan_sha256 != ph {
        return Err(bad(format!(
            "made for another plan: recorded plan_sha256 {}, this plan hashes to {ph}",
            cx.plan_sha256
        )));
    }
    let agent = scenario
        .agent(&cx.agent)
        .ok_or_else(|| bad(format!("agent: no agent {:?} in the scenario", cx.agent)))?;
    let tube = plan
        .tube(&cx.agent)
        .ok_or_else(|| bad(format!("agent: no tube for {:?}", cx.agent)))?;
    let th = tube_sha256s(plan)
        .into_iter()
        .find(|(a, _)| *a == cx.agent)
        .map(|(_, h)| h)
        .unwrap_or_default();
    if cx.tube_sha256 != th {
        return Err(bad(format!(
            "tube_sha256: recorded {}, the plan's tube hashes to {th}",
            cx.tube_sha256
        )));
    }
    if cx.kappa != agent.controller.gain || cx.disturbance_bound != agent.disturbance {
        return Err(bad(
            "kappa / disturbance_bound differ from the scenario's".into()
        ));
    }
    check_settings(&cx.settings).map_err(bad)?;
    let setup = AgentSetup::new(agent, tube, th, Some(cx.settings), None)?;
    let n = setup.state_dim();
    if cx.initial_state.len() != n || cx.initial_state.iter().any(|x| !x.is_finite()) {
        return Err(bad(format!("initial_state: needs {n} finite numbers")));
    }
    if cx.disturbance.len() > MAX_TRACE_POINTS {
        return Err(bad("disturbance: too many points".into()));
    }
    let wbar = agent.disturbance;
    let mut last_t = f64::NEG_INFINITY;
    for (i, p) in cx.disturbance.iter().enumerate() {
        if !(p.t.is_finite() && p.t > last_t) {
            return Err(bad(format!(
                "disturbance[{i}].t: times must be finite and increasing"
            )));
        }
        last_t = p.t;
        if p.w.len() != n {
            return Err(bad(format!("disturbance[{i}].w: needs {n} entries")));
        }
        if let Some(k) = p.w.iter().position(|w| w.is_nan() || w.abs() > wbar) {
            return Err(bad(format!(
                "disturbance[{i}].w[{k}]: exceeds the bound {wbar}"
            )));
        }
    }
    let plant = setup
        .plant(&cx.gains)
        .map_err(|e| bad(format!("gains: {e}")))?;
    let mut x0 = State::zeros();
    for k in 0..n.min(MAX_STATE_DIM) {
        x0[k] = cx.initial_state[k];
    }
    let mut d = TraceDisturbance::new(cx.disturbance.clone());
    let result = simulate(&setup.controller(), &plant, x0, &mut d, &setup.settings);
    let reproduced = result
        .violation
        .is_some_and(|v| v.t == cx.violation.t && v.dim == cx.violation.dim);
    Ok(ReplayOutcome { result, reproduced })
}

/// The case it holds, as a campaign draws it: what a regression re-runs
/// on any tube of its agent ([`super::regressions`]).
impl Counterexample {
    /// The shrunk case's input: initial errors, gains and program.
    pub fn input(&self) -> CaseInput {
        CaseInput {
            e0: self.initial_errors.clone(),
            gains: self.gains.clone(),
            program: self.program.clone(),
        }
    }
}

/// The command that replays a saved counterexample:
/// `tubecert falsify SCENARIO PLAN --replay FILE`, each path quoted for a
/// POSIX shell where it needs to be (and the whole sanitized for logs).
pub fn replay_command(scenario: &str, plan: &str, file: &str) -> String {
    format!(
        "tubecert falsify {} {} --replay {}",
        shell_word(scenario),
        shell_word(plan),
        shell_word(file)
    )
}

/// `s` as one POSIX shell word: as it is when it holds only characters no
/// shell treats specially, else in single quotes (`'` as `'\''`).
pub fn shell_word(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./:=@%+,".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// A `u64` seed written as a decimal string, read as a JSON number or as a
/// decimal string (digits only, no leading zeros).
pub(crate) mod seed_text {
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &u64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&v.to_string())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
        // A visitor, not an untagged enum: serde buffers an untagged value
        // whole, and a hostile `seed` can be 64 MB of array.
        struct Seed;
        impl serde::de::Visitor<'_> for Seed {
            type Value = u64;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a u64 seed, as a number or a decimal string")
            }
            fn visit_u64<E: serde::de::Error>(self, n: u64) -> Result<u64, E> {
                Ok(n)
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<u64, E> {
                let ok = !s.is_empty()
                    && s.bytes().all(|b| b.is_ascii_digit())
                    && (s == "0" || !s.starts_with('0'));
                if !ok {
                    return Err(E::custom(format!(
                        "seed {s:?} is not a decimal u64 without leading zeros"
                    )));
                }
                s.parse()
                    .map_err(|_| E::custom(format!("seed {s:?} is larger than a u64")))
            }
        }
        d.deserialize_any(Seed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_component_lists_stop_at_the_state_dimension_while_read() {
        let head = r#"{"format": "tubecert-counterexample/v1", "#;
        for (field, path) in [
            (
                r#""initial_state": [0, 0, 0, 0]"#,
                "initial_state: 4 entries",
            ),
            (r#""gains": [1, 1, 1, 1, 1]"#, "gains: 5 entries"),
            (
                r#""initial_errors": [0, 0, 0, 0]"#,
                "initial_errors: 4 entries",
            ),
            (
                r#""disturbance": [{"t": 0, "w": [0, 0, 0, 0]}]"#,
                "disturbance[0].w: 4 entries",
            ),
            (
                r#""program": [{"duration": 1, "mode": {"constant": [0, 0, 0, 0]}}]"#,
                "program[0].mode.constant: 4 entries",
            ),
            (
                r#""program": [{"duration": 1, "mode": {"chatter": {"signs": [1, 1, 1, 1], "period": 1}}}]"#,
                "program[0].mode.chatter.signs: 4 entries",
            ),
        ] {
            let e = Counterexample::from_json_str(&format!("{head}{field}}}"))
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(&format!(
                    "{path} exceed the limit 3 (one per controlled component)"
                )),
                "{path}: {e}"
            );
        }
        // Three entries are read (the file is then refused for what is missing).
        let e = Counterexample::from_json_str(&format!("{head}\"initial_state\": [0, 0, 0]}}"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing field"), "{e}");
    }
}
