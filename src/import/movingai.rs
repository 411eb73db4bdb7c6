//! MovingAI benchmarks (`.map` + `.scen`, the format of the grid MAPF
//! benchmark suite) as tubecert scenarios.
//!
//! # The map
//!
//! `type octile`, `height H`, `width W` (either order), `map`, then `H`
//! rows of `W` characters. Free cells: `.` `G` `S`; blocked: `@` `O` `T`
//! `W` (out of bounds, trees, water); any other character is refused. Cell
//! `(x, y)` is column `x`, row `y` (row 0 is the first row of the file), as
//! in the `.scen` file and in the solvers' output.
//!
//! # The scenario written
//!
//! With cell size `C`, radius `R`, speed `V` and the first `K` entries of
//! the `.scen` file (its `version` line, then per line bucket, map, width,
//! height, start x, start y, goal x, goal y, optimal length; tab-separated):
//!
//! - arena `[0, W·C] × [0, H·C]`; cell `(x, y)` is the square
//!   `[x·C, (x+1)·C] × [y·C, (y+1)·C]` (the world's `y` runs along the
//!   rows);
//! - the blocked cells as boxes, merged greedily into maximal rectangles
//!   (from the first uncovered blocked cell in row order, the larger of the
//!   rectangle grown right then down and the one grown down then right);
//! - agent `agent-i` (the `i`-th entry, 0-based): start and target sets
//!   are the squares of side `C/2` around the start and goal cell centres
//!   (so the sets of distinct cells are `C/2` apart: start sets never
//!   overlap, nor do target sets, and no set meets a blocked cell), radius
//!   `R`; `min_width = C/100` (so any tracking tolerance of at least `C/200`
//!   passes `wellformed`) and `max_width = C/2`;
//! - `single_integrator` dynamics of gain 1, no disturbance, controller
//!   gain 1, **input bound `2·V`** (the execution's speed `V` per axis, and as
//!   much again for the controller to correct);
//! - one **deadline** for every agent, also the horizon: `4·(d + K)·τ` with
//!   `τ = C/V` and `d` the largest over the agents of the Manhattan
//!   distance and `⌈√2·L⌉` (`L` the `.scen` file's optimal length, 8-connected:
//!   a 4-connected path is at most `√2·L` steps), so that a solution with
//!   detours and waits still fits; `--deadline` sets it instead.
//!
//! Refused, naming the file and the line: a map line of another length,
//! fewer rows than `height`, an unknown character, a `.scen` line of another
//! shape, a map size other than the map's, a start or goal outside the map
//! or on a blocked cell, two of the `K` agents with the same start or the
//! same goal, fewer than `K` entries, and a scenario that validation refuses
//! (e.g. more boxes than [`crate::scenario::validate::MAX_OBSTACLES`]).

use std::fmt::Write as _;
use std::path::Path;

use super::error::{invalid, ImportError};
use crate::scenario::{self, Scenario};

/// Largest `.map` or `.scen` file read, in bytes.
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;

/// Most cells of a map (`width × height`).
pub const MAX_CELLS: usize = 1 << 26;

/// A MovingAI map.
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `blocked[y * width + x]`.
    pub blocked: Vec<bool>,
}

impl Map {
    /// Is cell `(x, y)` blocked?
    pub fn is_blocked(&self, x: usize, y: usize) -> bool {
        self.blocked[y * self.width + x]
    }
}

