//! A lenient view of a certificate for presentation.
//!
//! The report reads the documented JSON format (docs/formats.md §3) from the
//! certificate's text without building a tree of it: the top level is a
//! struct of borrowed members (`&RawValue`, slices of the text), the
//! embedded scenario and plan are read from their text with the ordinary
//! strict readers (bounded lists), and the lists (obligations, side
//! conditions, falsification summaries and counterexamples, negotiation
//! turns) are read element by element, each into a small struct, keeping
//! only what the report shows: counts, the first rows of each table
//! ([`MAX_TABLE_ROWS`]), the marks of the figures. The parts whose shape
//! belongs to other modules (obligation `detail` and `witness`, side
//! conditions, falsification summaries and counterexamples) are looked up
//! under plausible keys and otherwise shown generically; the few of them
//! the report shows become a [`Value`] each, of at most [`MAX_VALUE_BYTES`]
//! of text (a larger one is shown as its size): details and counterexamples
//! one at a time when shown, the rows a table needs together (side
//! conditions, summaries, settings) within [`VALUE_BUDGET`] in all. So memory stays a small multiple of the file whatever
//! its shape. A missing or unexpected field never makes the report fail: it
//! is shown as absent. Nothing here is verified — that is `tubecert
//! verify`'s job.

use std::collections::{HashMap, HashSet};
use std::fmt;

use serde::de::{Deserialize, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde_json::value::RawValue;
use serde_json::Value;

use super::{MAX_CEX_FIGURES, MAX_REFUTED_FIGURES, MAX_TABLE_ROWS, MAX_TUBE_FIGURES};
use crate::plan::Plan;
use crate::scenario::{self, Scenario, Syntax};

/// The largest part of a certificate read into a [`Value`] at a time, in
/// bytes of text (a tree costs up to ~90 bytes a byte of tiny objects).
pub(crate) const MAX_VALUE_BYTES: usize = 256 << 10;

/// The text of all parts one report keeps as [`Value`]s, together.
pub(crate) const VALUE_BUDGET: usize = 512 << 10;

/// Hub turns listed in full when there are at most this many (else only
/// those with a collision).
pub(crate) const MAX_QUIET_ROUNDS: usize = 60;

/// Entries of an `uploaded` list named in full.
pub(crate) const MAX_UPLOADED_LISTED: usize = 8;

/// Distinct obligation kinds counted one by one (the rest together).
pub(crate) const MAX_KINDS: usize = MAX_TABLE_ROWS;

/// Boxes of refuted obligations drawn in the arena figure.
const MAX_REFUTED_BOXES: usize = 40;

/// Counterexample instants marked per agent and source (obligations,
/// falsification): distinct, the first ones.
pub(crate) const MAX_EVENTS: usize = 100;

/// Names read from one list of agents (an obligation's, a collision's);
/// the rest is counted.
pub(crate) const MAX_NAMES: usize = 64;

/// Side conditions named one by one whose status is not `holds` (the rest
/// is counted).
pub(crate) const MAX_NAMED_STATUSES: usize = 12;

/// Distinct `(condition, status)` pairs counted.
const MAX_STATUS_KINDS: usize = 32;

/// Per-agent worst margins kept for the Markdown summary.
pub(crate) const MAX_MARGINS: usize = 16;

/// Everything the report shows, as far as it could be read. Borrows the
/// certificate's text.
pub(crate) struct CertView<'a> {
    pub format: Option<String>,
    pub tool: Option<String>,
    pub issued_at: Option<String>,
    pub verdict: String,
    pub scenario_sha256: Option<String>,
    pub plan_sha256: Option<String>,
    pub scenario: Result<Scenario, String>,
    pub plan: Result<Plan, String>,
    pub negotiation: Option<NegView>,
    pub checker_settings: Option<Value>,
    pub obligations: Obligations<'a>,
    pub side_conditions: SideView,
    pub falsification: Option<FalsView<'a>>,
    pub signature: Option<SigView>,
}

/// The obligation list, read record by record: counts, and the records the
/// report lists.
#[derive(Default)]
pub(crate) struct Obligations<'a> {
    /// Number of records.
    pub total: usize,
    certified_count: usize,
    refuted_count: usize,
    inconclusive_count: usize,
    /// Number of records whose verdict is not `certified`.
    pub failing_total: usize,
    /// The first [`MAX_TABLE_ROWS`] of them.
    pub failing: Vec<ObView<'a>>,
    /// The first [`MAX_TABLE_ROWS`] certified records.
    pub certified: Vec<ObView<'a>>,
    /// The first [`MAX_REFUTED_FIGURES`] refuted records (of `refuted_count`).
    pub refuted: Vec<ObView<'a>>,
    /// Counts per kind `[certified, refuted, other]`, in order of first
    /// appearance, for at most [`MAX_KINDS`] kinds.
    pub kinds: Vec<(String, [usize; 3])>,
    kind_index: HashMap<String, usize>,
    /// Counts of the records of the kinds past [`MAX_KINDS`], and how many
    /// records they are.
    pub other_kinds: [usize; 3],
    /// The first [`MAX_REFUTED_BOXES`] boxes of refuted obligations, with
    /// their instants.
    pub refuted_boxes: Vec<(f64, NamedBox)>,
    /// Counterexample instants per agent of the plan.
    pub events: HashMap<String, Vec<f64>>,
    /// Agents of the plan named by failing obligations, first seen first
    /// (at most [`MAX_TUBE_FIGURES`]).
    pub failing_agents: Vec<String>,
}

