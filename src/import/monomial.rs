//! Tubes made by other tools, given as polynomials in the **monomial**
//! basis, converted soundly into a tubecert plan (Bernstein form).
//!
//! # Input layout (`tubecert-import/v1`, JSON)
//!
//! ```json
//! {
//!   "format": "tubecert-import/v1",
//!   "scenario": "mission",
//!   "time": "global",
//!   "tubes": [
//!     { "agent": "robot",
//!       "segments": [
//!         { "t0": 0.0, "t1": 3.0,
//!           "lower": [[4.1, 0.5, -0.01], [4.2, 0.3]],
//!           "upper": [[4.6, 0.5, -0.01], [4.7, 0.3]] } ] } ]
//! }
//! ```
//!
//! - `lower[k]` / `upper[k]`: the coefficients `c_0, c_1, …, c_n` (constant
//!   first) of the lower / upper bound `Σ_j c_j x^j` of dimension `k`, degree
//!   `n ≤ 32`, lower and upper degrees may differ.
//! - `time`: `"global"` — `x = t`, absolute time (the authors' STT code);
//!   `"local"` — `x = t − t0`, seconds since the segment's start.
//! - `scenario` (optional when `--scenario` is given, which then wins): the
//!   scenario name written into the plan.
//! - Segments of a tube are contiguous (`t1` of one = `t0` of the next, bit for
//!   bit); unknown fields and duplicate keys are rejected.
//! - The lists have a plan's limits, kept while read (a hostile file costs
//!   the limits' memory, not its size's): at most 10,000 tubes,
//!   [`MAX_SEGMENTS`] segments a tube, 3 dimensions and `MAX_DEGREE + 1`
//!   coefficients a bound.
//!
//! # Soundness of the conversion
//!
//! For each bound, the monomial coefficients are composed with the affine map
//! `x = t0 + h·τ` (global) or `x = h·τ` (local), `h = t1 − t0` enclosed, and
//! converted to Bernstein form, all in outward-rounded interval arithmetic
//! ([`crate::poly::monomial_affine`], [`Bernstein::from_monomial`]). Every
//! exact Bernstein coefficient `β_i` of the source lies in the computed
//! interval `[b_i, b̄_i]`. The plan takes `b_i` for a lower bound and `b̄_i` for
//! an upper bound. Because `B_i(τ) ≥ 0` and `Σ B_i = 1` on `[0, 1]`,
//! `Σ b_i B_i(τ) ≤ Σ β_i B_i(τ)` = the source's lower bound at `t` (and
//! symmetrically for the upper bound): **the imported tube contains the
//! source tube at every instant.** Hence, for the source polynomials:
//!
//! - a certified containment (`start`, `window`, `reach-stay`, `arena`),
//!   avoidance (`obstacle`, `pair`) or width cap (`max-width`) of the
//!   imported plan holds for the source;
//! - a certified **minimum width** (`wellformed`) does **not** transfer: the
//!   imported tube is wider than the source by up to the reported widening;
//! - a **refutation** does not transfer either (the violation may lie in the
//!   widening); with widenings of a few ulps, as is typical, it lies outside
//!   the source by at most that much;
//! - **joins**: at a breakpoint, the enclosures of the two sides' values are
//!   compared. If they overlap, both sides get the same coefficient (the
//!   smaller lower / larger upper bound — a further sound widening), so the
//!   imported tube has exact C⁰ joins; this does not prove the source
//!   continuous, only that it is not discontinuous by more than the
//!   enclosures' widths. If they are disjoint, the **source is certainly
//!   discontinuous** there: the join is reported ([`Discontinuity`]) and left
//!   as it is, so `wellformed/<agent>` refutes the plan.

use std::path::Path;

use serde::Deserialize;

use super::error::{invalid, Discontinuity, ImportError, Imported};
use crate::interval::Interval;
use crate::plan::Plan;
use crate::poly::{monomial_affine, Bernstein, MAX_DEGREE};
use crate::scenario::Scenario;
use crate::tube::{Segment, Tube, MAX_SEGMENTS};

/// The format tag of import files.
pub const IMPORT_FORMAT: &str = "tubecert-import/v1";