/// Parses a `.map` file; errors name the line.
pub fn parse_map(text: &str) -> Result<Map, ImportError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')));
    let (mut width, mut height) = (None, None);
    let mut saw_map = false;
    for (n, line) in lines.by_ref() {
        let at = format!("line {n}");
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            [] => continue,
            ["map"] => {
                saw_map = true;
                break;
            }
            ["type", _] => {}
            ["height", v] | ["width", v] => {
                let v: usize = v.parse().ok().filter(|&v| v > 0).ok_or_else(|| {
                    invalid(&at, format!("{} must be a positive integer", words[0]))
                })?;
                if words[0] == "height" {
                    height = Some(v)
                } else {
                    width = Some(v)
                }
            }
            _ => {
                return Err(invalid(
                    at,
                    format!(
                        "expected type, height, width or map, found {:?}",
                        super::error::shown(line)
                    ),
                ))
            }
        }
    }
    let (Some(width), Some(height), true) = (width, height, saw_map) else {
        return Err(invalid(
            "",
            "the header needs height H, width W and a map line",
        ));
    };
    if width.saturating_mul(height) > MAX_CELLS {
        return Err(invalid(
            "",
            format!("{width} x {height} cells: more than the limit {MAX_CELLS}"),
        ));
    }
    let mut blocked = Vec::with_capacity(width * height);
    let mut rows = 0;
    for (n, line) in lines {
        if rows == height {
            if line.trim().is_empty() {
                continue;
            }
            return Err(invalid(
                format!("line {n}"),
                format!("more than {height} rows (height {height})"),
            ));
        }
        let row: Vec<char> = line.chars().collect();
        if row.len() != width {
            return Err(invalid(
                format!("line {n}"),
                format!("row {rows} has {} cells, the width is {width}", row.len()),
            ));
        }
        for (x, c) in row.into_iter().enumerate() {
            blocked.push(match c {
                '.' | 'G' | 'S' => false,
                '@' | 'O' | 'T' | 'W' => true,
                other => {
                    return Err(invalid(
                        format!("line {n}"),
                        format!(
                        "cell ({x}, {rows}) is {:?}: a cell is . G S (free) or @ O T W (blocked)",
                        other.escape_default().to_string()
                    ),
                    ))
                }
            });
        }
        rows += 1;
    }
    if rows != height {
        return Err(invalid("", format!("{rows} rows, the height is {height}")));
    }
    Ok(Map {
        width,
        height,
        blocked,
    })
}

/// One `.scen` entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Entry {
    /// Its line in the file.
    pub line: usize,
    /// Start cell.
    pub start: (usize, usize),
    /// Goal cell.
    pub goal: (usize, usize),
    /// The optimal (8-connected) length the file gives.
    pub optimal: f64,
}

/// The first `k` entries of a `.scen` file for `map`; errors name the line.
pub fn parse_scen(text: &str, map: &Map, k: usize) -> Result<Vec<Entry>, ImportError> {
    let mut out: Vec<Entry> = Vec::with_capacity(k.min(map.width * map.height));
    let mut starts = std::collections::HashMap::new();
    let mut goals = std::collections::HashMap::new();
    let mut saw_version = false;
    for (i, line) in text.lines().enumerate() {
        if out.len() == k {
            break;
        }
        let n = i + 1;
        let at = format!("line {n}");
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        if !saw_version {
            let words: Vec<&str> = line.split_whitespace().collect();
            if words.first() == Some(&"version") && words.len() == 2 {
                saw_version = true;
                continue;
            }
            return Err(invalid(
                at,
                "a .scen file starts with a version line (version 1)",
            ));
        }
        let fields: Vec<&str> = if line.contains('\t') {
            line.split('\t').collect()
        } else {
            line.split_whitespace().collect()
        };
        if fields.len() != 9 {
            return Err(invalid(
                at,
                format!("{} fields: an entry is bucket, map, width, height, start x, start y, goal x, goal y, optimal length", fields.len()),
            ));
        }
        let int = |j: usize, what: &str| -> Result<usize, ImportError> {
            fields[j].trim().parse::<usize>().map_err(|_| {
                invalid(
                    format!("line {n}"),
                    format!(
                        "{what} {:?} is not a non-negative integer",
                        super::error::shown(fields[j])
                    ),
                )
            })
        };
        let (w, h) = (int(2, "the map width")?, int(3, "the map height")?);
        if (w, h) != (map.width, map.height) {
            return Err(invalid(
                at,
                format!(
                    "the entry is for a {w} x {h} map, the map is {} x {}",
                    map.width, map.height
                ),
            ));
        }
        let start = (int(4, "start x")?, int(5, "start y")?);
        let goal = (int(6, "goal x")?, int(7, "goal y")?);
        for (what, (x, y)) in [("start", start), ("goal", goal)] {
            if x >= map.width || y >= map.height {
                return Err(invalid(
                    &at,
                    format!("the {what} cell ({x}, {y}) is outside the map"),
                ));
            }
            if map.is_blocked(x, y) {
                return Err(invalid(
                    &at,
                    format!("the {what} cell ({x}, {y}) is blocked"),
                ));
            }
        }
        let optimal: f64 = fields[8]
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| invalid(&at, "the optimal length is not a finite number >= 0"))?;
        let agent = out.len();
        for (what, cell, seen) in [("start", start, &mut starts), ("goal", goal, &mut goals)] {
            if let Some((other, line)) = seen.insert(cell, (agent, n)) {
                return Err(invalid(
                    &at,
                    format!(
                        "agent-{agent} has the {what} cell ({}, {}) of agent-{other} (line {line}): MAPF {what}s are distinct",
                        cell.0, cell.1
                    ),
                ));
            }
        }
        out.push(Entry {
            line: n,
            start,
            goal,
            optimal,
        });
    }
    if out.len() < k {
        return Err(invalid(
            "",
            format!("{} entries, --agents asks for {k}", out.len()),
        ));
    }
    Ok(out)
}