/// One obligation record (its `detail` and `witness` as text).
pub(crate) struct ObView<'a> {
    pub id: String,
    pub kind: String,
    pub agents: Vec<String>,
    pub verdict: String,
    detail: Option<&'a RawValue>,
    witness: Option<&'a RawValue>,
}

/// A box named after the set it encloses (`R(t)` of an agent, an obstacle...).
#[derive(Clone, Debug)]
pub(crate) struct NamedBox {
    pub of: String,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

/// The counterexample of a refuted obligation.
pub(crate) struct CexView {
    pub time: Option<f64>,
    pub boxes: Vec<NamedBox>,
    pub reason: Option<String>,
}

/// The side conditions: counts and the rows a table shows.
#[derive(Default)]
pub(crate) struct SideView {
    /// Number of entries.
    pub total: usize,
    /// The first [`MAX_TABLE_ROWS`] entries.
    pub rows: Vec<Value>,
    /// Number of entries reporting a status other than ok.
    pub bad_total: usize,
    /// The first [`MAX_TABLE_ROWS`] of them.
    pub bad: Vec<Value>,
    /// How many entries report each `(condition, status)` (`input`,
    /// `holds`), in order of first appearance.
    pub status_counts: Vec<(String, String, usize)>,
    /// `agent condition: status` of the first [`MAX_NAMED_STATUSES`]
    /// conditions whose status is not `holds`.
    pub not_holding: Vec<String>,
}

/// The negotiation log, read leniently.
pub(crate) struct NegView {
    pub status: Option<String>,
    pub order: Option<String>,
    /// Number of hub turns.
    pub rounds_total: usize,
    /// Number of turns with a collision.
    pub collision_total: usize,
    /// The first [`MAX_QUIET_ROUNDS`] turns.
    pub first_rounds: Vec<RoundView>,
    /// The first [`MAX_TABLE_ROWS`] turns with a collision.
    pub collision_rounds: Vec<RoundView>,
    pub failure: Option<Value>,
    /// Per agent of the plan: the freeze windows `[t_f, t_hi]` of the turns
    /// that made its final tube version.
    pub final_freezes: HashMap<String, Vec<(f64, f64)>>,
}

/// One hub turn.
pub(crate) struct RoundView {
    pub iteration: Option<u64>,
    pub hub: String,
    pub uploaded: UploadedView,
    pub collision: Option<CollisionView>,
    pub updated: Option<(String, u64)>,
    pub t_freeze: Option<f64>,
}

/// The tubes a hub looked at: how many, and the few a table names.
#[derive(Default)]
pub(crate) struct UploadedView {
    /// Number of entries (with an agent name).
    pub len: usize,
    /// The first [`MAX_UPLOADED_LISTED`] entries.
    pub first: Vec<(String, u64)>,
    /// Number of entries of a version above 0.
    pub changed_total: usize,
    /// The first [`MAX_UPLOADED_LISTED`] of them.
    pub changed: Vec<(String, u64)>,
}

/// The collision a hub found.
pub(crate) struct CollisionView {
    pub with: Vec<String>,
    pub t_lo: Option<f64>,
    pub t_hi: Option<f64>,
}

/// The falsification campaign.
pub(crate) struct FalsView<'a> {
    pub seed: Option<String>,
    pub cases: Option<u64>,
    pub failed: Option<u64>,
    pub adversary: Option<String>,
    /// Number of per-agent summaries.
    pub agents_total: usize,
    /// The first [`MAX_TABLE_ROWS`] summaries, sorted by failures (agents
    /// with failures first), then worst margin.
    pub agents: Vec<Value>,
    /// `(agent, worst margin, failures)` of the [`MAX_MARGINS`] summaries of
    /// smallest margin, smallest first.
    pub margins: Vec<(String, f64, u64)>,
    /// Number of counterexamples.
    pub counterexamples_total: usize,
    /// The first [`MAX_TABLE_ROWS`] counterexamples.
    pub counterexamples: Vec<FalsCex<'a>>,
    /// Counterexample instants per agent of the plan.
    pub events: HashMap<String, Vec<f64>>,
    /// Agents of the plan with a counterexample, first seen first (at most
    /// [`MAX_TUBE_FIGURES`]).
    pub cex_agents: Vec<String>,
}

/// One falsification counterexample, with the parts found under plausible keys.
pub(crate) struct FalsCex<'a> {
    /// Its text (read as a value when shown, [`FalsCex::value`]).
    raw: &'a RawValue,
    pub agent: Option<String>,
    pub time: Option<f64>,
    pub margin: Option<f64>,
    pub initial_state: Option<Vec<f64>>,
    pub state: Option<Vec<f64>>,
    /// `(t, x)` points of a state trajectory, when the counterexample has
    /// one (read for the first [`MAX_CEX_FIGURES`], which are drawn).
    pub trajectory: Vec<(f64, Vec<f64>)>,
}

/// `signature {alg, key_id, value}`.
pub(crate) struct SigView {
    pub alg: Option<String>,
    pub key_id: Option<String>,
    pub value: Option<String>,
}

