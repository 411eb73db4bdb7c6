//! The scenario file as written (TOML or JSON), before `[defaults]` are merged
//! and before validation. Every struct rejects unknown fields, so a typo is an
//! error naming the field rather than a silently ignored setting.
//!
//! Field meanings are documented on the validated model ([`super::Scenario`])
//! and in the JSON Schema; the raw mirror is not documented twice.
//!
//! An `Option` field may be left out (serde reads a missing one as `None`);
//! `#[serde(default)]` marks the other fields that may.
#![allow(missing_docs)]

use std::fmt;

use serde::de::{self, Deserializer, Unexpected, Visitor};
use serde::Deserialize;

use super::limits::{MAX_AGENTS, MAX_HULL_POINTS, MAX_OBSTACLES, MAX_WINDOWS};

/// Top level of a `tubecert-scenario/v1` file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    pub format: String,
    pub name: String,
    pub description: Option<String>,
    #[serde(deserialize_with = "dimension")]
    pub dimension: i64,
    pub horizon: Option<f64>,
    pub clearance: Option<f64>,
    pub arena: RawBox,
    #[serde(default, deserialize_with = "obstacles")]
    pub obstacles: Vec<Box<RawObstacle>>,
    pub defaults: Option<RawAgentFields>,
    #[serde(deserialize_with = "agents")]
    pub agents: Vec<Box<RawAgent>>,
}

/// `{ lo = [...], hi = [...] }`.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawBox {
    pub lo: RawVector,
    pub hi: RawVector,
}

/// `{ center = [...], radius = r }`.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawBall {
    pub center: RawVector,
    pub radius: f64,
}

/// Entries a [`Kept`] list keeps: the largest dimension.
const KEPT: usize = 3;

/// A short list as written: its first [`Kept::KEPT`] entries, and its number
/// of entries, in place of a heap list. A point has as many entries as the
/// dimension and a matrix as many rows, at most 3, so more are refused by
/// their number alone, and only counted (as heap lists, a corner of millions
/// of zeros cost 8 bytes an entry, a small agent's four corners 224 bytes,
/// and a matrix of a million one-entry rows 56 bytes a row, 33x the file).
/// Every entry is still read, so a bad entry has its path.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Kept<T> {
    kept: [T; KEPT],
    len: usize,
}

/// A point as written (a box corner, a ball's centre).
pub type RawVector = Kept<f64>;

/// A matrix as written, a [`RawVector`] a row.
pub type RawMatrix = Kept<RawVector>;

impl<T> Kept<T> {
    /// Entries kept: the largest dimension.
    pub const KEPT: usize = KEPT;

    /// Entries written.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No entries.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The entries kept (all of them, up to [`Kept::KEPT`]).
    pub fn kept(&self) -> &[T] {
        &self.kept[..self.len.min(KEPT)]
    }
}

impl<'de, T: Deserialize<'de> + Default> Deserialize<'de> for Kept<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Kept<T>, D::Error> {
        struct Entries<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de> + Default> Visitor<'de> for Entries<T> {
            type Value = Kept<T>;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a sequence") // serde's own word for a Vec
            }

            fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<Kept<T>, A::Error> {
                let mut v = Kept::default();
                while let Some(x) = seq.next_element::<T>()? {
                    if let Some(slot) = v.kept.get_mut(v.len) {
                        *slot = x;
                    }
                    v.len += 1;
                }
                Ok(v)
            }
        }
        d.deserialize_seq(Entries(std::marker::PhantomData))
    }
}

/// `{ points = [[...], ...] }`.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawConvex {
    pub points: RawPoints,
}

/// A hull's points as written, in fixed-size rows rather than one heap list
/// a point (which cost 56 bytes a planar point, 19x a file of hulls): the
/// first [`RawPoints::KEPT`] coordinates of each point in one flat list,
/// and each point's number of entries only when the points differ in it.
/// At most [`MAX_HULL_POINTS`] points are kept (the rest
/// counted, as the other bounded lists); every entry is still read as a
/// number, so a bad entry has its path.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RawPoints {
    /// The kept coordinates, point after point.
    coords: Vec<f64>,
    /// The number of entries of every point read so far, while they agree.
    width: usize,
    /// Each point's number of entries, once two points differ (else empty).
    widths: Vec<u32>,
    /// Points read.
    len: usize,
}

impl RawPoints {
    /// Coordinates kept per point: the largest dimension (a longer point
    /// is refused by its number of entries alone).
    pub const KEPT: usize = 3;

    /// Number of points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No points.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Each point: its number of entries and its kept coordinates.
    pub fn iter(&self) -> impl Iterator<Item = (usize, &[f64])> {
        let mut at = 0;
        (0..self.len).map(move |j| {
            let n = if self.widths.is_empty() {
                self.width
            } else {
                self.widths[j] as usize
            };
            let kept = &self.coords[at..at + n.min(Self::KEPT)];
            at += kept.len();
            (n, kept)
        })
    }