/// A rectangle of cells `x0..=x1`, `y0..=y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// First column.
    pub x0: usize,
    /// First row.
    pub y0: usize,
    /// Last column.
    pub x1: usize,
    /// Last row.
    pub y1: usize,
}

/// The blocked cells as disjoint rectangles covering them exactly, merged
/// greedily (module documentation).
pub fn rectangles(map: &Map) -> Vec<Rect> {
    let (w, h) = (map.width, map.height);
    let mut covered = vec![false; w * h];
    let open = |covered: &[bool], x: usize, y: usize| map.blocked[y * w + x] && !covered[y * w + x];
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if !open(&covered, x, y) {
                continue;
            }
            // right, then down
            let mut a = Rect {
                x0: x,
                y0: y,
                x1: x,
                y1: y,
            };
            while a.x1 + 1 < w && open(&covered, a.x1 + 1, y) {
                a.x1 += 1;
            }
            while a.y1 + 1 < h && (a.x0..=a.x1).all(|c| open(&covered, c, a.y1 + 1)) {
                a.y1 += 1;
            }
            // down, then right
            let mut b = Rect {
                x0: x,
                y0: y,
                x1: x,
                y1: y,
            };
            while b.y1 + 1 < h && open(&covered, x, b.y1 + 1) {
                b.y1 += 1;
            }
            while b.x1 + 1 < w && (b.y0..=b.y1).all(|r| open(&covered, b.x1 + 1, r)) {
                b.x1 += 1;
            }
            let area = |r: &Rect| (r.x1 - r.x0 + 1) * (r.y1 - r.y0 + 1);
            let r = if area(&b) > area(&a) { b } else { a };
            for yy in r.y0..=r.y1 {
                for xx in r.x0..=r.x1 {
                    covered[yy * w + xx] = true;
                }
            }
            out.push(r);
        }
    }
    out
}

/// The parameters of `import --movingai`.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Agents: the first `K` entries.
    pub agents: usize,
    /// Cell size `C` (m).
    pub cell: f64,
    /// Body radius `R` (m).
    pub radius: f64,
    /// Speed `V` (m/s).
    pub speed: f64,
    /// The deadline (and horizon), seconds; `None`: the default.
    pub deadline: Option<f64>,
}

/// What `import --movingai` makes.
#[derive(Debug, Clone)]
pub struct Converted {
    /// The scenario as TOML text.
    pub toml: String,
    /// The same, validated.
    pub scenario: Scenario,
    /// Boxes the blocked cells were merged into.
    pub boxes: usize,
    /// Blocked cells.
    pub blocked: usize,
    /// Things worth saying (e.g. a radius that makes bodies touch walls).
    pub warnings: Vec<String>,
}

