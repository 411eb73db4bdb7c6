//! UNTRUSTED: a persistent space-time index of tubes' boxes, kept in step
//! with a changing set of tubes (the placed agents of a negotiation).
//!
//! A negotiation places agents one at a time, and every route search asks
//! about the tubes placed so far. Rebuilding a bounding-volume hierarchy from
//! every placed tube's boxes for each search makes a team of N agents cost
//! O(N²) boxes. Here each owner's boxes are inserted once into parry's
//! dynamic [`Bvh`] and replaced only when that owner's tube changes (compared
//! bit for bit); a query returns the boxes of every owner held, and callers
//! filter by owner. The tree is rebuilt from the live boxes whenever as many
//! boxes were inserted since the last build as it then held, which keeps its
//! quality at an amortised O(log) cost per box.
//!
//! Nothing here is trusted: the answers only guide a producer, whose tubes
//! the checker decides.

use parry3d_f64::bounding_volume::Aabb as PAabb;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};

use crate::tube::Tube;

/// One owner's entry: the tube its boxes were cut from, the key they were
/// cut under (radius, for instance), and their leaf slots.
struct Entry {
    tube: Tube,
    key: u64,
    leaves: Vec<u32>,
}

/// Boxes (`T`, each with its space-time AABB) by owner, in one dynamic BVH.
pub(super) struct TubeIndex<T> {
    /// Items by leaf slot (`None`: a free slot).
    items: Vec<Option<(T, PAabb)>>,
    free: Vec<u32>,
    bvh: Bvh,
    owners: Vec<Option<Entry>>,
    /// Live items when the tree was last built, and inserted since.
    built: usize,
    inserted: usize,
}

impl<T: Copy> TubeIndex<T> {
    pub(super) fn new() -> Self {
        TubeIndex {
            items: Vec::new(),
            free: Vec::new(),
            bvh: Bvh::new(),
            owners: Vec::new(),
            built: 0,
            inserted: 0,
        }
    }

    /// Whether `owner`'s boxes are those of `tube` under `key`.
    pub(super) fn holds(&self, owner: usize, tube: &Tube, key: u64) -> bool {
        match self.owners.get(owner) {
            Some(Some(e)) => e.key == key && same_tube(&e.tube, tube),
            _ => false,
        }
    }

    /// Number of `owner`'s boxes.
    pub(super) fn count(&self, owner: usize) -> usize {
        match self.owners.get(owner) {
            Some(Some(e)) => e.leaves.len(),
            _ => 0,
        }
    }

    /// Replaces `owner`'s boxes by `items`, cut from `tube` under `key`.
    pub(super) fn put(
        &mut self,
        owner: usize,
        tube: &Tube,
        key: u64,
        items: impl IntoIterator<Item = (T, PAabb)>,
    ) {
        if self.owners.len() <= owner {
            self.owners.resize_with(owner + 1, || None);
        }
        if let Some(old) = self.owners[owner].take() {
            for leaf in old.leaves {
                self.bvh.remove(leaf);
                self.items[leaf as usize] = None;
                self.free.push(leaf);
            }
        }
        let mut leaves = Vec::new();
        for (item, aabb) in items {
            let leaf = match self.free.pop() {
                Some(l) => l,
                None => {
                    self.items.push(None);
                    (self.items.len() - 1) as u32
                }
            };
            self.items[leaf as usize] = Some((item, aabb));
            self.bvh.insert(aabb, leaf);
            leaves.push(leaf);
        }
        self.inserted += leaves.len();
        self.owners[owner] = Some(Entry {
            tube: tube.clone(),
            key,
            leaves,
        });
        if self.inserted > self.built.max(64) {
            self.rebuild();
        }
    }

    /// Builds the tree afresh from the live items.
    fn rebuild(&mut self) {
        let live = self
            .items
            .iter()
            .enumerate()
            .filter_map(|(i, x)| x.as_ref().map(|(_, a)| (i, *a)));
        self.bvh = Bvh::from_iter(BvhBuildStrategy::Binned, live);
        self.built = self.items.len() - self.free.len();
        self.inserted = 0;
    }