/// Largest import file accepted, in bytes.
pub const MAX_IMPORT_BYTES: usize = crate::json::MAX_JSON_BYTES;

/// How the source's polynomials read time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimeBase {
    /// `x = t`.
    Global,
    /// `x = t − t0`.
    Local,
}

/// The import file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawImport {
    /// Always [`IMPORT_FORMAT`].
    pub format: String,
    /// Scenario name for the plan.
    pub scenario: Option<String>,
    /// Time base of the polynomials.
    pub time: TimeBase,
    /// One per agent.
    #[serde(deserialize_with = "crate::plan::tubes")]
    pub tubes: Vec<RawImportTube>,
}

/// One agent's tube.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawImportTube {
    /// The agent.
    pub agent: String,
    /// Contiguous segments in time order.
    #[serde(deserialize_with = "crate::plan::segments")]
    pub segments: Vec<RawImportSegment>,
}

/// One segment, monomial coefficients per dimension (constant first).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawImportSegment {
    /// Start time.
    pub t0: f64,
    /// End time.
    pub t1: f64,
    /// Lower bounds: `lower[k][j]` multiplies `x^j` in dimension `k`.
    #[serde(deserialize_with = "crate::plan::bounds")]
    pub lower: Vec<Vec<f64>>,
    /// Upper bounds, the same layout.
    #[serde(deserialize_with = "crate::plan::bounds")]
    pub upper: Vec<Vec<f64>>,
}

/// Parses import text strictly (duplicate keys and unknown fields rejected).
pub fn parse(text: &str) -> Result<RawImport, ImportError> {
    if text.len() > MAX_IMPORT_BYTES {
        return Err(invalid(
            "",
            format!("larger than the limit of {MAX_IMPORT_BYTES} bytes"),
        ));
    }
    super::error::read_layout(text, IMPORT_FORMAT, |r: &RawImport| &r.format)
}

/// Reads an import file ([`parse`] + [`convert`]).
pub fn load(path: &Path, scenario: Option<&Scenario>) -> Result<Imported, ImportError> {
    let text = super::error::read_text(path, MAX_IMPORT_BYTES as u64)?;
    convert(&parse(&text)?, scenario)
}

/// One bound converted: the coefficient enclosures on `[0, 1]`.
fn bound(
    c: &[f64],
    t0: f64,
    h: Interval,
    time: TimeBase,
    path: &str,
) -> Result<Vec<Interval>, ImportError> {
    if c.is_empty() || c.len() > MAX_DEGREE + 1 {
        return Err(invalid(
            path,
            format!(
                "needs 1 to {} coefficients (degree at most {MAX_DEGREE}), found {}",
                MAX_DEGREE + 1,
                c.len()
            ),
        ));
    }
    let mut ci = Vec::with_capacity(c.len());
    for (j, &x) in c.iter().enumerate() {
        ci.push(
            Interval::try_point(x)
                .ok_or_else(|| invalid(format!("{path}[{j}]"), "must be a finite number"))?,
        );
    }
    let origin = match time {
        TimeBase::Global => Interval::point(t0),
        TimeBase::Local => Interval::ZERO,
    };
    let a = monomial_affine(&ci, origin, h);
    let b = Bernstein::from_monomial(&a).expect("1..=MAX_DEGREE+1 coefficients");
    let out = b.coeffs().to_vec();
    if out.iter().any(|x| !x.is_finite()) {
        return Err(invalid(
            path,
            "the Bernstein coefficients overflow (a coefficient or a power of t0 is too large)",
        ));
    }
    Ok(out)
}

