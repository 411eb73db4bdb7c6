//! UNTRUSTED. When two synchronous straight moves of two agents' tube cubes
//! come too close ([`cubes_meet`], the lattice's geometric test,
//! [`super::lattice`]), and the same test tabled for the moves between
//! lattice nodes ([`MoveTable`]).
//!
//! **The test.** Over a step both centres move on straight lines at
//! constant velocity, so their difference `p(t)` is linear in `t`, from
//! `p0` to `p1`. The Euclidean distance between the two cubes of summed
//! half-width `hh` is `‖(|p(t)| − hh)₊‖`, a convex function of `t`; the
//! moves meet when its minimum over the step (golden-section search, after
//! two cheap bounds) is below `need`.
//!
//! **The table.** Between lattice nodes the test depends only on the
//! agents' geometry (radius and half-width), the offset of the two start
//! nodes in lattice steps, and the two moves' directions (each in
//! `{−1, 0, 1}^d`): `p0 = off·s` and `p1 = (off + d_b − d_a)·s`. The table
//! holds the test's answer at these exact offsets, for every pair of the
//! team's geometries (at most [`MAX_CLASSES`] of them; more, and there is
//! no table) and every offset within the test's reach; beyond it no two
//! moves meet (the reach exceeds `hh + need + 2s`, so one coordinate stays
//! apart over the whole step). A node's position differs from `lo + i·s`
//! by its floating-point rounding (1e-15 m in a 10 m room), far inside the
//! test's slack; the certifier's re-check decides either way. The answer
//! is a lookup instead of a golden-section search: the space-time search
//! of the repair spends most of its time in the test (measured: half of
//! the samples of a room of 65).

/// Most distinct agent geometries a table is built for.
pub const MAX_CLASSES: usize = 4;

/// Whether the cubes of summed half-width `hh` whose centres' difference
/// moves linearly from `p0` to `p1` (first `d` coordinates) come closer than
/// `need` (see the module doc).
pub fn cubes_meet(d: usize, p0: &[f64; 3], p1: &[f64; 3], hh: f64, need: f64) -> bool {
    let mut dp = [0.0; 3];
    for k in 0..d {
        dp[k] = p1[k] - p0[k];
        // Beyond reach in one coordinate over the whole step.
        if p0[k].abs().min(p1[k].abs()) > hh + need && p0[k].signum() == p1[k].signum() {
            return false;
        }
    }
    let gap2 = |t: f64| -> f64 {
        (0..d)
            .map(|k| ((p0[k] + t * dp[k]).abs() - hh).max(0.0).powi(2))
            .sum()
    };
    let need2 = need * need;
    let (g0, g1) = (gap2(0.0), gap2(1.0));
    if g0 < need2 || g1 < need2 {
        return true;
    }
    // The gap is 1-Lipschitz in `p`, which moves `‖dp‖` over the step:
    // it stays above `(gap(0) + gap(1) − ‖dp‖) / 2` throughout.
    let moved = (0..d).map(|k| dp[k] * dp[k]).sum::<f64>().sqrt();
    if 0.5 * (g0.sqrt() + g1.sqrt() - moved) > need + 1e-9 {
        return false;
    }
    // Golden-section search of the convex squared gap on [0, 1].
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut x1 = hi - phi * (hi - lo);
    let mut x2 = lo + phi * (hi - lo);
    let (mut f1, mut f2) = (gap2(x1), gap2(x2));
    for _ in 0..48 {
        if f1.min(f2) < need2 {
            return true;
        }
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - phi * (hi - lo);
            f1 = gap2(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + phi * (hi - lo);
            f2 = gap2(x2);
        }
    }
    f1.min(f2) < need2
}

/// An agent's geometry in the test: its radius and tube half-width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// Body radius.
    pub radius: f64,
    /// Tube half-width.
    pub half: f64,
}

/// The test tabled for moves between lattice nodes (see the module doc).
#[derive(Debug, Clone)]
pub struct MoveTable {
    dim: usize,
    /// Offsets per coordinate run over `−span..=span`.
    span: i32,
    /// Per agent: its geometry's class.
    class: Vec<u8>,
    classes: usize,
    /// `[class a][class b][offset][direction a][direction b]`, flattened.
    meets: Vec<bool>,
}

impl MoveTable {
    /// The table of the agents' `shapes` on a lattice of spacing `s` in
    /// `dim` coordinates, the test needing `radius_a + radius_b + extra`
    /// (clearance and slack) between the cubes, and no two moves meeting
    /// beyond `reach` in one coordinate; `None` with more than
    /// [`MAX_CLASSES`] geometries.
    pub fn new(dim: usize, s: f64, reach: f64, extra: f64, shapes: &[Shape]) -> Option<MoveTable> {
        let mut kinds: Vec<Shape> = Vec::new();
        let mut class = Vec::with_capacity(shapes.len());
        for sh in shapes {
            let c = match kinds.iter().position(|k| k == sh) {
                Some(c) => c,
                None => {
                    kinds.push(*sh);
                    kinds.len() - 1
                }
            };
            if kinds.len() > MAX_CLASSES {
                return None;
            }
            class.push(c as u8);
        }
        let span = (reach / s).ceil() as i32 + 1;
        let mut table = MoveTable {
            dim,
            span,
            class,
            classes: kinds.len(),
            meets: Vec::new(),
        };
        let (offsets, dirs) = (table.offsets(), table.dirs());
        let mut meets = vec![false; kinds.len() * kinds.len() * offsets * dirs * dirs];
        for (ca, ka) in kinds.iter().enumerate() {
            for (cb, kb) in kinds.iter().enumerate() {
                let hh = ka.half + kb.half;
                let need = ka.radius + kb.radius + extra;
                for o in 0..offsets {
                    let off = table.unflat(o, 2 * span + 1, span);
                    for da in 0..dirs {
                        let va = table.unflat(da, 3, 1);
                        for db in 0..dirs {
                            let vb = table.unflat(db, 3, 1);
                            let mut p0 = [0.0; 3];
                            let mut p1 = [0.0; 3];
                            for k in 0..dim {
                                p0[k] = f64::from(off[k]) * s;
                                p1[k] = f64::from(off[k] + vb[k] - va[k]) * s;
                            }
                            let i = table.index(ca, cb, o, da, db);
                            meets[i] = cubes_meet(dim, &p0, &p1, hh, need);
                        }
                    }
                }
            }
        }
        table.meets = meets;
        Some(table)
    }