// ---- Values (small parts only) ----

/// `v[key]` as a string (numbers written in decimal).
pub(crate) fn get_str(v: &Value, key: &str) -> Option<String> {
    scalar_str(v.get(key)?)
}

fn scalar_str(v: &Value) -> Option<String> {
    match v {
        Value::String(s) => Some(s.clone()),
        Value::Number(n) => Some(n.to_string()),
        Value::Bool(b) => Some(b.to_string()),
        _ => None,
    }
}

/// The first of `keys`, where each key may be a dotted path (`violation.t`).
pub(crate) fn lookup<'v>(v: &'v Value, keys: &[&str]) -> Option<&'v Value> {
    keys.iter().find_map(|k| {
        let mut cur = v;
        for part in k.split('.') {
            cur = cur.get(part)?;
        }
        (!cur.is_null()).then_some(cur)
    })
}

/// The first of `keys` that holds a finite number.
pub(crate) fn lookup_f64(v: &Value, keys: &[&str]) -> Option<f64> {
    keys.iter().find_map(|k| {
        lookup(v, &[k])
            .and_then(Value::as_f64)
            .filter(|x| x.is_finite())
    })
}

/// A JSON array of finite numbers.
pub(crate) fn as_vec_f64(v: &Value) -> Option<Vec<f64>> {
    let a = v.as_array()?;
    a.iter()
        .map(|x| x.as_f64().filter(|x| x.is_finite()))
        .collect()
}

/// What is shown for a part too large to read as a whole.
fn too_large(bytes: usize) -> Value {
    Value::String(format!("({bytes} bytes of JSON, not shown)"))
}

/// The part as a [`Value`], if its text is at most [`MAX_VALUE_BYTES`];
/// else its size. Transient: for the few parts looked into.
fn value_of(raw: &RawValue) -> Value {
    let text = raw.get();
    if text.len() > MAX_VALUE_BYTES {
        return too_large(text.len());
    }
    serde_json::from_str(text).unwrap_or(Value::Null)
}

/// The text kept as [`Value`]s so far, against [`VALUE_BUDGET`].
#[derive(Default)]
struct Budget {
    used: usize,
}

impl Budget {
    /// `value` (read from `bytes` of text) kept, or its size once the
    /// budget is spent.
    fn keep(&mut self, bytes: usize, value: Value) -> Value {
        if bytes > MAX_VALUE_BYTES || self.used + bytes > VALUE_BUDGET {
            return too_large(bytes);
        }
        self.used += bytes;
        value
    }

    fn keep_raw(&mut self, raw: &RawValue) -> Value {
        let n = raw.get().len();
        if n > MAX_VALUE_BYTES || self.used + n > VALUE_BUDGET {
            return too_large(n);
        }
        self.keep(n, value_of(raw))
    }
}

// ---- Text (borrowed members, element by element) ----

/// A member of a struct below, present (JSON `null` included, as a
/// [`Value`] lookup would give it) or absent.
fn present<'de, D: Deserializer<'de>>(d: D) -> Result<Option<&'de RawValue>, D::Error> {
    <&'de RawValue>::deserialize(d).map(Some)
}

/// Structs of borrowed members; other members are skipped unread.
macro_rules! members {
    ($name:ident { $($field:ident),* $(,)? }) => {
        #[derive(serde::Deserialize, Default)]
        struct $name<'a> {
            $(
                #[serde(default, borrow, deserialize_with = "present")]
                $field: Option<&'a RawValue>,
            )*
        }
    };
}

members!(Top {
    format,
    tool,
    issued_at,
    verdict,
    scenario,
    plan,
    checker,
    obligations,
    side_conditions,
    falsification,
    signature,
});
members!(NameVersion { name, version });
members!(Section { content, sha256 });
members!(Checker { settings });
members!(Sig { alg, key_id, value });
members!(PlanContent { negotiation });
members!(Ob {
    id,
    kind,
    agents,
    verdict,
    detail,
    witness,
});
members!(Neg {
    status,
    order,
    rounds,
    failure,
});
members!(Round {
    iteration,
    hub,
    uploaded,
    collision,
    updated,
    t_freeze,
});
members!(Coll { with, t_lo, t_hi });
members!(Version { agent, version });
members!(Fals {
    seed,
    cases,
    failed,
    adversary,
    agents,
    counterexamples,
});

fn is_object(raw: &RawValue) -> bool {
    raw.get().starts_with('{')
}

fn is_array(raw: &RawValue) -> bool {
    raw.get().starts_with('[')
}

/// The members of an object; `None` if `raw` is not an object.
fn members<'a, T: Deserialize<'a>>(raw: &'a RawValue) -> Option<T> {
    if !is_object(raw) {
        return None;
    }
    serde_json::from_str(raw.get()).ok()
}

/// [`members`], with every member absent if `raw` is absent or not an object.
fn members_or_default<'a, T: Deserialize<'a> + Default>(raw: Option<&'a RawValue>) -> T {
    raw.and_then(members).unwrap_or_default()
}

/// A scalar member as a [`Value`] (`None` for arrays and objects).
fn scalar(raw: Option<&RawValue>) -> Option<Value> {
    let text = raw?.get();
    if text.starts_with('[') || text.starts_with('{') {
        return None;
    }
    serde_json::from_str(text).ok()
}

