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

pub mod shapes;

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
    /// How deadlines are set.
    pub deadlines: Deadlines,
    /// Mixed radii and speeds: each agent's radius uniform in
    /// `[radius, 3·radius]` and input bound in `[0.5·ū, 1.5·ū]` (rounded to
    /// centimetres), drawn from the seed.
    pub mixed: bool,
}

/// How the generator sets each agent's deadline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Deadlines {
    /// Twice the Manhattan distance between the sets' lower corners at the
    /// wall speed the input bound leaves (`g_min·ū − w̄`), plus ten seconds,
    /// rounded up to a second (the generator's rule since its first
    /// version).
    Generous,
    /// `F` times the straight-line time: the Euclidean distance between the
    /// centres of the sets at that wall speed, rounded up to a tenth of a
    /// second. (At least `F` times [`crate::quality`]'s lower bound, which
    /// measures the distance in the max norm: equal along an axis, up to `√d`
    /// times more slack on a diagonal.)
    Factor(f64),
    /// The same deadline for every agent (seconds).
    Fixed(f64),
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
            deadlines: Deadlines::Generous,
            mixed: false,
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

/// A budget of attempts at placing `what`: each [`Attempts::spend`] takes
/// one, and the first past the budget is [`GenError::Crowded`].
pub(crate) struct Attempts {
    what: String,
    made: usize,
    budget: usize,
}

impl Attempts {
    pub(crate) fn new(what: String, budget: usize) -> Attempts {
        Attempts {
            what,
            made: 0,
            budget,
        }
    }

    /// One more attempt, or [`GenError::Crowded`] once the budget is spent.
    pub(crate) fn spend(&mut self) -> Result<(), GenError> {
        self.made += 1;
        if self.made > self.budget {
            return Err(GenError::Crowded {
                what: self.what.clone(),
                attempts: self.budget,
            });
        }
        Ok(())
    }
}

const SET: f64 = 0.5;
const MIN_WIDTH: f64 = 0.1;
const MAX_WIDTH: f64 = 0.4;
/// Room the generators keep between a set and an obstacle beyond the radius.
const KEEP: f64 = 0.2;
const DISTURBANCE: f64 = 0.02;
const GAIN_MIN: f64 = 0.8;
const GAIN_MAX: f64 = 1.2;

pub(super) fn round2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

pub(super) fn vec_str(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", parts.join(", "))
}