    fn offsets(&self) -> usize {
        ((2 * self.span + 1) as usize).pow(self.dim as u32)
    }

    fn dirs(&self) -> usize {
        3usize.pow(self.dim as u32)
    }

    /// The vector of flat index `i` in base `base`, shifted by `−shift`.
    fn unflat(&self, mut i: usize, base: i32, shift: i32) -> [i32; 3] {
        let mut v = [0i32; 3];
        for x in v.iter_mut().take(self.dim) {
            *x = (i % base as usize) as i32 - shift;
            i /= base as usize;
        }
        v
    }

    /// The flat index of `v` (each coordinate in `−shift..base − shift`).
    fn flat(&self, v: &[i32; 3], base: i32, shift: i32) -> usize {
        (0..self.dim)
            .rev()
            .fold(0, |acc, k| acc * base as usize + (v[k] + shift) as usize)
    }

    fn index(&self, ca: usize, cb: usize, o: usize, da: usize, db: usize) -> usize {
        let dirs = self.dirs();
        (((ca * self.classes + cb) * self.offsets() + o) * dirs + da) * dirs + db
    }

    /// Whether agent `a` moving from grid point `a0` to its neighbour (or
    /// itself) `a1` and agent `b` moving `b0 → b1` over the same step meet.
    pub fn meets(
        &self,
        a: usize,
        a0: &[i32; 3],
        a1: &[i32; 3],
        b: usize,
        b0: &[i32; 3],
        b1: &[i32; 3],
    ) -> bool {
        let mut off = [0i32; 3];
        let mut va = [0i32; 3];
        let mut vb = [0i32; 3];
        for k in 0..self.dim {
            off[k] = b0[k] - a0[k];
            if off[k].abs() > self.span {
                return false;
            }
            va[k] = a1[k] - a0[k];
            vb[k] = b1[k] - b0[k];
        }
        let o = self.flat(&off, 2 * self.span + 1, self.span);
        let (da, db) = (self.flat(&va, 3, 1), self.flat(&vb, 3, 1));
        let (ca, cb) = (self.class[a] as usize, self.class[b] as usize);
        self.meets[self.index(ca, cb, o, da, db)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_answers_as_the_test_and_knows_a_swap_from_a_follow() {
        let s = 0.31;
        let shape = Shape {
            radius: 0.25,
            half: 0.05,
        };
        let extra = 0.02;
        let hh = 0.1;
        let need = 0.5 + extra;
        let reach = 1.01 * (hh + need + 2.0 * s);
        let table = MoveTable::new(2, s, reach, extra, &[shape, shape]).unwrap();
        let g = |x: i32, y: i32| [x, y, 0];
        // Every offset within the span and every pair of directions: the
        // table's answer is the test's at the lattice points.
        let mut met = 0;
        for ox in -6..=6 {
            for oy in -6..=6 {
                for (dax, day, dbx, dby) in (0..81).map(|i| {
                    let v = |j: i32| (i / 3i32.pow(j as u32)) % 3 - 1;
                    (v(0), v(1), v(2), v(3))
                }) {
                    let (a0, a1) = (g(10, 10), g(10 + dax, 10 + day));
                    let (b0, b1) = (g(10 + ox, 10 + oy), g(10 + ox + dbx, 10 + oy + dby));
                    let p = |u: [i32; 3], v: [i32; 3]| {
                        [f64::from(v[0] - u[0]) * s, f64::from(v[1] - u[1]) * s, 0.0]
                    };
                    let direct = cubes_meet(2, &p(a0, b0), &p(a1, b1), hh, need);
                    assert_eq!(table.meets(0, &a0, &a1, 1, &b0, &b1), direct);
                    met += usize::from(direct);
                }
            }
        }
        assert!(met > 0);
        // Two nodes apart at rest: apart; one node apart: they meet (the
        // lattice of half the resting spacing); a swap meets.
        assert!(!table.meets(0, &g(0, 0), &g(0, 0), 1, &g(2, 0), &g(2, 0)));
        assert!(table.meets(0, &g(0, 0), &g(0, 0), 1, &g(1, 0), &g(1, 0)));
        assert!(table.meets(0, &g(0, 0), &g(1, 0), 1, &g(1, 0), &g(0, 0)));
        // Far apart: never.
        assert!(!table.meets(0, &g(0, 0), &g(1, 0), 1, &g(40, 0), &g(39, 0)));
        // Too many geometries: no table.
        let many: Vec<Shape> = (0..=MAX_CLASSES)
            .map(|k| Shape {
                radius: 0.1 + 0.01 * k as f64,
                half: 0.05,
            })
            .collect();
        assert!(MoveTable::new(2, s, reach, extra, &many).is_none());
    }
}
