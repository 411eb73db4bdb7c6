//! How much one report shows: figures, table rows, boxes. Tables count
//! what they leave out, figures say so in a note.

/// Most per-agent tube figures drawn in one report.
pub const MAX_TUBE_FIGURES: usize = 12;

/// Most rows printed in one table (the rest is counted).
pub const MAX_TABLE_ROWS: usize = 300;

/// Most falsification counterexamples drawn as figures.
pub(crate) const MAX_CEX_FIGURES: usize = 4;

/// Boxes drawn in the arena figure, shared by all agents.
pub(crate) const ARENA_BOX_BUDGET: usize = 2400;

/// Most close-ups of refuted obligations in a report.
pub(crate) const MAX_REFUTED_FIGURES: usize = 5;