    /// The points as one flat list of `dim` coordinates each, when every
    /// point has `dim` entries (`dim` at most [`RawPoints::KEPT`]; the list
    /// is taken, leaving none).
    pub fn take_rows(&mut self, dim: usize) -> Option<crate::geometry::Points> {
        if self.widths.is_empty() && (self.width == dim || self.len == 0) && dim <= Self::KEPT {
            self.len = 0;
            crate::geometry::Points::from_flat(dim, std::mem::take(&mut self.coords))
        } else {
            None
        }
    }

    fn push_width(&mut self, n: usize) {
        // A point of more than 2^32 entries cannot fit in a file's limit.
        let n = n.min(u32::MAX as usize);
        if self.len == 0 {
            self.width = n;
        } else if !self.widths.is_empty() {
            self.widths.push(n as u32);
        } else if n != self.width {
            self.widths = vec![self.width as u32; self.len];
            self.widths.push(n as u32);
        }
        self.len += 1;
    }
}

impl<'de> Deserialize<'de> for RawPoints {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<RawPoints, D::Error> {
        d.deserialize_seq(PointsVisitor)
    }
}

/// The outer list: at most `MAX_HULL_POINTS` points kept, the rest counted
/// (the validator's message for the same limit).
struct PointsVisitor;

impl<'de> Visitor<'de> for PointsVisitor {
    type Value = RawPoints;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a sequence") // serde's own word for a Vec
    }

    fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<RawPoints, A::Error> {
        let mut points = RawPoints::default();
        while points.len < MAX_HULL_POINTS {
            match seq.next_element_seed(PointSeed(&mut points.coords))? {
                Some(n) => points.push_width(n),
                None => {
                    points.coords.shrink_to_fit();
                    points.widths.shrink_to_fit();
                    return Ok(points);
                }
            }
        }
        let mut count = points.len;
        while seq.next_element::<de::IgnoredAny>()?.is_some() {
            count += 1;
        }
        if count == points.len {
            points.coords.shrink_to_fit();
            points.widths.shrink_to_fit();
            return Ok(points);
        }
        Err(de::Error::custom(format!(
            "needs 1 to {MAX_HULL_POINTS} points, found {count}"
        )))
    }
}

/// One point: its first [`RawPoints::KEPT`] numbers appended to the flat
/// list, every entry read as a number; the value is its number of entries.
struct PointSeed<'a>(&'a mut Vec<f64>);

impl<'de> de::DeserializeSeed<'de> for PointSeed<'_> {
    type Value = usize;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<usize, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for PointSeed<'_> {
    type Value = usize;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a sequence")
    }

    fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<usize, A::Error> {
        let mut n = 0usize;
        while let Some(x) = seq.next_element::<f64>()? {
            if n < RawPoints::KEPT {
                self.0.push(x);
            }
            n += 1;
        }
        Ok(n)
    }
}

/// An obstacle: a name and exactly one of `box`, `ball`, `convex`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawObstacle {
    pub name: String,
    #[serde(rename = "box")]
    pub box_: Option<RawBox>,
    pub ball: Option<RawBall>,
    pub convex: Option<RawConvex>,
    pub active: Option<RawVector>,
}

/// One entry of an agent's `windows`: `{ box = {...}, from = t0, to = t1 }`.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawWindow {
    #[serde(rename = "box")]
    pub box_: RawBox,
    pub from: f64,
    pub to: f64,
}

/// `dynamics = { model = "...", ... }`: the model's own fields are checked
/// against the model name during validation.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawDynamics {
    pub model: String,
    pub gain_min: Option<f64>,
    pub gain_max: Option<f64>,
    pub heading_band: Option<RawVector>,
    pub a: Option<Box<RawMatrix>>,
    pub b: Option<Box<RawMatrix>>,
}

/// `controller = { gain = κ }`.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RawController {
    pub gain: f64,
}