/// A member as a string (numbers written in decimal), like [`get_str`].
fn raw_str(raw: Option<&RawValue>) -> Option<String> {
    scalar_str(&scalar(raw)?)
}

fn raw_f64(raw: Option<&RawValue>) -> Option<f64> {
    scalar(raw)?.as_f64().filter(|x| x.is_finite())
}

fn raw_u64(raw: Option<&RawValue>) -> Option<u64> {
    scalar(raw)?.as_u64()
}

/// Calls `f` on each element of a JSON array, in order; `false` if `raw` is
/// not an array.
fn each<'a>(raw: &'a RawValue, mut f: impl FnMut(&'a RawValue)) -> bool {
    struct Each<'f, F>(&'f mut F);
    impl<'de, F: FnMut(&'de RawValue)> Visitor<'de> for Each<'_, F> {
        type Value = ();
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("an array")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
            while let Some(x) = seq.next_element::<&'de RawValue>()? {
                (self.0)(x);
            }
            Ok(())
        }
    }
    if !is_array(raw) {
        return false;
    }
    let mut de = serde_json::Deserializer::from_str(raw.get());
    de.deserialize_seq(Each(&mut f)).is_ok()
}

/// The strings of an array (other elements skipped), the first
/// [`MAX_NAMES`] of them, then `… (N in all)` if there are more.
fn raw_strings(raw: Option<&RawValue>) -> Vec<String> {
    let mut out = Vec::new();
    let mut n = 0usize;
    if let Some(raw) = raw {
        each(raw, |x| {
            if x.get().starts_with('"') {
                if let Ok(s) = serde_json::from_str::<String>(x.get()) {
                    n += 1;
                    if n <= MAX_NAMES {
                        out.push(s);
                    }
                }
            }
        });
    }
    if n > MAX_NAMES {
        out.push(format!("… ({n} in all)"));
    }
    out
}

/// `{agent, version}` as `(agent, version or 0)`.
fn raw_version(raw: Option<&RawValue>) -> Option<(String, u64)> {
    let v: Version = members(raw?)?;
    Some((raw_str(v.agent)?, raw_u64(v.version).unwrap_or(0)))
}