/// Reads a `.map` and a `.scen` file into a scenario (errors name the file).
pub fn load(map_path: &Path, scen_path: &Path, p: &Params) -> Result<Converted, ImportError> {
    let in_file = |file: &Path| {
        let shown = crate::term::sanitize(&file.display().to_string()); // a path, shown whole
        move |e: ImportError| match e {
            ImportError::Invalid { path, message } if path.is_empty() => {
                invalid(shown.clone(), message)
            }
            ImportError::Invalid { path, message } => invalid(format!("{shown}: {path}"), message),
            ImportError::Io { path, source } => invalid(
                crate::term::sanitize(&path),
                format!("cannot read: {source}"),
            ),
        }
    };
    let read = |file: &Path| super::error::read_text(file, MAX_FILE_BYTES).map_err(in_file(file));
    let map = parse_map(&read(map_path)?).map_err(in_file(map_path))?;
    let scen_text = read(scen_path)?;
    check_params(p)?;
    let entries = parse_scen(&scen_text, &map, p.agents).map_err(in_file(scen_path))?;
    let name = scenario_name(scen_path, p.agents);
    convert(&map, &entries, p, &name, &describe(map_path, scen_path))
}

fn check_params(p: &Params) -> Result<(), ImportError> {
    let positive = |x: f64| x.is_finite() && x > 0.0;
    let max = scenario::validate::MAX_AGENTS;
    if p.agents == 0 || p.agents > max {
        return Err(invalid(
            "",
            format!("--agents must be 1 to {max}, found {}", p.agents),
        ));
    }
    if !positive(p.cell) {
        return Err(invalid(
            "",
            format!(
                "--cell must be a positive number (metres), found {}",
                p.cell
            ),
        ));
    }
    if !(p.radius.is_finite() && p.radius >= 0.0) {
        return Err(invalid(
            "",
            format!(
                "--radius must be a number >= 0 (metres), found {}",
                p.radius
            ),
        ));
    }
    if !positive(p.speed) {
        return Err(invalid(
            "",
            format!("--speed must be a positive number (m/s), found {}", p.speed),
        ));
    }
    if let Some(d) = p.deadline.filter(|&d| !positive(d)) {
        return Err(invalid(
            "",
            format!("--deadline must be a positive number (seconds), found {d}"),
        ));
    }
    Ok(())
}

fn describe(map: &Path, scen: &Path) -> String {
    let base = |p: &Path| {
        p.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    format!("MovingAI map {}, scenario {}", base(map), base(scen))
}

/// `<scen stem>-<K>`, in the characters names allow.
fn scenario_name(scen: &Path, k: usize) -> String {
    let stem = scen
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let clean: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "_.-".contains(c) {
                c
            } else {
                '-'
            }
        })
        .collect();
    let clean = clean.trim_start_matches(|c: char| !c.is_ascii_alphanumeric());
    if clean.is_empty() {
        format!("movingai-{k}")
    } else {
        format!("{clean}-{k}")
    }
}

