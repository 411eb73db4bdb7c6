//! Random valid scenarios (`tubecert gen`), deterministic for a seed.
//!
//! Lives next to the synthesizer rather than in `scenario/`: it is an
//! untrusted producer used by benchmarks, property tests and campaigns, and
//! its choices (room around starts and targets, generous deadlines) are made
//! so that synthesis has a fair chance — the scenario module only defines and
//! validates the format. Every generated text is run through the validator
//! before it is returned, so the output always passes `tubecert validate`.
//!
//! What is planted: starts and targets are `0.5`-wide boxes, pairwise
//! separated by a gap; no obstacle comes within `radius + max_width + 0.2` of
//! any of them (so they are free and roomy); deadlines allow the Manhattan
//! distance twice over at the wall speed the input bound leaves
//! (`g_min·ū − w̄`), plus ten seconds. The arena grows with the number of
//! agents so that the density stays about that of ten agents in 10 m.

use std::fmt::Write;

use crate::scenario::{self, Scenario, Syntax};

/// SplitMix64: a tiny, well-mixed PRNG; enough for scenario generation and
/// stable across platforms and versions (unlike an external crate's).
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// Seeded generator.
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64(seed)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[a, b)`.
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
}

/// Generator parameters.
#[derive(Debug, Clone)]
pub struct GenParams {
    /// Number of agents (≥ 1).
    pub agents: usize,
    /// Dimension (2 or 3).
    pub dim: usize,
    /// Number of obstacles.
    pub obstacles: usize,
    /// Seed.
    pub seed: u64,
    /// Body radius of every agent.
    pub radius: f64,
    /// Input bound `ū` of every agent (`None`: unbounded).
    pub input_bound: Option<f64>,
}

impl GenParams {
    /// Defaults for everything but the counts and the seed.
    pub fn new(agents: usize, dim: usize, obstacles: usize, seed: u64) -> GenParams {
        GenParams {
            agents,
            dim,
            obstacles,
            seed,
            radius: 0.05,
            input_bound: Some(1.0),
        }
    }
}

/// Why no scenario was generated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenError {
    /// Bad parameters.
    #[error("{0}")]
    Params(String),
    /// Could not place everything after many attempts.
    #[error("could not place {what} after {attempts} attempts; ask for fewer obstacles or agents")]
    Crowded {
        /// What did not fit.
        what: String,
        /// Attempts made.
        attempts: usize,
    },
    /// The generated text failed validation (a generator bug).
    #[error("generated scenario is invalid: {0}")]
    Invalid(String),
}

const SET: f64 = 0.5;
const MIN_WIDTH: f64 = 0.1;
const MAX_WIDTH: f64 = 0.4;
const DISTURBANCE: f64 = 0.02;
const GAIN_MIN: f64 = 0.8;
const GAIN_MAX: f64 = 1.2;

fn round2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

fn vec_str(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", parts.join(", "))
}

/// L∞ gap between two boxes (negative when they overlap).
fn gap(alo: &[f64], ahi: &[f64], blo: &[f64], bhi: &[f64]) -> f64 {
    (0..alo.len())
        .map(|k| (blo[k] - ahi[k]).max(alo[k] - bhi[k]))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Generates a scenario: its TOML text and the validated model.
pub fn generate(p: &GenParams) -> Result<(String, Scenario), GenError> {
    if !(p.dim == 2 || p.dim == 3) {
        return Err(GenError::Params(format!(
            "--dim must be 2 or 3, found {}",
            p.dim
        )));
    }
    if p.agents == 0 || p.agents > scenario::validate::MAX_AGENTS {
        return Err(GenError::Params(format!(
            "--agents must be 1 to {}, found {}",
            scenario::validate::MAX_AGENTS,
            p.agents
        )));
    }
    if p.obstacles > scenario::validate::MAX_OBSTACLES {
        return Err(GenError::Params(format!(
            "--obstacles must be at most {}",
            scenario::validate::MAX_OBSTACLES
        )));
    }
    let d = p.dim;
    let mut rng = SplitMix64::new(p.seed);
    let side = (10.0 * (p.agents as f64 / 10.0).powf(1.0 / d as f64).max(1.0) * 2.0).ceil() / 2.0;

    // Starts and targets: 2N boxes, pairwise separated.
    let mut sets: Vec<(Vec<f64>, Vec<f64>)> = Vec::with_capacity(2 * p.agents);
    let sep = 0.3;
    let budget = 2000 * (p.agents + 10);
    let mut attempts = 0;
    let mut place = |rng: &mut SplitMix64,
                     sets: &mut Vec<(Vec<f64>, Vec<f64>)>,
                     near: Option<&[f64]>|
     -> Result<(), GenError> {
        loop {
            attempts += 1;
            if attempts > budget {
                return Err(GenError::Crowded {
                    what: "start and target sets".into(),
                    attempts: budget,
                });
            }
            let lo: Vec<f64> = (0..d).map(|_| round2(rng.range(0.0, side - SET))).collect();
            let hi: Vec<f64> = lo.iter().map(|x| round2(x + SET)).collect();
            if sets.iter().any(|(a, b)| gap(a, b, &lo, &hi) < sep) {
                continue;
            }
            // A target should be well away from its own start (most attempts).
            if let Some(s) = near {
                let dist2: f64 = (0..d).map(|k| (lo[k] - s[k]).powi(2)).sum();
                if dist2 < (side / 3.0).powi(2) && rng.unit() < 0.95 {
                    continue;
                }
            }
            sets.push((lo, hi));
            return Ok(());
        }
    };
    for _ in 0..p.agents {
        place(&mut rng, &mut sets, None)?;
        let s = sets[sets.len() - 1].0.clone();
        place(&mut rng, &mut sets, Some(&s))?;
    }

    // Obstacles away from every set.
    let keep = p.radius + MAX_WIDTH + 0.2;
    let mut obstacles: Vec<String> = Vec::new();
    let mut tries = 0;
    let obudget = 1000 * (p.obstacles + 1);
    while obstacles.len() < p.obstacles {
        tries += 1;
        if tries > obudget {
            return Err(GenError::Crowded {
                what: format!("{} obstacles", p.obstacles),
                attempts: obudget,
            });
        }
        let kind = rng.unit();
        let big = side / 6.0;
        let (shape, lo, hi) = if kind < 0.5 {
            let lo: Vec<f64> = (0..d).map(|_| round2(rng.range(0.0, side - 0.3))).collect();
            let hi: Vec<f64> = lo
                .iter()
                .map(|x| round2((x + rng.range(0.3, big)).min(side)))
                .collect();
            (
                format!("box = {{ lo = {}, hi = {} }}", vec_str(&lo), vec_str(&hi)),
                lo,
                hi,
            )
        } else if kind < 0.75 {
            let r = round2(rng.range(0.2, big / 2.0));
            let c: Vec<f64> = (0..d).map(|_| round2(rng.range(r, side - r))).collect();
            let lo: Vec<f64> = c.iter().map(|x| x - r).collect();
            let hi: Vec<f64> = c.iter().map(|x| x + r).collect();
            (
                format!("ball = {{ center = {}, radius = {r:?} }}", vec_str(&c)),
                lo,
                hi,
            )
        } else {
            let r = rng.range(0.3, big / 2.0);
            let c: Vec<f64> = (0..d).map(|_| rng.range(r, side - r)).collect();
            let count = 5 + (rng.next_u64() % 4) as usize;
            let pts: Vec<Vec<f64>> = (0..count)
                .map(|_| (0..d).map(|k| round2(c[k] + rng.range(-r, r))).collect())
                .collect();
            let lo: Vec<f64> = (0..d)
                .map(|k| pts.iter().map(|q| q[k]).fold(f64::INFINITY, f64::min))
                .collect();
            let hi: Vec<f64> = (0..d)
                .map(|k| pts.iter().map(|q| q[k]).fold(f64::NEG_INFINITY, f64::max))
                .collect();
            let list: Vec<String> = pts.iter().map(|q| vec_str(q)).collect();
            (
                format!("convex = {{ points = [{}] }}", list.join(", ")),
                lo,
                hi,
            )
        };
        if sets.iter().any(|(a, b)| gap(a, b, &lo, &hi) < keep) {
            continue;
        }
        obstacles.push(shape);
    }

    let v = GAIN_MIN * p.input_bound.unwrap_or(1.0) - DISTURBANCE;
    let mut t = String::new();
    let name = format!("gen-{d}d-a{}-o{}-s{}", p.agents, p.obstacles, p.seed);
    // Writing to a String cannot fail.
    let _ = writeln!(
        t,
        "# Generated by `tubecert gen --agents {} --dim {d} --obstacles {} --seed {} --radius {:?} --input-bound {:?}`.",
        p.agents,
        p.obstacles,
        p.seed,
        p.radius,
        p.input_bound.unwrap_or(0.0)
    );
    let _ = writeln!(t, "format = \"tubecert-scenario/v1\"");
    let _ = writeln!(t, "name = \"{name}\"");
    let _ = writeln!(
        t,
        "description = \"random scenario: {} agents, {} obstacles, dimension {d}, seed {}\"",
        p.agents, p.obstacles, p.seed
    );
    let _ = writeln!(t, "dimension = {d}\n");
    let _ = writeln!(
        t,
        "[arena]\nlo = {}\nhi = {}\n",
        vec_str(&vec![0.0; d]),
        vec_str(&vec![side; d])
    );
    for (i, o) in obstacles.iter().enumerate() {
        let _ = writeln!(t, "[[obstacles]]\nname = \"O{}\"\n{o}\n", i + 1);
    }
    let _ = writeln!(t, "[defaults]");
    let _ = writeln!(t, "radius = {:?}", p.radius);
    let _ = writeln!(t, "disturbance = {DISTURBANCE:?}");
    let _ = writeln!(t, "min_width = {MIN_WIDTH:?}\nmax_width = {MAX_WIDTH:?}");
    let _ = writeln!(
        t,
        "dynamics = {{ model = \"single_integrator\", gain_min = {GAIN_MIN:?}, gain_max = {GAIN_MAX:?} }}"
    );
    let _ = writeln!(t, "controller = {{ gain = 1.0 }}");
    if let Some(u) = p.input_bound {
        let _ = writeln!(t, "input_bound = {u:?}");
    }
    let _ = writeln!(t);
    for i in 0..p.agents {
        let (slo, shi) = &sets[2 * i];
        let (tlo, thi) = &sets[2 * i + 1];
        let manhattan: f64 = (0..d).map(|k| (tlo[k] - slo[k]).abs()).sum();
        let deadline = (2.0 * manhattan / v + 10.0).ceil();
        let _ = writeln!(t, "[[agents]]\nname = \"agent-{}\"", i + 1);
        let _ = writeln!(
            t,
            "start = {{ lo = {}, hi = {} }}",
            vec_str(slo),
            vec_str(shi)
        );
        let _ = writeln!(
            t,
            "target = {{ lo = {}, hi = {} }}",
            vec_str(tlo),
            vec_str(thi)
        );
        let _ = writeln!(t, "deadline = {deadline:?}\n");
    }
    let s = scenario::from_str(&t, Syntax::Toml).map_err(|e| {
        let issues: Vec<String> = e.issues().iter().map(|i| i.to_string()).collect();
        GenError::Invalid(issues.join("; "))
    })?;
    Ok((t, s))
}

/// The antipodal circle (`tubecert gen --layout circle`): `agents` robots
/// spaced evenly on a circle in the plane, each going to the point opposite
/// its start (its target is the start set of the robot across), no
/// obstacles. The circle's radius is at least 3 m and grows with the count so
/// that neighbouring start sets (0.5 m) stay 0.4 m apart and a tube of the
/// largest width (0.4 m) passes between them; the arena leaves 1.5 m around
/// the circle. Deadlines follow the rule of [`generate`] (twice the Manhattan
/// distance at the wall speed, plus ten seconds). Everything the generator
/// writes passes validation.
pub fn circle(p: &GenParams) -> Result<(String, Scenario), GenError> {
    if p.agents < 2 || p.agents > scenario::validate::MAX_AGENTS {
        return Err(GenError::Params(format!(
            "--agents must be 2 to {} for the circle, found {}",
            scenario::validate::MAX_AGENTS,
            p.agents
        )));
    }
    if p.dim != 2 {
        return Err(GenError::Params(format!(
            "the circle layout is planar: --dim must be 2, found {}",
            p.dim
        )));
    }
    let n = p.agents;
    let chord = SET + 0.4 + MAX_WIDTH;
    let radius = round2((chord / (2.0 * (std::f64::consts::PI / n as f64).sin())).max(3.0));
    let centre = radius + 1.5 + SET;
    let side = 2.0 * centre;
    let v = GAIN_MIN * p.input_bound.unwrap_or(1.0) - DISTURBANCE;
    let set_at = |k: usize| -> (Vec<f64>, Vec<f64>) {
        let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        let c = [centre + radius * a.cos(), centre + radius * a.sin()];
        let lo: Vec<f64> = c.iter().map(|x| round2(x - 0.5 * SET)).collect();
        let hi: Vec<f64> = lo.iter().map(|x| round2(x + SET)).collect();
        (lo, hi)
    };
    let mut t = String::new();
    let name = format!("antipodal-circle-{n}");
    let _ = writeln!(
        t,
        "# Generated by `tubecert gen --layout circle --agents {n} --radius {:?} --input-bound {:?}`.",
        p.radius,
        p.input_bound.unwrap_or(0.0)
    );
    let _ = writeln!(t, "format = \"tubecert-scenario/v1\"");
    let _ = writeln!(t, "name = \"{name}\"");
    let _ = writeln!(
        t,
        "description = \"antipodal circle: {n} robots on a circle of radius {radius:?} m, each to the opposite point, no obstacles\""
    );
    let _ = writeln!(t, "dimension = 2\n");
    let _ = writeln!(
        t,
        "[arena]\nlo = {}\nhi = {}\n",
        vec_str(&[0.0, 0.0]),
        vec_str(&[side, side])
    );
    let _ = writeln!(t, "[defaults]");
    let _ = writeln!(t, "radius = {:?}", p.radius);
    let _ = writeln!(t, "disturbance = {DISTURBANCE:?}");
    let _ = writeln!(t, "min_width = {MIN_WIDTH:?}\nmax_width = {MAX_WIDTH:?}");
    let _ = writeln!(
        t,
        "dynamics = {{ model = \"single_integrator\", gain_min = {GAIN_MIN:?}, gain_max = {GAIN_MAX:?} }}"
    );
    let _ = writeln!(t, "controller = {{ gain = 1.0 }}");
    if let Some(u) = p.input_bound {
        let _ = writeln!(t, "input_bound = {u:?}");
    }
    let _ = writeln!(t);
    for i in 0..n {
        let (slo, shi) = set_at(i);
        let (tlo, thi) = set_at((i + n / 2) % n);
        let manhattan: f64 = (0..2).map(|k| (tlo[k] - slo[k]).abs()).sum();
        let deadline = (2.0 * manhattan / v + 10.0).ceil();
        let _ = writeln!(t, "[[agents]]\nname = \"robot-{}\"", i + 1);
        let _ = writeln!(
            t,
            "start = {{ lo = {}, hi = {} }}",
            vec_str(&slo),
            vec_str(&shi)
        );
        let _ = writeln!(
            t,
            "target = {{ lo = {}, hi = {} }}",
            vec_str(&tlo),
            vec_str(&thi)
        );
        let _ = writeln!(t, "deadline = {deadline:?}\n");
    }
    let s = scenario::from_str(&t, Syntax::Toml).map_err(|e| {
        let issues: Vec<String> = e.issues().iter().map(|i| i.to_string()).collect();
        GenError::Invalid(issues.join("; "))
    })?;
    Ok((t, s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_the_reference_sequence() {
        // First outputs of SplitMix64 seeded with 0 (Vigna's reference code).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn same_seed_same_text_and_valid_in_both_dimensions() {
        for dim in [2, 3] {
            let p = GenParams::new(5, dim, 10, 7);
            let (a, s) = generate(&p).unwrap();
            let (b, _) = generate(&p).unwrap();
            assert_eq!(a, b);
            assert_eq!(s.agents.len(), 5);
            assert_eq!(s.obstacles.len(), 10);
            assert_eq!(s.dimension, dim);
            let (c, _) = generate(&GenParams::new(5, dim, 10, 8)).unwrap();
            assert_ne!(a, c);
        }
    }

    #[test]
    fn circle_targets_are_the_antipodal_starts() {
        let (_, s) = circle(&GenParams::new(8, 2, 0, 0)).unwrap();
        assert_eq!(s.agents.len(), 8);
        assert!(s.obstacles.is_empty());
        for i in 0..8 {
            assert_eq!(s.agents[i].target, s.agents[(i + 4) % 8].start);
        }
        assert!(circle(&GenParams::new(8, 3, 0, 0)).is_err());
        assert!(circle(&GenParams::new(1, 2, 0, 0)).is_err());
    }

    #[test]
    fn bad_parameters_are_errors() {
        assert!(matches!(
            generate(&GenParams::new(1, 4, 0, 0)),
            Err(GenError::Params(_))
        ));
        assert!(matches!(
            generate(&GenParams::new(0, 2, 0, 0)),
            Err(GenError::Params(_))
        ));
    }
}