/// A struct of its own fields followed by the agent fields that
/// `[defaults]` may provide. `RawAgent` needs them as its own fields, not a
/// flattened `RawAgentFields`, because serde cannot combine `flatten` with
/// `deny_unknown_fields`; the macro writes the list once for both.
macro_rules! with_agent_fields {
    ($(#[$attr:meta])* pub struct $name:ident { $($own:tt)* }) => {
        $(#[$attr])*
        pub struct $name {
            $($own)*
            pub deadline: Option<f64>,
            pub radius: Option<f64>,
            pub disturbance: Option<f64>,
            pub min_width: Option<f64>,
            pub max_width: Option<f64>,
            pub dynamics: Option<Box<RawDynamics>>,
            pub controller: Option<RawController>,
            pub sample_period: Option<f64>,
            pub input_bound: Option<f64>,
            #[serde(default, deserialize_with = "optional_integer")]
            pub priority: Option<i64>,
            pub check_max_width: Option<bool>,
        }
    };
}

with_agent_fields! {
    /// The agent fields that `[defaults]` may provide.
    #[derive(Debug, Deserialize, Clone, Default)]
    #[serde(deny_unknown_fields)]
    pub struct RawAgentFields {}
}

with_agent_fields! {
    /// One `[[agents]]` entry.
    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct RawAgent {
        pub name: String,
        pub start: RawBox,
        pub target: RawBox,
        /// Per agent only (not a `[defaults]` field).
        #[serde(default, deserialize_with = "windows")]
        pub windows: Option<Vec<RawWindow>>,
    }
}

impl RawAgent {
    /// The agent's own settings, each falling back to `defaults`.
    pub fn merged(&self, d: &RawAgentFields) -> RawAgentFields {
        RawAgentFields {
            deadline: self.deadline.or(d.deadline),
            radius: self.radius.or(d.radius),
            disturbance: self.disturbance.or(d.disturbance),
            min_width: self.min_width.or(d.min_width),
            max_width: self.max_width.or(d.max_width),
            dynamics: self.dynamics.clone().or_else(|| d.dynamics.clone()),
            controller: self.controller.clone().or_else(|| d.controller.clone()),
            sample_period: self.sample_period.or(d.sample_period),
            input_bound: self.input_bound.or(d.input_bound),
            priority: self.priority.or(d.priority),
            check_max_width: self.check_max_width.or(d.check_max_width),
        }
    }
}

// Lists with a limit (agents, obstacles, an agent's windows; a hull's
// points: [`RawPoints`]) keep at most that many items while read, and count the rest: a
// hostile list costs the limit's memory, not the file's. The messages are
// the validator's for the same limits.

// Boxed: the validator drops each as it reads it into the model.
#[allow(clippy::vec_box)]
fn agents<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Box<RawAgent>>, D::Error> {
    crate::input::bounded_vec(d, MAX_AGENTS, |n| {
        format!("{n} agents exceed the limit {MAX_AGENTS}")
    })
}

#[allow(clippy::vec_box)] // as `agents`
fn obstacles<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Box<RawObstacle>>, D::Error> {
    crate::input::bounded_vec(d, MAX_OBSTACLES, |n| {
        format!("{n} obstacles exceed the limit {MAX_OBSTACLES}")
    })
}

fn windows<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<RawWindow>>, D::Error> {
    crate::input::bounded_option(d, MAX_WINDOWS, |n| {
        format!("{n} windows exceed the limit {MAX_WINDOWS}")
    })
}

// Integer fields (`dimension`, `priority`). A number with a decimal point
// (`2.0`) is rejected rather than truncated, the same way in TOML and JSON,
// and the message says what was expected in the words of the format (not
// serde's `u32`/`i64`). Range rules (2 or 3; |priority| ≤ 2^53) are applied
// by the validator.

/// Reads `dimension`.
fn dimension<'de, D: Deserializer<'de>>(d: D) -> Result<i64, D::Error> {
    d.deserialize_any(IntegerVisitor("the integer 2 or 3"))
}

/// Reads an optional integer (`priority`); JSON `null` is absent.
fn optional_integer<'de, D: Deserializer<'de>>(d: D) -> Result<Option<i64>, D::Error> {
    d.deserialize_option(OptionalInteger)
}

const INTEGER: &str = "an integer (without a decimal point)";

/// Expects an integer; the text says which.
struct IntegerVisitor(&'static str);

impl Visitor<'_> for IntegerVisitor {
    type Value = i64;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.0)
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<i64, E> {
        Ok(v)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<i64, E> {
        i64::try_from(v).map_err(|_| E::invalid_value(Unexpected::Unsigned(v), &self))
    }

    fn visit_i128<E: de::Error>(self, v: i128) -> Result<i64, E> {
        i64::try_from(v)
            .map_err(|_| E::invalid_value(Unexpected::Other("an integer beyond 64 bits"), &self))
    }

    fn visit_u128<E: de::Error>(self, v: u128) -> Result<i64, E> {
        i64::try_from(v)
            .map_err(|_| E::invalid_value(Unexpected::Other("an integer beyond 64 bits"), &self))
    }
}

/// [`IntegerVisitor`] behind an `Option`.
struct OptionalInteger;

impl<'de> Visitor<'de> for OptionalInteger {
    type Value = Option<i64>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(INTEGER)
    }

    fn visit_none<E: de::Error>(self) -> Result<Option<i64>, E> {
        Ok(None)
    }

    fn visit_unit<E: de::Error>(self) -> Result<Option<i64>, E> {
        Ok(None)
    }

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Option<i64>, D::Error> {
        d.deserialize_any(IntegerVisitor(INTEGER)).map(Some)
    }
}