/// L∞ gap between two boxes (negative when they overlap).
pub(super) fn gap(alo: &[f64], ahi: &[f64], blo: &[f64], bhi: &[f64]) -> f64 {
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
    let mut attempts = Attempts::new("start and target sets".into(), 2000 * (p.agents + 10));
    let mut place = |rng: &mut SplitMix64,
                     sets: &mut Vec<(Vec<f64>, Vec<f64>)>,
                     near: Option<&[f64]>|
     -> Result<(), GenError> {
        loop {
            attempts.spend()?;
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
    let keep = p.largest_radius() + MAX_WIDTH + KEEP;
    let mut obstacles: Vec<String> = Vec::new();
    let what = format!("{} obstacles", p.obstacles);
    let mut tries = Attempts::new(what, 1000 * (p.obstacles + 1));
    while obstacles.len() < p.obstacles {
        tries.spend()?;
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

    let mut t = String::new();
    let name = format!("gen-{d}d-a{}-o{}-s{}", p.agents, p.obstacles, p.seed);
    header(
        &mut t,
        p,
        &format!(
            "--agents {} --dim {d} --obstacles {} --seed {}",
            p.agents, p.obstacles, p.seed
        ),
        &name,
        &format!(
            "random scenario: {} agents, {} obstacles, dimension {d}, seed {}",
            p.agents, p.obstacles, p.seed
        ),
        d,
    );
    let _ = writeln!(
        t,
        "[arena]\nlo = {}\nhi = {}\n",
        vec_str(&vec![0.0; d]),
        vec_str(&vec![side; d])
    );
    for (i, o) in obstacles.iter().enumerate() {
        let _ = writeln!(t, "[[obstacles]]\nname = \"O{}\"\n{o}\n", i + 1);
    }
    write_defaults(&mut t, p);
    let members: Vec<Member> = (0..p.agents)
        .map(|i| Member {
            name: format!("agent-{}", i + 1),
            start: sets[2 * i].clone(),
            target: sets[2 * i + 1].clone(),
        })
        .collect();
    write_agents(&mut t, p, &members)?;
    finish(t)
}

/// One agent of a generated team: name, start and target boxes.
#[derive(Debug, Clone)]
pub(super) struct Member {
    pub(super) name: String,
    pub(super) start: (Vec<f64>, Vec<f64>),
    pub(super) target: (Vec<f64>, Vec<f64>),
}

impl GenParams {
    /// The largest radius an agent can get (three times `radius` when
    /// mixed).
    pub fn largest_radius(&self) -> f64 {
        if self.mixed {
            3.0 * self.radius
        } else {
            self.radius
        }
    }

    /// The flags beyond the base ones, as written in the file's first line
    /// (empty for the generator's defaults, so their files are unchanged).
    pub(super) fn extra_flags(&self) -> String {
        let mut f = String::new();
        match self.deadlines {
            Deadlines::Generous => {}
            Deadlines::Factor(x) => f.push_str(&format!(" --deadline-factor {x:?}")),
            Deadlines::Fixed(x) => f.push_str(&format!(" --deadline {x:?}")),
        }
        if self.mixed {
            f.push_str(" --mixed");
        }
        f
    }
}

/// The head every layout writes: the command that makes it again (`flags`
/// up to the agent count, then the radius, input bound and extra flags),
/// format, name, description and dimension.
pub(super) fn header(
    t: &mut String,
    p: &GenParams,
    flags: &str,
    name: &str,
    description: &str,
    dim: usize,
) {
    // Writing to a String cannot fail.
    let _ = writeln!(
        t,
        "# Generated by `tubecert gen {flags} --radius {:?} --input-bound {:?}{}`.",
        p.radius,
        p.input_bound.unwrap_or(0.0),
        p.extra_flags()
    );
    let _ = writeln!(t, "format = \"tubecert-scenario/v1\"");
    let _ = writeln!(t, "name = \"{name}\"");
    let _ = writeln!(t, "description = \"{description}\"");
    let _ = writeln!(t, "dimension = {dim}\n");
}

/// The `[defaults]` table every layout writes.
pub(super) fn write_defaults(t: &mut String, p: &GenParams) {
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
}

/// Every agent's table: name, own radius and input bound when mixed,
/// sets, and the deadline by the rule of `p.deadlines`.
pub(super) fn write_agents(
    t: &mut String,
    p: &GenParams,
    members: &[Member],
) -> Result<(), GenError> {
    // A stream of its own, so that the layout's draws stay those of the seed.
    let mut rng = SplitMix64::new(p.seed ^ 0x6d69_7865_645f_7465);
    for m in members {
        let (slo, shi) = &m.start;
        let (tlo, thi) = &m.target;
        let (radius, input_bound) = if p.mixed {
            let r = round2(p.radius * (1.0 + 2.0 * rng.unit()));
            let u = p.input_bound.map(|u| round2(u * (0.5 + rng.unit())));
            (Some(r), u)
        } else {
            (None, None)
        };
        let v = GAIN_MIN * input_bound.or(p.input_bound).unwrap_or(1.0) - DISTURBANCE;
        let deadline = match p.deadlines {
            Deadlines::Generous => {
                let manhattan: f64 = (0..slo.len()).map(|k| (tlo[k] - slo[k]).abs()).sum();
                (2.0 * manhattan / v + 10.0).ceil()
            }
            Deadlines::Factor(f) => {
                let dist = (0..slo.len())
                    .map(|k| (0.5 * (tlo[k] + thi[k]) - 0.5 * (slo[k] + shi[k])).powi(2))
                    .sum::<f64>()
                    .sqrt();
                ((f * dist / v * 10.0).ceil() / 10.0).max(0.1)
            }
            Deadlines::Fixed(x) => x,
        };
        let _ = writeln!(t, "[[agents]]\nname = \"{}\"", m.name);
        if let Some(r) = radius {
            let _ = writeln!(t, "radius = {r:?}");
        }
        if let Some(u) = input_bound {
            let _ = writeln!(t, "input_bound = {u:?}");
        }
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
    Ok(())
}

/// Validates the text and returns it with its model.
pub(super) fn finish(t: String) -> Result<(String, Scenario), GenError> {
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
    shapes::check_count(p, 2, "circle")?;
    let n = p.agents;
    let chord = SET + 0.4 + MAX_WIDTH;
    let radius = round2((chord / (2.0 * (std::f64::consts::PI / n as f64).sin())).max(3.0));
    let centre = radius + 1.5 + SET;
    let side = 2.0 * centre;
    let set_at = |k: usize| -> (Vec<f64>, Vec<f64>) {
        let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        let c = [centre + radius * a.cos(), centre + radius * a.sin()];
        let lo: Vec<f64> = c.iter().map(|x| round2(x - 0.5 * SET)).collect();
        let hi: Vec<f64> = lo.iter().map(|x| round2(x + SET)).collect();
        (lo, hi)
    };
    let mut t = String::new();
    let name = format!("antipodal-circle-{n}");
    let description = format!(
        "antipodal circle: {n} robots on a circle of radius {radius:?} m, each to the opposite point, no obstacles"
    );
    header(
        &mut t,
        p,
        &format!("--layout circle --agents {n}"),
        &name,
        &description,
        2,
    );
    let _ = writeln!(
        t,
        "[arena]\nlo = {}\nhi = {}\n",
        vec_str(&[0.0, 0.0]),
        vec_str(&[side, side])
    );
    write_defaults(&mut t, p);
    let members: Vec<Member> = (0..n)
        .map(|i| Member {
            name: format!("robot-{}", i + 1),
            start: set_at(i),
            target: set_at((i + n / 2) % n),
        })
        .collect();
    write_agents(&mut t, p, &members)?;
    finish(t)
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
