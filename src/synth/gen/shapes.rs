//! The classic multi-robot shapes as generated scenarios (`tubecert gen
//! --layout doorway|room`), deterministic for their parameters and seed, and
//! validated before they are returned.
//!
//! - **Doorway** ([`doorway`]): a wall across the arena with one gap (`gap`
//!   metres, default 1 m); half the team stands in a grid on each side (sets
//!   of 0.5 m, 1 m apart) and every agent goes to the mirror image of its
//!   start on the other side, which is the start set of an agent there:
//!   the two halves swap through the gap.
//! - **Room** ([`room`]): a square room (`size`, default 10 m) with box
//!   obstacles (`obstacles`, 0.5–1.5 m a side, a metre apart), starts and
//!   targets placed at random one after the other (random sequential
//!   placement): starts pairwise apart, targets pairwise apart and apart
//!   from their own start (a target may lie on another agent's start), every
//!   set clear of the boxes by the radius plus 0.2 m. Sets are as far apart
//!   as the count allows: by the gap that leaves a third agent a passage
//!   between two agents of the largest radius at the centres of neighbouring
//!   sets (tubes of the minimum width), or by less, a tenth of a metre at a
//!   time, down to at least 0.2 m and enough that the two do not meet.
//!
//! Deadlines and mixed radii and speeds follow [`super::GenParams`] as for
//! the other layouts.

use std::fmt::Write;

use super::{
    finish, gap, header, round2, vec_str, write_agents, write_defaults, Attempts, GenError,
    GenParams, Member, SplitMix64, KEEP, MIN_WIDTH, SET,
};
use crate::scenario;

pub(super) fn check_count(p: &GenParams, least: usize, layout: &str) -> Result<(), GenError> {
    if p.agents < least || p.agents > scenario::validate::MAX_AGENTS {
        return Err(GenError::Params(format!(
            "--agents must be {least} to {} for the {layout}, found {}",
            scenario::validate::MAX_AGENTS,
            p.agents
        )));
    }
    if p.dim != 2 {
        return Err(GenError::Params(format!(
            "the {layout} layout is planar: --dim must be 2, found {}",
            p.dim
        )));
    }
    Ok(())
}

fn write_box(t: &mut String, name: &str, lo: &[f64], hi: &[f64]) {
    let _ = writeln!(
        t,
        "[[obstacles]]\nname = \"{name}\"\nbox = {{ lo = {}, hi = {} }}\n",
        vec_str(lo),
        vec_str(hi)
    );
}

/// The doorway swap (see the module doc): `p.agents ≥ 2` agents, a gap of
/// `gap` metres (`0 < gap`, and wide enough for one body and the minimum
/// width is the user's business: a gap too narrow is a scenario without a
/// plan, which `plan` reports).
pub fn doorway(p: &GenParams, gap_width: f64) -> Result<(String, scenario::Scenario), GenError> {
    check_count(p, 2, "doorway")?;
    if !(gap_width.is_finite() && gap_width > 0.0 && gap_width <= 100.0) {
        return Err(GenError::Params(format!(
            "--gap must be a width in (0, 100] metres, found {gap_width}"
        )));
    }
    let n = p.agents;
    let per_side = n.div_ceil(2);
    let rows = per_side.min(5);
    let cols = per_side.div_ceil(rows);
    let pitch = 1.0;
    let wall_lo = cols as f64 * pitch + 1.25;
    let wall_hi = wall_lo + 0.5;
    let width = wall_lo + wall_hi;
    let height = (rows as f64 * pitch + 0.5).max(gap_width + 2.0);
    let g0 = round2(0.5 * height - 0.5 * gap_width);
    let g1 = round2(0.5 * height + 0.5 * gap_width);
    // Grid cell (column from the wall outwards reversed, row) on the left.
    let left = |k: usize| -> (Vec<f64>, Vec<f64>) {
        let (c, r) = (k / rows, k % rows);
        let lo = vec![
            round2(0.5 + c as f64 * pitch),
            round2(0.5 * height - 0.5 * rows as f64 * pitch + 0.25 + r as f64 * pitch),
        ];
        let hi = lo.iter().map(|x| round2(x + SET)).collect();
        (lo, hi)
    };
    let mirror = |(lo, hi): (Vec<f64>, Vec<f64>)| -> (Vec<f64>, Vec<f64>) {
        (
            vec![round2(width - hi[0]), lo[1]],
            vec![round2(width - lo[0]), hi[1]],
        )
    };
    let mut members = Vec::with_capacity(n);
    let mut slot = 0;
    while members.len() < n {
        let here = left(slot);
        let there = mirror(here.clone());
        members.push(Member {
            name: format!("agent-{}", members.len() + 1),
            start: here.clone(),
            target: there.clone(),
        });
        if members.len() < n {
            members.push(Member {
                name: format!("agent-{}", members.len() + 1),
                start: there,
                target: here,
            });
        }
        slot += 1;
    }
    let mut t = String::new();
    header(
        &mut t,
        p,
        &format!("--layout doorway --gap {gap_width:?} --agents {n}"),
        &format!("doorway-{n}"),
        &format!("doorway swap: {n} agents swap sides through a {gap_width:?} m gap in a wall"),
        2,
    );
    let _ = writeln!(
        t,
        "[arena]\nlo = {}\nhi = {}\n",
        vec_str(&[0.0, 0.0]),
        vec_str(&[round2(width), round2(height)])
    );
    write_box(
        &mut t,
        "wall-south",
        &[round2(wall_lo), 0.0],
        &[round2(wall_hi), g0],
    );
    write_box(
        &mut t,
        "wall-north",
        &[round2(wall_lo), g1],
        &[round2(wall_hi), round2(height)],
    );
    write_defaults(&mut t, p);
    write_agents(&mut t, p, &members)?;
    finish(t)
}