impl<'a> CertView<'a> {
    /// Reads what it can from checked JSON text (`json::check_strict`);
    /// fails only if it is not a JSON object or declares a format that is
    /// not a tubecert certificate.
    pub fn read(text: &'a str) -> Result<CertView<'a>, String> {
        let not_object = || "a certificate is a JSON object".to_string();
        if !text.trim_start().starts_with('{') {
            return Err(not_object());
        }
        let top: Top<'a> = serde_json::from_str(text).map_err(|_| not_object())?;
        let format = raw_str(top.format);
        if let Some(f) = &format {
            if !f.starts_with("tubecert-certificate/") {
                return Err(format!("format {f:?} is not a tubecert certificate"));
            }
        }
        let tool = top.tool.map(|t| {
            let t: NameVersion = members_or_default(Some(t));
            format!(
                "{} {}",
                raw_str(t.name).unwrap_or_else(|| "?".into()),
                raw_str(t.version).unwrap_or_default()
            )
            .trim()
            .to_string()
        });
        let scenario_s: Section = members_or_default(top.scenario);
        let plan_s: Section = members_or_default(top.plan);
        let scenario = match scenario_s.content {
            Some(c) => scenario::from_str(c.get(), Syntax::Json).map_err(|e| e.to_string()),
            None => Err("the certificate has no scenario.content".into()),
        };
        let plan = read_plan(plan_s.content);
        let plan_agents: HashSet<&str> = match &plan {
            Ok(p) => p.tubes.iter().map(|t| t.agent()).collect(),
            Err(_) => HashSet::new(),
        };
        let mut budget = Budget::default();
        let negotiation = plan_s
            .content
            .and_then(members::<PlanContent>)
            .and_then(|c| c.negotiation)
            .filter(|n| is_object(n))
            .map(|n| read_negotiation(n, &plan_agents, &mut budget));
        let checker_settings = top
            .checker
            .and_then(members::<Checker>)
            .and_then(|c| c.settings)
            .map(|s| budget.keep_raw(s));
        let mut obligations = Obligations::default();
        if let Some(list) = top.obligations {
            each(list, |x| obligations.add(x, &plan_agents));
        }
        let side_conditions = read_side_conditions(top.side_conditions, &mut budget);
        let falsification = top
            .falsification
            .filter(|f| is_object(f))
            .map(|f| read_falsification(f, &plan_agents, &mut budget));
        let signature = top.signature.and_then(members::<Sig>).map(|s| SigView {
            alg: raw_str(s.alg),
            key_id: raw_str(s.key_id),
            value: raw_str(s.value),
        });
        Ok(CertView {
            format,
            tool,
            issued_at: raw_str(top.issued_at),
            verdict: raw_str(top.verdict).unwrap_or_else(|| "unknown".into()),
            scenario_sha256: raw_str(scenario_s.sha256),
            plan_sha256: raw_str(plan_s.sha256),
            scenario,
            plan,
            negotiation,
            checker_settings,
            obligations,
            side_conditions,
            falsification,
            signature,
        })
    }

    /// Number of obligations with this verdict (`certified`, `refuted` or
    /// `inconclusive`).
    pub fn count(&self, verdict: &str) -> usize {
        let o = &self.obligations;
        match verdict {
            "certified" => o.certified_count,
            "refuted" => o.refuted_count,
            "inconclusive" => o.inconclusive_count,
            _ => 0,
        }
    }
}

/// The plan's tubes, strictly; the negotiation log is skipped (its shape is
/// still evolving, and the report reads it leniently on its own, see
/// [`read_negotiation`]), so a long log costs no typed copy.
fn read_plan(content: Option<&RawValue>) -> Result<Plan, String> {
    let content = content.ok_or_else(|| "the certificate has no plan.content".to_string())?;
    Plan::from_json_str_without_log(content.get()).map_err(|e| e.to_string())
}

impl<'a> Obligations<'a> {
    /// Reads one record.
    fn add(&mut self, raw: &'a RawValue, plan_agents: &HashSet<&str>) {
        let r: Ob<'a> = members_or_default(Some(raw));
        let ob = ObView {
            id: raw_str(r.id).unwrap_or_else(|| "?".into()),
            kind: raw_str(r.kind).unwrap_or_default(),
            agents: raw_strings(r.agents),
            verdict: raw_str(r.verdict).unwrap_or_else(|| "unknown".into()),
            detail: r.detail,
            witness: r.witness,
        };
        self.total += 1;
        let slot = match ob.verdict.as_str() {
            "certified" => {
                self.certified_count += 1;
                0
            }
            "refuted" => {
                self.refuted_count += 1;
                1
            }
            "inconclusive" => {
                self.inconclusive_count += 1;
                2
            }
            _ => 2,
        };
        match self.kind_index.get(&ob.kind) {
            Some(&i) => self.kinds[i].1[slot] += 1,
            None if self.kinds.len() < MAX_KINDS => {
                self.kind_index.insert(ob.kind.clone(), self.kinds.len());
                let mut c = [0; 3];
                c[slot] = 1;
                self.kinds.push((ob.kind.clone(), c));
            }
            None => self.other_kinds[slot] += 1,
        }
        if let Some(c) = ob.counterexample() {
            if let Some(t) = c.time {
                for a in &ob.agents {
                    if plan_agents.contains(a.as_str()) {
                        mark(&mut self.events, a, t);
                    }
                }
            }
            for b in c.boxes {
                if self.refuted_boxes.len() < MAX_REFUTED_BOXES {
                    self.refuted_boxes.push((c.time.unwrap_or(f64::NAN), b));
                }
            }
        }
        if slot == 0 {
            if self.certified.len() < MAX_TABLE_ROWS {
                self.certified.push(ob);
            }
            return;
        }
        self.failing_total += 1;
        for a in &ob.agents {
            if self.failing_agents.len() < MAX_TUBE_FIGURES
                && plan_agents.contains(a.as_str())
                && !self.failing_agents.contains(a)
            {
                self.failing_agents.push(a.clone());
            }
        }
        if slot == 1 && self.refuted.len() < MAX_REFUTED_FIGURES {
            self.refuted.push(ObView {
                id: ob.id.clone(),
                kind: ob.kind.clone(),
                agents: ob.agents.clone(),
                verdict: ob.verdict.clone(),
                detail: ob.detail,
                witness: ob.witness,
            });
        }
        if self.failing.len() < MAX_TABLE_ROWS {
            self.failing.push(ob);
        }
    }
}

/// Marks the instant `t` on agent `a`, once, up to [`MAX_EVENTS`] instants.
fn mark(events: &mut HashMap<String, Vec<f64>>, a: &str, t: f64) {
    if let Some(ts) = events.get_mut(a) {
        if ts.len() < MAX_EVENTS && !ts.contains(&t) {
            ts.push(t);
        }
    } else {
        events.insert(a.to_string(), vec![t]);
    }
}

fn read_side_conditions(raw: Option<&RawValue>, budget: &mut Budget) -> SideView {
    let mut side = SideView::default();
    let mut add = |x: &RawValue| {
        let v = value_of(x);
        side.total += 1;
        let agent = v.get("agent").and_then(Value::as_str).unwrap_or("?");
        for k in ["input", "sampling"] {
            if let Some(st) = v
                .get(k)
                .and_then(|s| s.get("status"))
                .and_then(Value::as_str)
            {
                let counts = &mut side.status_counts;
                match counts.iter().position(|(c, s, _)| c == k && s == st) {
                    Some(i) => counts[i].2 += 1,
                    None if counts.len() < MAX_STATUS_KINDS => {
                        counts.push((k.to_string(), st.to_string(), 1))
                    }
                    None => {}
                }
                if st != "holds" && side.not_holding.len() < MAX_NAMED_STATUSES {
                    side.not_holding.push(format!("{agent} {k}: {st}"));
                }
            }
        }
        let bad = bad_status(&v);
        let n = x.get().len();
        if bad {
            side.bad_total += 1;
            if side.bad.len() < MAX_TABLE_ROWS {
                side.bad.push(budget.keep(n, v.clone()));
            }
        }
        if side.rows.len() < MAX_TABLE_ROWS {
            side.rows.push(budget.keep(n, v));
        }
    };
    // A list element by element; `null` is none; anything else one entry.
    if let Some(r) = raw.filter(|r| r.get() != "null") {
        if !each(r, &mut add) {
            add(r);
        }
    }
    side
}

/// Whether a side condition (or any part of it) reports a status other than ok.
pub(crate) fn bad_status(v: &Value) -> bool {
    match v {
        Value::Object(m) => m.iter().any(|(k, x)| {
            (k == "status" || k == "holds" || k == "ok")
                && match x {
                    Value::String(s) => {
                        let s = s.to_ascii_lowercase();
                        !matches!(
                            s.as_str(),
                            "ok" | "holds"
                                | "satisfied"
                                | "pass"
                                | "passed"
                                | "met"
                                | "not-applicable"
                                | "n/a"
                        )
                    }
                    Value::Bool(b) => !b,
                    _ => false,
                }
                || bad_status(x)
        }),
        Value::Array(a) => a.iter().any(bad_status),
        _ => false,
    }
}

fn read_negotiation(raw: &RawValue, plan_agents: &HashSet<&str>, budget: &mut Budget) -> NegView {
    let n: Neg = members_or_default(Some(raw));
    let mut neg = NegView {
        status: raw_str(n.status),
        order: raw_str(n.order),
        rounds_total: 0,
        collision_total: 0,
        first_rounds: Vec::new(),
        collision_rounds: Vec::new(),
        failure: n
            .failure
            .filter(|f| f.get() != "null")
            .map(|f| budget.keep_raw(f)),
        final_freezes: HashMap::new(),
    };
    // Per agent of the plan: its highest tube version so far and the
    // freezes of the hub turns that made it (the final plan's, at the end).
    let mut last: HashMap<String, (u64, Vec<(f64, f64)>)> = HashMap::new();
    if let Some(rounds) = n.rounds {
        each(rounds, |x| {
            let r = read_round(x);
            neg.rounds_total += 1;
            if let Some((a, v)) = &r.updated {
                if plan_agents.contains(a.as_str()) {
                    let e = last.entry(a.clone()).or_insert((*v, Vec::new()));
                    if *v > e.0 {
                        *e = (*v, Vec::new());
                    }
                    if *v == e.0 && *a == r.hub {
                        if let Some(tf) = r.t_freeze {
                            let t_hi = r.collision.as_ref().and_then(|c| c.t_hi);
                            e.1.push((tf, t_hi.unwrap_or(tf).max(tf)));
                        }
                    }
                }
            }
            let collided = r.collision.is_some();
            if collided {
                neg.collision_total += 1;
            }
            if neg.first_rounds.len() < MAX_QUIET_ROUNDS {
                if collided && neg.collision_rounds.len() < MAX_TABLE_ROWS {
                    neg.collision_rounds.push(read_round(x));
                }
                neg.first_rounds.push(r);
            } else if collided && neg.collision_rounds.len() < MAX_TABLE_ROWS {
                neg.collision_rounds.push(r);
            }
        });
    }
    neg.final_freezes = last
        .into_iter()
        .filter(|(_, (_, f))| !f.is_empty())
        .map(|(a, (_, f))| (a, f))
        .collect();
    neg
}

fn read_round(raw: &RawValue) -> RoundView {
    let r: Round = members_or_default(Some(raw));
    let mut uploaded = UploadedView::default();
    if let Some(list) = r.uploaded {
        each(list, |x| {
            if let Some((a, v)) = raw_version(Some(x)) {
                uploaded.len += 1;
                if v > 0 {
                    uploaded.changed_total += 1;
                    if uploaded.changed.len() < MAX_UPLOADED_LISTED {
                        uploaded.changed.push((a.clone(), v));
                    }
                }
                if uploaded.first.len() < MAX_UPLOADED_LISTED {
                    uploaded.first.push((a, v));
                }
            }
        });
    }
    RoundView {
        iteration: raw_u64(r.iteration),
        hub: raw_str(r.hub).unwrap_or_else(|| "?".into()),
        uploaded,
        collision: r
            .collision
            .and_then(members::<Coll>)
            .map(|c| CollisionView {
                with: raw_strings(c.with),
                t_lo: raw_f64(c.t_lo),
                t_hi: raw_f64(c.t_hi),
            }),
        updated: raw_version(r.updated),
        t_freeze: raw_f64(r.t_freeze),
    }
}

/// The `k` smallest of `items` under `key` (ties: first come first), sorted.
struct Smallest<T> {
    k: usize,
    items: Vec<(T, usize)>,
    seen: usize,
}

impl<T> Smallest<T> {
    fn new(k: usize) -> Self {
        Smallest {
            k,
            items: Vec::new(),
            seen: 0,
        }
    }

