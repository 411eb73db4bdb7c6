//! Scenarios: the model, the TOML/JSON loader and the validator (docs/formats.md §1).
//!
//! A scenario file (`tubecert-scenario/v1`) is read into [`raw`] structs that
//! reject unknown fields, `[defaults]` are merged into each agent (a table such
//! as `dynamics` is replaced whole, not merged key by key), and [`validate`]
//! applies every rule of docs/formats.md §1, collecting all violations with their
//! field paths. The result is a [`Scenario`] with every setting explicit; its
//! canonical SHA-256 ([`Scenario::canonical_sha256`]) is the same whichever
//! syntax the file used.
//!
//! Users: every subcommand that takes a scenario; certificates embed the
//! normalised form.
//!
//! Reading is bounded (issues 12, 23): JSON is checked strictly without a
//! tree and read straight into [`raw`] ([`crate::json::read_strict`]); TOML,
//! for files written by hand, is capped at [`MAX_TOML_BYTES`] and read from
//! `toml_parser`'s tokens straight into the same structs (`toml_read`), also
//! without a tree. Lists with a limit stop at it while read, in both
//! syntaxes; points, matrix rows and a hull's points are fixed-size rows
//! ([`raw::RawVector`], [`raw::RawPoints`]), and the normalised form is
//! hashed as serialised ([`crate::canonical::write_canonical`]).
//!
//! The files: `model` (the validated scenario), `error` and `limits`, and
//! `normal` ([`read_normal`]: the normal form read back with the rules the
//! obligations need, all that `cert::verify` reads; `proofs/soundness.md`
//! §6) are trusted. The loaders' files are not: `raw` (the file as
//! written), `json_read` ([`from_json`]), `load` (files, TOML: [`load`],
//! [`from_str`], for the commands) and `toml_read`; `validate` (every form
//! rule, defaults merged, widths derived) with `checks`, `validate_agent`
//! and `validate_obstacle`; and `validate_placement` (where the agents' sets
//! lie, [`validate_all`]). The `verify` command runs them on a
//! certificate's scenario to tell its user. `gains` (the input-gain bounds
//! of a dynamics model, for the side conditions and the loaders' rule on
//! `B + Bᵀ`) is not trusted either.
//!
//! # Temporal fields (optional; absent from the normalised form when not given)
//!
//! - agent `windows = [{ box = {lo, hi}, from, to }, …]`: `R(t) ⊆ box` on
//!   the closed `[from, to]` (an instant if equal); ordered by time without
//!   overlap, inside the arena, ending by the deadline, not meeting an
//!   obstacle active during the window, and reachable from the previous task
//!   under the input bound (see [`validate`]). Per agent only, not in
//!   `[defaults]`. Obligations `window/<agent>/<k>`.
//! - agent (or `[defaults]`) `check_max_width = true`: the obligation
//!   `max-width/<agent>`.
//! - `min_width` / `max_width` may be left out: with `m` the smallest side of
//!   the start, target and window boxes, `max_width = max(m, min_width)` and
//!   `min_width = min(m, max_width) / 2`; the normalised form states them.
//! - obstacle `active = [t0, t1]`, `0 ≤ t0 ≤ t1 ≤ H`: present only then
//!   (default the whole horizon; `[0, H]` normalises to absent).
//!
//! The whole description, with the obligations, is `docs/temporal.md`.

mod checks;
mod error;
mod error_text;
mod gains;
mod json_read;
pub mod limits;
mod load;
mod model;
mod normal;
mod normal_text;
pub mod raw;
mod toml_read;
pub mod validate;
mod validate_agent;
mod validate_obstacle;
mod validate_placement;

pub(crate) use error::{field_path, friendly};
pub use error::{Issue, ScenarioError};
pub(crate) use error_text::line_column;
pub use json_read::from_json;
pub use limits::{MAX_SCENARIO_BYTES, MAX_TOML_BYTES};
pub use normal::read_normal;
// Files and TOML: for the commands and the pipeline only (`load.rs`).
pub use load::{from_str, load, parse, Syntax};
pub use model::*;
// User help that `verify` does not run (see `validate`).
pub use validate_placement::{placement_issues, validate_all};

/// JSON Schema of the scenario format (`tubecert schema scenario`).
pub const SCHEMA: &str = include_str!("scenario.schema.json");