/// The scenario of a parsed map and its entries.
pub fn convert(
    map: &Map,
    entries: &[Entry],
    p: &Params,
    name: &str,
    description: &str,
) -> Result<Converted, ImportError> {
    check_params(p)?;
    let c = p.cell;
    let k = entries.len();
    let tau = c / p.speed;
    let d = entries
        .iter()
        .map(|e| {
            let manhattan = e.start.0.abs_diff(e.goal.0) + e.start.1.abs_diff(e.goal.1);
            (manhattan as f64).max((std::f64::consts::SQRT_2 * e.optimal).ceil())
        })
        .fold(0.0_f64, f64::max);
    let deadline = p.deadline.unwrap_or(4.0 * (d + k as f64) * tau);
    let rects = rectangles(map);
    let mut t = String::new();
    let num = |x: f64| format!("{x:?}");
    let _ = writeln!(
        t,
        "# Written by `tubecert import --movingai`: {description}, the first {k} agents;"
    );
    let _ = writeln!(
        t,
        "# cell C = {} m, radius R = {} m, speed V = {} m/s (a step takes C/V = {} s).",
        num(c),
        num(p.radius),
        num(p.speed),
        num(tau)
    );
    let _ = writeln!(
        t,
        "# Cell (x, y) is column x, row y: the square [x*C, (x+1)*C] x [y*C, (y+1)*C]."
    );
    let _ = writeln!(t, "format = \"tubecert-scenario/v1\"");
    let _ = writeln!(t, "name = \"{name}\"");
    let _ = writeln!(
        t,
        "description = \"{}, {k} agents, cell {} m, speed {} m/s\"",
        description.replace('\\', "\\\\").replace('"', "\\\""),
        num(c),
        num(p.speed)
    );
    let _ = writeln!(t, "dimension = 2");
    let _ = writeln!(t, "horizon = {}\n", num(deadline));
    let _ = writeln!(
        t,
        "[arena]\nlo = [0.0, 0.0]\nhi = [{}, {}]\n",
        num(map.width as f64 * c),
        num(map.height as f64 * c)
    );
    for (i, r) in rects.iter().enumerate() {
        let _ = writeln!(
            t,
            "[[obstacles]]\nname = \"block-{i}\"\nbox = {{ lo = [{}, {}], hi = [{}, {}] }}\n",
            num(r.x0 as f64 * c),
            num(r.y0 as f64 * c),
            num((r.x1 + 1) as f64 * c),
            num((r.y1 + 1) as f64 * c)
        );
    }
    let _ = writeln!(t, "[defaults]");
    let _ = writeln!(t, "deadline = {}", num(deadline));
    let _ = writeln!(t, "radius = {}", num(p.radius));
    let _ = writeln!(t, "disturbance = 0.0");
    let _ = writeln!(t, "min_width = {}", num(c / 100.0));
    let _ = writeln!(t, "max_width = {}", num(c / 2.0));
    let _ = writeln!(
        t,
        "dynamics = {{ model = \"single_integrator\", gain_min = 1.0, gain_max = 1.0 }}"
    );
    let _ = writeln!(t, "controller = {{ gain = 1.0 }}");
    let _ = writeln!(t, "input_bound = {}\n", num(2.0 * p.speed));
    let set = |(x, y): (usize, usize)| {
        let (cx, cy) = ((x as f64 + 0.5) * c, (y as f64 + 0.5) * c);
        let h = c / 4.0;
        format!(
            "{{ lo = [{}, {}], hi = [{}, {}] }}",
            num(cx - h),
            num(cy - h),
            num(cx + h),
            num(cy + h)
        )
    };
    for (i, e) in entries.iter().enumerate() {
        let _ = writeln!(
            t,
            "[[agents]]  # .scen line {}: ({}, {}) -> ({}, {})\nname = \"agent-{i}\"\nstart = {}\ntarget = {}\n",
            e.line, e.start.0, e.start.1, e.goal.0, e.goal.1,
            set(e.start),
            set(e.goal)
        );
    }
    let scenario = scenario::from_str(&t, scenario::Syntax::Toml).map_err(|e| {
        let issues: Vec<String> = e.issues().iter().map(|i| i.to_string()).collect();
        invalid(
            "",
            format!(
                "the scenario made from the map is not valid: {}",
                issues.join("; ")
            ),
        )
    })?;
    let mut warnings = Vec::new();
    if 2.0 * p.radius >= c {
        warnings.push(format!(
            "radius {} m is at least half the cell {} m: bodies in neighbouring cells touch, and so does a body next to a blocked cell or the arena's edge (touching is a collision)",
            num(p.radius), num(c)
        ));
    }
    Ok(Converted {
        toml: t,
        scenario,
        boxes: rects.len(),
        blocked: map.blocked.iter().filter(|&&b| b).count(),
        warnings,
    })
}