    fn push(&mut self, x: T, cmp: impl Fn(&T, &T) -> std::cmp::Ordering) {
        self.items.push((x, self.seen));
        self.seen += 1;
        if self.items.len() >= 2 * self.k.max(1) {
            self.settle(&cmp);
        }
    }

    fn settle(&mut self, cmp: &impl Fn(&T, &T) -> std::cmp::Ordering) {
        self.items
            .sort_by(|a, b| cmp(&a.0, &b.0).then(a.1.cmp(&b.1)));
        self.items.truncate(self.k);
    }

    fn finish(mut self, cmp: impl Fn(&T, &T) -> std::cmp::Ordering) -> Vec<T> {
        self.settle(&cmp);
        self.items.into_iter().map(|(x, _)| x).collect()
    }
}

/// The table's order of per-agent summaries: with failures first, then by
/// worst margin.
type SummaryKey = (bool, f64);

fn summary_order(a: &(SummaryKey, &RawValue), b: &(SummaryKey, &RawValue)) -> std::cmp::Ordering {
    a.0 .0.cmp(&b.0 .0).then(a.0 .1.total_cmp(&b.0 .1))
}

fn margin_order(a: &(String, f64, u64), b: &(String, f64, u64)) -> std::cmp::Ordering {
    a.1.total_cmp(&b.1)
}

fn read_falsification<'a>(
    raw: &'a RawValue,
    plan_agents: &HashSet<&str>,
    budget: &mut Budget,
) -> FalsView<'a> {
    let f: Fals<'a> = members_or_default(Some(raw));
    let mut agents_total = 0;
    let mut by_summary = Smallest::new(MAX_TABLE_ROWS);
    let mut by_margin = Smallest::new(MAX_MARGINS);
    if let Some(list) = f.agents.filter(|l| is_array(l)) {
        each(list, |x| {
            agents_total += 1;
            let v = value_of(x);
            let key = (
                summary_failures(&v).unwrap_or(0) == 0,
                summary_margin(&v).unwrap_or(f64::INFINITY),
            );
            if let Some(m) = summary_margin(&v) {
                let agent = v.get("agent").and_then(Value::as_str).unwrap_or("?");
                let failures = summary_failures(&v).unwrap_or(0);
                by_margin.push((agent.to_string(), m, failures), margin_order);
            }
            by_summary.push((key, x), summary_order);
        });
    }
    let agents = by_summary
        .finish(summary_order)
        .into_iter()
        .map(|(_, x)| budget.keep_raw(x))
        .collect();
    let mut fv = FalsView {
        seed: raw_str(f.seed),
        cases: raw_u64(f.cases),
        failed: raw_u64(f.failed),
        adversary: scalar(f.adversary).and_then(|v| v.as_str().map(str::to_string)),
        agents_total,
        agents,
        margins: by_margin.finish(margin_order),
        counterexamples_total: 0,
        counterexamples: Vec::new(),
        events: HashMap::new(),
        cex_agents: Vec::new(),
    };
    if let Some(list) = f.counterexamples {
        each(list, |x| {
            let i = fv.counterexamples_total;
            fv.counterexamples_total += 1;
            let v = value_of(x);
            let c = read_falsification_cex(x, &v, i < MAX_CEX_FIGURES);
            if let Some(a) = c
                .agent
                .as_ref()
                .filter(|a| plan_agents.contains(a.as_str()))
            {
                if let Some(t) = c.time {
                    mark(&mut fv.events, a, t);
                }
                if fv.cex_agents.len() < MAX_TUBE_FIGURES && !fv.cex_agents.contains(a) {
                    fv.cex_agents.push(a.clone());
                }
            }
            if fv.counterexamples.len() < MAX_TABLE_ROWS {
                fv.counterexamples.push(c);
            }
        });
    }
    fv
}

