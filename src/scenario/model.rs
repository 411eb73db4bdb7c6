//! The validated scenario: every agent field explicit, every rule of docs/formats.md §1
//! checked. Serialising it gives the *normalised* scenario, whose RFC 8785
//! canonical JSON is hashed ([`Scenario::canonical_sha256`]) and embedded in
//! certificates; the normalised form is itself a valid scenario file.
//!
//! The model reads back the normal form as it is written (`Deserialize`),
//! unvalidated: [`read_normal`](super::read_normal) reads it and applies the
//! rules the trusted path needs.

use serde::{Deserialize, Serialize};

pub use crate::geometry::{Aabb, Points, Shape};

/// The format tag of scenario files.
pub const SCENARIO_FORMAT: &str = "tubecert-scenario/v1";

/// An obstacle: static, or present only on a closed time interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Obstacle {
    /// Unique name (`[A-Za-z0-9][A-Za-z0-9_.-]*`).
    pub name: String,
    /// Its shape.
    #[serde(flatten)]
    pub shape: Shape,
    /// `active = [t0, t1]`: the obstacle exists for `t ∈ [t0, t1]` only
    /// (closed, `0 ≤ t0 ≤ t1 ≤ H`). `None` = the whole horizon, and then
    /// absent from the normalised form (so static obstacles hash as before;
    /// `active = [0, H]` is normalised to `None`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub active: Option<[f64; 2]>,
}

impl Obstacle {
    /// The closed interval on which the obstacle exists, within `[0, horizon]`.
    pub fn active_window(&self, horizon: f64) -> [f64; 2] {
        match self.active {
            Some([t0, t1]) => [t0.max(0.0), t1.min(horizon)],
            None => [0.0, horizon],
        }
    }

    /// Does the obstacle exist at some instant of the closed interval
    /// `[t0, t1]` (horizon `horizon`)?
    pub fn active_during(&self, t0: f64, t1: f64, horizon: f64) -> bool {
        let [a0, a1] = self.active_window(horizon);
        a0 <= t1 && t0 <= a1
    }
}

/// A timed window of an agent: `R(t) ⊆ box` for every `t ∈ [from, to]`
/// (closed; `from = to` is an instant).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimedWindow {
    /// The window set `W`.
    #[serde(rename = "box")]
    pub set: Aabb,
    /// Start of the interval (seconds), `0 ≤ from ≤ to`.
    pub from: f64,
    /// End of the interval (seconds), `to ≤ deadline ≤ H`.
    pub to: f64,
}

/// Simulation model of an agent (docs/design.md §3.4). Unknown to the controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model")]
pub enum Dynamics {
    /// `ẋ = G u + w`, `G` diagonal with unknown gains in `[gain_min, gain_max]`.
    #[serde(rename = "single_integrator")]
    SingleIntegrator {
        /// Smallest gain, `> 0`.
        gain_min: f64,
        /// Largest gain, `≥ gain_min`.
        gain_max: f64,
    },
    /// The paper's omnidirectional robot (2-D position plus heading θ).
    #[serde(rename = "omni")]
    Omni {
        /// The band `[θ_lo, θ_hi]` (radians) the heading is kept in, inside
        /// `(−π/2, π/2)` so that the rotation's symmetric part stays positive
        /// definite.
        heading_band: [f64; 2],
    },
    /// `ẋ = A x + B u + w` with `B + Bᵀ ≻ 0`.
    #[serde(rename = "linear")]
    Linear {
        /// `A`, `dimension × dimension`, row-major.
        a: Vec<Vec<f64>>,
        /// `B`, `dimension × dimension`, row-major.
        b: Vec<Vec<f64>>,
    },
}

/// `controller = { gain = κ }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Controller {
    /// κ `> 0`.
    pub gain: f64,
}