/// A start or target set: its lower and upper corners.
type Set = (Vec<f64>, Vec<f64>);

/// Starts, then targets (each apart from its own start), placed one after
/// the other at random with gaps of at least `sep` within each family and
/// `keep` from the boxes; `None` when the attempts run out.
fn place_sets(
    rng: &mut SplitMix64,
    n: usize,
    size: f64,
    r: f64,
    sep: f64,
    keep: f64,
    boxes: &[(Vec<f64>, Vec<f64>)],
) -> Option<(Vec<Set>, Vec<Set>)> {
    let mut attempts = 0;
    let budget = 2000 * (n + 10);
    let mut place = |rng: &mut SplitMix64, list: &[Set], own: Option<&Set>| -> Option<Set> {
        loop {
            attempts += 1;
            if attempts > budget {
                return None;
            }
            let lo: Vec<f64> = (0..2)
                .map(|_| round2(rng.range(r + 0.05, size - SET - r - 0.05)))
                .collect();
            let hi: Vec<f64> = lo.iter().map(|x| round2(x + SET)).collect();
            let apart = |(a, b): &Set| gap(a, b, &lo, &hi) >= sep;
            if list.iter().all(apart)
                && own.is_none_or(apart)
                && boxes.iter().all(|(a, b)| gap(a, b, &lo, &hi) >= keep)
            {
                return Some((lo, hi));
            }
        }
    };
    let mut starts: Vec<Set> = Vec::with_capacity(n);
    for _ in 0..n {
        let s = place(rng, &starts, None)?;
        starts.push(s);
    }
    let mut targets: Vec<Set> = Vec::with_capacity(n);
    for i in 0..n {
        let t = place(rng, &targets, Some(&starts[i]))?;
        targets.push(t);
    }
    Some((starts, targets))
}

/// The room (see the module doc): `p.agents` agents and `p.obstacles`
/// boxes in a square room of side `size` metres, from `p.seed`.
pub fn room(p: &GenParams, size: f64) -> Result<(String, scenario::Scenario), GenError> {
    check_count(p, 1, "room")?;
    if !(2.0..=10_000.0).contains(&size) {
        return Err(GenError::Params(format!(
            "--size must be a side in [2, 10000] metres, found {size}"
        )));
    }
    if p.obstacles > scenario::validate::MAX_OBSTACLES {
        return Err(GenError::Params(format!(
            "--obstacles must be at most {}",
            scenario::validate::MAX_OBSTACLES
        )));
    }
    let mut rng = SplitMix64::new(p.seed);
    let r = p.largest_radius();
    // The least gap at which neighbours at their sets' centres do not meet,
    // and the gap at which one more agent passes between them.
    let sep_min = (2.0 * r + MIN_WIDTH + 0.1 - SET).max(0.2);
    let sep_pass = (4.0 * r + 2.0 * MIN_WIDTH + 0.1 - SET).max(sep_min);
    let keep = r + KEEP;
    let mut boxes: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    let what = format!("{} boxes", p.obstacles);
    let mut tries = Attempts::new(what, 1000 * (p.obstacles + 1));
    while boxes.len() < p.obstacles {
        tries.spend()?;
        let w = [rng.range(0.5, 1.5), rng.range(0.5, 1.5)];
        let lo: Vec<f64> = (0..2)
            .map(|k| round2(rng.range(0.0, size - w[k])))
            .collect();
        let hi: Vec<f64> = (0..2).map(|k| round2(lo[k] + w[k])).collect();
        // Boxes apart from each other by a passage of a metre.
        if boxes.iter().any(|(a, b)| gap(a, b, &lo, &hi) < 1.0) {
            continue;
        }
        boxes.push((lo, hi));
    }
    // Random sequential placement, starts and targets each pairwise apart,
    // as far apart as the count allows: from the gap that leaves a passage
    // down to the least one, a tenth of a metre at a time.
    let mut sep = sep_pass;
    let (starts, targets) = loop {
        let mut draw = SplitMix64::new(rng.next_u64());
        match place_sets(&mut draw, p.agents, size, r, sep, keep, &boxes) {
            Some(x) => break x,
            None if sep > sep_min + 1e-9 => sep = (sep - 0.1).max(sep_min),
            None => {
                return Err(GenError::Crowded {
                    what: format!("{} start and target sets", p.agents),
                    attempts: 2000 * (p.agents + 10),
                })
            }
        }
    };
    let members: Vec<Member> = (0..p.agents)
        .map(|i| Member {
            name: format!("agent-{}", i + 1),
            start: starts[i].clone(),
            target: targets[i].clone(),
        })
        .collect();
    let n = p.agents;
    let mut t = String::new();
    header(
        &mut t,
        p,
        &format!(
            "--layout room --size {size:?} --obstacles {} --seed {} --agents {n}",
            p.obstacles, p.seed
        ),
        &format!("room-{n}-o{}-s{}", p.obstacles, p.seed),
        &format!(
            "room: {n} agents in a {size:?} m room with {} boxes, seed {}",
            p.obstacles, p.seed
        ),
        2,
    );
    let _ = writeln!(
        t,
        "[arena]\nlo = {}\nhi = {}\n",
        vec_str(&[0.0, 0.0]),
        vec_str(&[size, size])
    );
    for (i, (lo, hi)) in boxes.iter().enumerate() {
        write_box(&mut t, &format!("B{}", i + 1), lo, hi);
    }
    write_defaults(&mut t, p);
    write_agents(&mut t, p, &members)?;
    finish(t)
}

