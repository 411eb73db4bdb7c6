//! UNTRUSTED. Adaptive choice among a few alternatives (the adaptive large
//! neighbourhood search of MAPF-LNS, Li et al. 2021, after Ropke and
//! Pisinger): each alternative has a weight; one is drawn with probability
//! proportional to its weight, and after it ran its weight moves towards
//! the improvement it brought, `w ← (1 − γ)·w + γ·gain` (`γ` the reaction
//! factor). A floor keeps every alternative drawn now and then. Draws use
//! the caller's seeded generator, so the choice is deterministic.

use super::gen::SplitMix64;

/// The weights of the alternatives (see the module doc).
#[derive(Debug, Clone)]
pub struct Roulette {
    weights: Vec<f64>,
    reaction: f64,
    floor: f64,
}

impl Roulette {
    /// `count` alternatives of weight 1, reaction factor `reaction` in
    /// `(0, 1]`, no weight below `floor > 0`.
    pub fn new(count: usize, reaction: f64, floor: f64) -> Roulette {
        Roulette {
            weights: vec![1.0; count],
            reaction,
            floor,
        }
    }

    /// An alternative drawn with probability proportional to its weight.
    pub fn draw(&self, rng: &mut SplitMix64) -> usize {
        let total: f64 = self.weights.iter().sum();
        let mut x = rng.unit() * total;
        for (k, w) in self.weights.iter().enumerate() {
            if x < *w {
                return k;
            }
            x -= w;
        }
        self.weights.len() - 1
    }

    /// Alternative `k` ran and brought `gain ≥ 0`.
    pub fn reward(&mut self, k: usize, gain: f64) {
        let w = &mut self.weights[k];
        *w = ((1.0 - self.reaction) * *w + self.reaction * gain).max(self.floor);
    }

    /// The current weights.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rewarded_alternative_is_drawn_more_and_none_dies_out() {
        let mut r = Roulette::new(3, 0.1, 0.05);
        let mut rng = SplitMix64::new(7);
        for _ in 0..200 {
            let k = r.draw(&mut rng);
            r.reward(k, if k == 2 { 5.0 } else { 0.0 });
        }
        let w = r.weights();
        assert!(w[2] > 10.0 * w[0] && w[2] > 10.0 * w[1], "{w:?}");
        assert!(w.iter().all(|&x| x >= 0.05));
        let mut counts = [0usize; 3];
        for _ in 0..1000 {
            counts[r.draw(&mut rng)] += 1;
        }
        assert!(counts[2] > 900 && counts[0] + counts[1] > 0, "{counts:?}");
        // Deterministic: the same seed draws the same sequence.
        let (mut a, mut b) = (SplitMix64::new(3), SplitMix64::new(3));
        let seq = |g: &mut SplitMix64| (0..20).map(|_| r.draw(g)).collect::<Vec<_>>();
        assert_eq!(seq(&mut a), seq(&mut b));
    }
}
