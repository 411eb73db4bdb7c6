//! The limits of a scenario file: sizes that keep a hostile file from
//! exhausting memory or time, applied while it is read and when it is
//! validated (docs/formats.md §1). No valid scenario comes near them.

/// Largest scenario file accepted, in bytes (a hostile file stops here).
pub const MAX_SCENARIO_BYTES: usize = 16 * 1024 * 1024;
/// Largest TOML scenario, in bytes: TOML is for files written by hand (a
/// hand-written scenario is a few KB; `gen` at the agent and obstacle limits
/// writes 3.2 MB). A larger scenario is written as JSON.
pub const MAX_TOML_BYTES: usize = 4 * 1024 * 1024;
/// Deepest nesting of TOML arrays and inline tables, and most parts of a
/// TOML key (a scenario needs 6 and 4).
pub const MAX_TOML_DEPTH: usize = 64;
/// Most agents in one scenario (100,000: a fleet of that size is 12 MB of
/// JSON with `defaults`; every rule's work is linear or `N log N` in the
/// agents, the placement rules' within [`MAX_AGENT_OBSTACLE_PAIRS`]).
pub const MAX_AGENTS: usize = 100_000;
/// Most agents times obstacles in one scenario: each of an agent's sets is
/// tested against each obstacle (10⁸, the product of the former limits of
/// 10,000 agents and 10,000 obstacles, so a fleet of 100,000 agents may have
/// 1,000 obstacles).
pub const MAX_AGENT_OBSTACLE_PAIRS: usize = 100_000_000;
/// Most obstacles in one scenario.
pub const MAX_OBSTACLES: usize = 10_000;
/// Most points of one convex obstacle.
pub const MAX_HULL_POINTS: usize = 1_000;
/// Longest agent or obstacle name.
pub const MAX_NAME_LEN: usize = 64;
/// Longest scenario name or description.
pub const MAX_TEXT_LEN: usize = 4096;
/// Most timed windows of one agent.
pub const MAX_WINDOWS: usize = 1_000;
/// Largest magnitude of an integer priority (exact in an `f64`).
pub const MAX_PRIORITY: i64 = 1 << 53;

/// Most issues listed for one file; the rest are counted in a final issue (a
/// hostile file with 10,000 identical start sets has 50 million overlapping
/// pairs, which must not become 50 million messages).
pub const MAX_ISSUES: usize = 100;

/// Work limit of the box-versus-hull tests of one scenario, in hull points
/// summed over the GJK tests run (plus [`HULL_TEST_OVERHEAD`] each).
/// Each hull is built once (parry) and every test scans its vertices a few
/// times, so 2,000 agents near twenty 1,000-point hulls (a 1 MB file) would
/// still cost minutes; with the limit the worst case is well under a second.
/// Realistic scenarios stay far below: a test runs only for a box that meets
/// a hull's bounding box but contains none of its points.
pub const MAX_HULL_WORK: usize = 200_000;

/// Fixed cost of one box-versus-hull test in the [`MAX_HULL_WORK`] budget.
pub const HULL_TEST_OVERHEAD: usize = 50;