/// Converts a parsed import into a plan. With a scenario, the plan carries
/// its name and hash and must belong to it ([`Plan::validate_against`]).
pub fn convert(raw: &RawImport, scenario: Option<&Scenario>) -> Result<Imported, ImportError> {
    let name = match (scenario, &raw.scenario) {
        (Some(s), _) => s.name.clone(),
        (None, Some(n)) => n.clone(),
        (None, None) => {
            return Err(invalid(
                "scenario",
                "missing: name the scenario in the file or pass --scenario",
            ))
        }
    };
    if raw.tubes.len() > crate::scenario::validate::MAX_AGENTS {
        return Err(invalid("tubes", "too many tubes"));
    }
    let mut tubes = Vec::with_capacity(raw.tubes.len());
    let mut discontinuities = Vec::new();
    let mut widening = 0.0_f64;
    for (i, rt) in raw.tubes.iter().enumerate() {
        let tp = format!("tubes[{i}]");
        if rt.segments.is_empty() || rt.segments.len() > MAX_SEGMENTS {
            return Err(invalid(
                format!("{tp}.segments"),
                format!("needs 1 to {MAX_SEGMENTS} segments"),
            ));
        }
        // per segment, per side, per dimension: the coefficient enclosures
        let mut conv: Vec<[Vec<Vec<Interval>>; 2]> = Vec::with_capacity(rt.segments.len());
        for (s, seg) in rt.segments.iter().enumerate() {
            let sp = format!("{tp}.segments[{s}]");
            if !(seg.t0.is_finite() && seg.t1.is_finite() && seg.t0 < seg.t1) {
                return Err(invalid(
                    format!("{sp}.t1"),
                    format!("needs finite t0 < t1, found [{}, {}]", seg.t0, seg.t1),
                ));
            }
            if seg.lower.is_empty() || seg.lower.len() != seg.upper.len() {
                return Err(invalid(
                    format!("{sp}.upper"),
                    "lower and upper need one coefficient list per dimension, as many of each",
                ));
            }
            let h = Interval::point(seg.t1) - Interval::point(seg.t0);
            let mut sides: [Vec<Vec<Interval>>; 2] = [Vec::new(), Vec::new()];
            for (n, (side, polys)) in [("lower", &seg.lower), ("upper", &seg.upper)]
                .into_iter()
                .enumerate()
            {
                for (k, c) in polys.iter().enumerate() {
                    let b = bound(c, seg.t0, h, raw.time, &format!("{sp}.{side}[{k}]"))?;
                    for x in &b {
                        widening = widening.max(x.width_up());
                    }
                    sides[n].push(b);
                }
            }
            conv.push(sides);
        }
        // joins
        for s in 1..conv.len() {
            let time = rt.segments[s].t0;
            let (before, after) = conv.split_at_mut(s);
            let (p, n) = (&mut before[s - 1], &mut after[0]);
            for (side_ix, side) in ["lower", "upper"].into_iter().enumerate() {
                for k in 0..p[side_ix].len().min(n[side_ix].len()) {
                    let last = p[side_ix][k].len() - 1;
                    let (x, y) = (p[side_ix][k][last], n[side_ix][k][0]);
                    if x.intersect(y).is_some() {
                        let merged = x.hull(y);
                        p[side_ix][k][last] = merged;
                        n[side_ix][k][0] = merged;
                    } else {
                        discontinuities.push(Discontinuity {
                            agent: rt.agent.clone(),
                            time,
                            dim: k,
                            side,
                            before: [x.lo(), x.hi()],
                            after: [y.lo(), y.hi()],
                        });
                    }
                }
            }
        }
        let mut segments = Vec::with_capacity(conv.len());
        for (s, (seg, [lo, hi])) in rt.segments.iter().zip(conv).enumerate() {
            let lower = lo
                .iter()
                .map(|b| b.iter().map(|x| x.lo()).collect())
                .collect();
            let upper = hi
                .iter()
                .map(|b| b.iter().map(|x| x.hi()).collect())
                .collect();
            segments.push(
                Segment::new(seg.t0, seg.t1, lower, upper)
                    .map_err(|e| invalid(format!("{tp}.segments[{s}]"), e.to_string()))?,
            );
        }
        tubes.push(Tube::new(rt.agent.clone(), segments).map_err(|e| invalid(&tp, e.to_string()))?);
    }
    let plan = Plan::new(name, scenario.map(|s| s.canonical_sha256()), tubes, None)
        .map_err(|e| invalid("", e.to_string()))?;
    if let Some(s) = scenario {
        plan.validate_against(s)
            .map_err(|e| invalid("", format!("the plan does not match the scenario: {e}")))?;
    }
    Ok(Imported {
        plan,
        discontinuities,
        widening,
        samples: 0,
    })
}