    /// Calls `f` on every item whose AABB meets `q` (closed), and possibly
    /// on some that do not (callers test exactly).
    pub(super) fn for_each(&self, q: &PAabb, mut f: impl FnMut(&T)) {
        if self.bvh.is_empty() {
            return;
        }
        for leaf in self.bvh.intersect_aabb(q) {
            if let Some(Some((item, _))) = self.items.get(leaf as usize) {
                f(item);
            }
        }
    }
}

/// Bit-for-bit equality of two tubes' segments (times and coefficients).
fn same_tube(a: &Tube, b: &Tube) -> bool {
    let bits = |x: &[f64], y: &[f64]| {
        x.len() == y.len() && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())
    };
    a.segments().len() == b.segments().len()
        && a.segments().iter().zip(b.segments()).all(|(s, t)| {
            s.t0().to_bits() == t.t0().to_bits()
                && s.t1().to_bits() == t.t1().to_bits()
                && s.dim() == t.dim()
                && (0..s.dim()).all(|k| {
                    bits(s.lower_coeffs(k), t.lower_coeffs(k))
                        && bits(s.upper_coeffs(k), t.upper_coeffs(k))
                })
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::gen::SplitMix64;
    use crate::tube::Segment;
    use parry3d_f64::bounding_volume::BoundingVolume;
    use parry3d_f64::math::Vector;

    fn tube(x: f64) -> Tube {
        let seg = Segment::new(
            0.0,
            1.0,
            vec![vec![x], vec![0.0]],
            vec![vec![x + 1.0], vec![1.0]],
        )
        .unwrap();
        Tube::new("t", vec![seg]).unwrap()
    }

    fn aabb(lo: [f64; 3], hi: [f64; 3]) -> PAabb {
        PAabb::new(
            Vector::new(lo[0], lo[1], lo[2]),
            Vector::new(hi[0], hi[1], hi[2]),
        )
    }

    #[test]
    fn holds_compares_the_tube_bit_for_bit_and_the_key() {
        let mut ix: TubeIndex<u32> = TubeIndex::new();
        assert!(!ix.holds(3, &tube(0.0), 7));
        ix.put(3, &tube(0.0), 7, [(1, aabb([0.0; 3], [1.0; 3]))]);
        assert!(ix.holds(3, &tube(0.0), 7));
        assert!(!ix.holds(3, &tube(0.0), 8));
        assert!(!ix.holds(3, &tube(f64::MIN_POSITIVE), 7));
        assert!(!ix.holds(2, &tube(0.0), 7));
    }

    /// Random puts and replacements (through several rebuilds): every query
    /// returns exactly the live items whose boxes meet it, as a scan does.
    #[test]
    fn queries_after_puts_and_replacements_are_those_of_a_scan() {
        let mut rng = SplitMix64::new(42);
        let mut ix: TubeIndex<(usize, u32)> = TubeIndex::new();
        let mut live: Vec<Vec<((usize, u32), PAabb)>> = vec![Vec::new(); 40];
        let random_box = |rng: &mut SplitMix64| {
            let lo = [10.0 * rng.unit(), 10.0 * rng.unit(), 10.0 * rng.unit()];
            let hi = [lo[0] + rng.unit(), lo[1] + rng.unit(), lo[2] + rng.unit()];
            aabb(lo, hi)
        };
        for round in 0..400u32 {
            let owner = (rng.unit() * 40.0) as usize % 40;
            let n = (rng.unit() * 30.0) as usize;
            let items: Vec<((usize, u32), PAabb)> = (0..n)
                .map(|k| ((owner, round * 100 + k as u32), random_box(&mut rng)))
                .collect();
            ix.put(owner, &tube(round as f64), 0, items.clone());
            live[owner] = items;
            for _ in 0..5 {
                let q = random_box(&mut rng);
                let mut got = Vec::new();
                ix.for_each(&q, |x| got.push(*x));
                got.sort_unstable();
                let mut want: Vec<(usize, u32)> = live
                    .iter()
                    .flatten()
                    .filter(|(_, a)| a.intersects(&q))
                    .map(|(x, _)| *x)
                    .collect();
                want.sort_unstable();
                // The tree may report more; every one reported is live and
                // every live one that meets the query is reported.
                let mut exact = got.clone();
                exact.retain(|x| want.contains(x));
                assert_eq!(exact, want, "round {round}");
                for x in &got {
                    assert!(live[x.0].iter().any(|(y, _)| y == x), "stale {x:?}");
                }
            }
        }
    }
}