fn read_falsification_cex<'a>(raw: &'a RawValue, v: &Value, with_trajectory: bool) -> FalsCex<'a> {
    let state_keys = ["x", "state", "position", "p"];
    let trajectory = if with_trajectory {
        lookup(v, &["trajectory", "trace", "states"])
            .and_then(Value::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(|p| {
                        let t = lookup_f64(p, &["t", "time"])?;
                        let x = lookup(p, &state_keys).and_then(as_vec_f64)?;
                        Some((t, x))
                    })
                    .collect()
            })
            .unwrap_or_default()
    } else {
        Vec::new()
    };
    FalsCex {
        agent: lookup(v, &["agent", "case.agent"]).and_then(|a| a.as_str().map(str::to_string)),
        time: lookup_f64(
            v,
            &[
                "time",
                "t",
                "violation.t",
                "violation.time",
                "t_fail",
                "t_worst",
            ],
        ),
        margin: lookup_f64(v, &["margin", "worst_margin", "violation.margin"])
            .or_else(|| lookup_f64(v, &["max_abs_e", "violation.e", "e"]).map(|e| 1.0 - e.abs())),
        initial_state: lookup(v, &["initial_state", "x0", "state0", "input.x0"])
            .and_then(as_vec_f64),
        state: lookup(
            v,
            &["state", "final_state", "violation.state", "violation.x"],
        )
        .and_then(as_vec_f64),
        trajectory,
        raw,
    }
}

impl FalsCex<'_> {
    /// The whole counterexample as a [`Value`] (its size if too large).
    pub fn value(&self) -> Value {
        value_of(self.raw)
    }
}

/// How a witness looks, read from its text without a tree: the fields
/// [`ObView::witness_size`] and [`ObView::witness_by`] need.
#[derive(Default)]
struct WitnessShape {
    size: Option<usize>,
    by: Option<String>,
    kind: Option<String>,
}

/// One member of a witness object: a scalar as text, an array's length.
enum Peek {
    Text(String),
    Len(usize),
    Other,
}