/// One agent, every setting explicit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Agent {
    /// Unique name (`[A-Za-z0-9][A-Za-z0-9_.-]*`, at most 64 characters).
    pub name: String,
    /// Start set `S`.
    pub start: Aabb,
    /// Target set `T`.
    pub target: Aabb,
    /// Prescribed time `t_p` (seconds), `0 < t_p ≤ horizon`.
    pub deadline: f64,
    /// Body radius `≥ 0`.
    pub radius: f64,
    /// Disturbance bound `|w|_∞ ≤ w̄`, `≥ 0`.
    pub disturbance: f64,
    /// Smallest tube width, `> 0` (checked by `wellformed/<a>`). Default when
    /// left out: half the smaller of `max_width` (if given) and the smallest
    /// side `m` of the start, target and window boxes.
    pub min_width: f64,
    /// Largest tube width for synthesis, `≥ min_width`; an obligation
    /// (`max-width/<a>`) only when [`Agent::check_max_width`] is set. Default
    /// when left out: `max(m, min_width)`, `m` as for `min_width`.
    pub max_width: f64,
    /// Check `γ_U − γ_L ≤ max_width` in every dimension on `[0, H]` as the
    /// obligation `max-width/<a>` (default `false`, then absent from the
    /// normalised form).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub check_max_width: bool,
    /// Timed windows, ordered by time, each ending by the deadline (default
    /// none, then absent from the normalised form). Obligations
    /// `window/<a>/<k>`, `k` the 0-based index.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub windows: Vec<TimedWindow>,
    /// Simulation model.
    pub dynamics: Dynamics,
    /// Controller settings.
    pub controller: Controller,
    /// Zero-order-hold period; `None` = continuous evaluation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample_period: Option<f64>,
    /// Input bound `|u|_∞ ≤ ū`; `None` = unbounded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input_bound: Option<f64>,
    /// Negotiation priority (higher first with `--order priority`).
    pub priority: i64,
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Always [`SCENARIO_FORMAT`].
    pub format: String,
    /// Scenario name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// State dimension (2 or 3).
    pub dimension: usize,
    /// `H`: the tubes cover `[0, H]` (default: the largest deadline).
    pub horizon: f64,
    /// Extra clearance `c ≥ 0` required between bodies and obstacles and
    /// between bodies (default 0).
    pub clearance: f64,
    /// The arena `X`.
    pub arena: Aabb,
    /// Static obstacles.
    pub obstacles: Vec<Obstacle>,
    /// The agents.
    pub agents: Vec<Agent>,
}

impl Scenario {
    /// Lower-case hex SHA-256 of [`Scenario::canonical_json`], hashed as
    /// written (no text held): the same scenario written as TOML or JSON,
    /// with or without `[defaults]`, has the same hash.
    pub fn canonical_sha256(&self) -> String {
        self.streamed_sha256()
            .expect("a validated scenario has only finite, f64-exact numbers")
    }

    /// [`Scenario::canonical_sha256`] with the root object's members hashed
    /// one by one in their canonical (sorted) order, and the `agents` and
    /// `obstacles` arrays element by element, each through
    /// [`crate::canonical::write_canonical`]: the canonical writer sorts an
    /// object's members by holding them until it closes, which for the root
    /// held the whole canonical `agents` array (about 300 bytes an agent,
    /// issue 23). The bytes hashed are those of [`Scenario::canonical_json`]
    /// (a test compares them on every bundled and generated scenario).
    fn streamed_sha256(&self) -> Result<String, crate::canonical::CanonicalError> {
        use crate::canonical::{write_canonical, CanonicalError, Hashing};
        fn array<T: Serialize>(h: &mut Hashing, items: &[T]) -> Result<(), CanonicalError> {
            h.push("[");
            for (i, x) in items.iter().enumerate() {
                if i > 0 {
                    h.push(",");
                }
                write_canonical(x, h)?;
            }
            h.push("]");
            Ok(())
        }
        /// `,"key":` and the value (the keys need no escaping).
        fn member<T: Serialize>(h: &mut Hashing, key: &str, v: &T) -> Result<(), CanonicalError> {
            h.push(&format!(",\"{key}\":"));
            write_canonical(v, h)
        }
        let mut h = Hashing::new();
        // the members of the root in sorted order (every member is always
        // written: none is skipped when empty)
        h.push("{\"agents\":");
        array(&mut h, &self.agents)?;
        member(&mut h, "arena", &self.arena)?;
        member(&mut h, "clearance", &self.clearance)?;
        member(&mut h, "description", &self.description)?;
        member(&mut h, "dimension", &self.dimension)?;
        member(&mut h, "format", &self.format)?;
        member(&mut h, "horizon", &self.horizon)?;
        member(&mut h, "name", &self.name)?;
        h.push(",\"obstacles\":");
        array(&mut h, &self.obstacles)?;
        h.push("}");
        Ok(h.hex())
    }

    /// The agent called `name`.
    pub fn agent(&self, name: &str) -> Option<&Agent> {
        self.agents.iter().find(|a| a.name == name)
    }
}