#[cfg(test)]
mod tests {
    use super::super::Deadlines;
    use super::*;

    #[test]
    fn doorway_halves_swap_through_the_gap() {
        let (_, s) = doorway(&GenParams::new(20, 2, 0, 0), 1.0).unwrap();
        assert_eq!(s.agents.len(), 20);
        assert_eq!(s.obstacles.len(), 2);
        let wall_x = s.obstacles[0].shape.bounding_box();
        for a in &s.agents {
            // Every agent crosses the wall.
            let (sc, tc) = (a.start.center(), a.target.center());
            assert!(
                (sc[0] - wall_x.lo[0]) * (tc[0] - wall_x.lo[0]) < 0.0,
                "{}",
                a.name
            );
            // Its target is another agent's start.
            assert!(s.agents.iter().any(|b| b.start == a.target));
        }
        let gap = s.obstacles[1].shape.bounding_box().lo[1] - wall_x.hi[1];
        assert!((gap - 1.0).abs() < 1e-9, "{gap}");
        assert!(doorway(&GenParams::new(1, 2, 0, 0), 1.0).is_err());
        assert!(doorway(&GenParams::new(4, 2, 0, 0), -1.0).is_err());
    }

    #[test]
    fn room_places_a_dense_team_of_large_robots_apart_and_clear_of_the_boxes() {
        let p = GenParams {
            radius: 0.25,
            ..GenParams::new(65, 2, 5, 3)
        };
        let (a, s) = room(&p, 10.0).unwrap();
        let (b, _) = room(&p, 10.0).unwrap();
        assert_eq!(a, b);
        assert_eq!((s.agents.len(), s.obstacles.len()), (65, 5));
        assert!(s.arena.hi == vec![10.0, 10.0]);
        for x in &s.agents {
            let g = gap(&x.start.lo, &x.start.hi, &x.target.lo, &x.target.hi);
            assert!(g >= 0.2 - 1e-9, "{}", x.name);
        }
    }

    #[test]
    fn deadline_factor_and_fixed_deadlines_and_mixed_teams() {
        let p = GenParams {
            deadlines: Deadlines::Factor(1.2),
            ..GenParams::new(8, 2, 0, 0)
        };
        let (text, s) = super::super::circle(&p).unwrap();
        assert!(text.contains("--deadline-factor 1.2"));
        for a in &s.agents {
            let lb = crate::quality::lower_bound(&s, a).unwrap();
            let (c, d) = (a.start.center(), a.target.center());
            let straight = ((c[0] - d[0]).powi(2) + (c[1] - d[1]).powi(2)).sqrt() / 0.78;
            assert!(a.deadline >= 1.2 * straight - 1e-9 && a.deadline <= 1.2 * straight + 0.1);
            assert!(a.deadline >= 1.2 * lb - 1e-9);
        }
        let p = GenParams {
            deadlines: Deadlines::Fixed(32.0),
            mixed: true,
            ..GenParams::new(10, 2, 0, 4)
        };
        let (_, s) = doorway(&p, 1.0).unwrap();
        assert!(s.agents.iter().all(|a| a.deadline == 32.0));
        let radii: std::collections::BTreeSet<u64> =
            s.agents.iter().map(|a| a.radius.to_bits()).collect();
        let bounds: std::collections::BTreeSet<u64> = s
            .agents
            .iter()
            .map(|a| a.input_bound.unwrap().to_bits())
            .collect();
        assert!(radii.len() > 3 && bounds.len() > 3);
        assert!(s
            .agents
            .iter()
            .all(|a| (0.05..=0.15).contains(&a.radius)
                && (0.5..=1.5).contains(&a.input_bound.unwrap())));
    }
}