impl<'de> Deserialize<'de> for Peek {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Peek, D::Error> {
        struct P;
        impl<'de> Visitor<'de> for P {
            type Value = Peek;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("any JSON value")
            }
            fn visit_str<E>(self, s: &str) -> Result<Peek, E> {
                Ok(Peek::Text(s.to_string()))
            }
            fn visit_bool<E>(self, b: bool) -> Result<Peek, E> {
                Ok(Peek::Text(b.to_string()))
            }
            fn visit_u64<E>(self, n: u64) -> Result<Peek, E> {
                Ok(Peek::Text(n.to_string()))
            }
            fn visit_i64<E>(self, n: i64) -> Result<Peek, E> {
                Ok(Peek::Text(n.to_string()))
            }
            fn visit_f64<E>(self, x: f64) -> Result<Peek, E> {
                Ok(serde_json::Number::from_f64(x)
                    .map_or(Peek::Other, |n| Peek::Text(n.to_string())))
            }
            fn visit_unit<E>(self) -> Result<Peek, E> {
                Ok(Peek::Other)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Peek, A::Error> {
                let mut n = 0;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    n += 1;
                }
                Ok(Peek::Len(n))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Peek, A::Error> {
                while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(Peek::Other)
            }
        }
        d.deserialize_any(P)
    }
}

fn witness_shape(raw: &RawValue) -> WitnessShape {
    let text = raw.get();
    if text == "null" {
        return WitnessShape::default();
    }
    if !is_object(raw) {
        let size = match serde_json::from_str::<Peek>(text) {
            Ok(Peek::Len(n)) => n,
            _ => 1,
        };
        return WitnessShape {
            size: Some(size),
            ..WitnessShape::default()
        };
    }
    struct Shape;
    impl<'de> Visitor<'de> for Shape {
        type Value = WitnessShape;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("an object")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<WitnessShape, A::Error> {
            const PREFERRED: [&str; 4] = ["slabs", "entries", "pieces", "items"];
            let mut preferred: [Option<usize>; 4] = [None; 4];
            // The array member of the smallest key (a `Value` map's first).
            let mut first: Option<(String, usize)> = None;
            let mut out = WitnessShape::default();
            while let Some(k) = map.next_key::<std::borrow::Cow<'de, str>>()? {
                let v: Peek = map.next_value()?;
                match v {
                    Peek::Len(n) => {
                        if let Some(i) = PREFERRED.iter().position(|p| *p == k) {
                            preferred[i] = Some(n);
                        }
                        if first.as_ref().is_none_or(|(f, _)| *k < **f) {
                            first = Some((k.into_owned(), n));
                        }
                    }
                    Peek::Text(s) if k == "by" => out.by = Some(s),
                    Peek::Text(s) if k == "kind" => out.kind = Some(s),
                    _ => {}
                }
            }
            out.size = preferred
                .iter()
                .find_map(|n| *n)
                .or(first.map(|(_, n)| n))
                .or(Some(1));
            Ok(out)
        }
    }
    let mut de = serde_json::Deserializer::from_str(text);
    de.deserialize_map(Shape).unwrap_or_default()
}

impl ObView<'_> {
    /// The `detail` member as a [`Value`] (`null` when absent).
    pub fn detail(&self) -> Value {
        self.detail.map(value_of).unwrap_or(Value::Null)
    }

    /// The witness size: the number of slabs or entries it lists.
    pub fn witness_size(&self) -> Option<usize> {
        self.witness.and_then(|w| witness_shape(w).size)
    }

    /// How the witness proves the claim (`slabs`, `broad-phase`, ...).
    pub fn witness_by(&self) -> Option<String> {
        let w = witness_shape(self.witness?);
        w.by.or(w.kind)
    }

    /// The counterexample of a refuted obligation, from `detail`.
    pub fn counterexample(&self) -> Option<CexView> {
        if self.verdict != "refuted" {
            return None;
        }
        let detail = self.detail();
        // The documented shape is `{time, boxes, reason}`; accept it wrapped
        // once, too.
        let d = ["counterexample", "refuted"]
            .iter()
            .find_map(|k| detail.get(*k).filter(|v| v.is_object()))
            .unwrap_or(&detail);
        let boxes = lookup(d, &["boxes", "enclosures"])
            .and_then(Value::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(|b| {
                        Some(NamedBox {
                            of: get_str(b, "of")
                                .or_else(|| get_str(b, "name"))
                                .unwrap_or_else(|| "?".into()),
                            lo: b.get("lo").and_then(as_vec_f64)?,
                            hi: b.get("hi").and_then(as_vec_f64)?,
                        })
                    })
                    .collect()
            })
            .unwrap_or_default();
        Some(CexView {
            time: lookup_f64(d, &["time", "t"]),
            boxes,
            reason: lookup(d, &["reason", "message"]).and_then(|r| r.as_str().map(str::to_string)),
        })
    }
}

/// Worst margin of a per-agent falsification summary, under plausible keys.
pub(crate) fn summary_margin(v: &Value) -> Option<f64> {
    lookup_f64(v, &["worst_margin", "margin", "min_margin"])
        .or_else(|| lookup_f64(v, &["max_abs_e", "worst_e"]).map(|e| 1.0 - e.abs()))
}

/// Failures of a per-agent falsification summary.
pub(crate) fn summary_failures(v: &Value) -> Option<u64> {
    lookup(v, &["failures", "failed"]).and_then(Value::as_u64)
}
