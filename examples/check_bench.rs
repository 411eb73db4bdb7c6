//! Benchmark of `check` (docs/design.md §9): random plans with N agents in 3-D,
//! horizon 100 s, ten degree-5 segments per tube, for N = 10, 100, 1000, plus
//! planted pairs whose tubes overlap for about 0.27 ms between two
//! millisecond grid points.
//!
//! Prints, per N: check time, obligations, pairs left by the broad phase,
//! slabs examined, pair verdicts, planted collisions found; witness
//! re-verification time; and a baseline dense sampling checker at 1 ms steps
//! (benchmark code only, never a checking mode) with the ratio and the
//! planted collisions it missed. For N = 1000 the sampler runs on the first
//! 10 s of the horizon and its time is extrapolated ×10 (said in the output);
//! the planted pairs are always sampled over the whole horizon.
//!
//! Run: `cargo run --release --example check_bench [N...]` (set
//! `CHECK_BENCH_NO_SAMPLER=1` to skip the baseline).

use std::time::Instant;

use tubecert::check::{self, Problem, Settings, Verdict};
use tubecert::scenario::{self, Syntax};
use tubecert::tube::{Segment, Tube};
use tubecert::Plan;

const H: f64 = 100.0;
const SEGS: usize = 10;
const HW: f64 = 0.15;
const PLANTED: usize = 5;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        // splitmix64
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.next() - 1.0)
    }
}

fn pt(p: &[f64]) -> String {
    format!(
        "[{}]",
        p.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// Degree-5 coefficients of the linear function from `a` to `b` (exact
/// joins: the ends are `a` and `b` themselves).
fn linear5(a: f64, b: f64) -> Vec<f64> {
    (0..=5)
        .map(|j| {
            if j == 0 {
                a
            } else if j == 5 {
                b
            } else {
                a + (b - a) * j as f64 / 5.0
            }
        })
        .collect()
}

struct Bench {
    scenario: tubecert::Scenario,
    plan: Plan,
    planted: Vec<(String, String)>,
}

fn build(n: usize, seed: u64) -> Bench {
    let mut rng = Rng(seed);
    let side = (n as f64).cbrt().ceil() as usize;
    let cell = 5.0;
    let l = side as f64 * cell;
    let cells: Vec<[f64; 3]> = (0..side * side * side)
        .map(|i| {
            let (x, y, z) = (i % side, (i / side) % side, i / (side * side));
            [
                (x as f64 + 0.5) * cell,
                (y as f64 + 0.5) * cell,
                (z as f64 + 0.5) * cell,
            ]
        })
        .collect();
    let mut perm: Vec<usize> = (0..cells.len()).collect();
    for i in (1..perm.len()).rev() {
        let j = (rng.next() * (i + 1) as f64) as usize % (i + 1);
        perm.swap(i, j);
    }
    let mut toml = format!(
        "format = \"tubecert-scenario/v1\"\nname = \"bench-{n}\"\ndimension = 3\nhorizon = {H:?}\n\
         [arena]\nlo = [-5.0, -5.0, -5.0]\nhi = [{}, {}, {}]\n[defaults]\ndeadline = {H:?}\nradius = 0.0\n\
         disturbance = 0.01\nmin_width = 0.1\nmax_width = 1.0\ndynamics = {{ model = \"single_integrator\" }}\n\
         controller = {{ gain = 1.0 }}\n",
        l.max(45.0) + 5.0,
        l + 5.0,
        l + 20.0
    );
    let mut tubes = Vec::new();
    for i in 0..n {
        let s = cells[i];
        // targets on the same grid, shifted by half a cell so they never meet starts
        let g = cells[perm[i]].map(|x| x + 0.5 * cell);
        let g = [g[0].min(l), g[1].min(l), g[2].min(l)];
        let lo = |c: [f64; 3]| c.map(|x| x - 2.0 * HW);
        let hi = |c: [f64; 3]| c.map(|x| x + 2.0 * HW);
        toml.push_str(&format!(
            "[[agents]]\nname = \"r{i}\"\nstart = {{ lo = {}, hi = {} }}\ntarget = {{ lo = {}, hi = {} }}\n",
            pt(&lo(s)),
            pt(&hi(s)),
            pt(&lo(g)),
            pt(&hi(g))
        ));
        let mut way: Vec<[f64; 3]> = (0..=SEGS)
            .map(|k| {
                let f = k as f64 / SEGS as f64;
                let mut w = [0.0; 3];
                for d in 0..3 {
                    w[d] = s[d]
                        + (g[d] - s[d]) * f
                        + if k == 0 || k == SEGS {
                            0.0
                        } else {
                            rng.sym(2.0)
                        };
                }
                w
            })
            .collect();
        way[0] = s;
        way[SEGS] = g;
        let mut segs = Vec::new();
        for k in 0..SEGS {
            let (mut lower, mut upper) = (Vec::new(), Vec::new());
            for (&a, &b) in way[k].iter().zip(&way[k + 1]) {
                let mut c = linear5(a, b);
                for cj in c.iter_mut().take(5).skip(1) {
                    *cj += rng.sym(0.5);
                }
                lower.push(c.iter().map(|x| x - HW).collect::<Vec<_>>());
                upper.push(c.iter().map(|x| x + HW).collect::<Vec<_>>());
            }
            let t0 = H * k as f64 / SEGS as f64;
            let t1 = H * (k + 1) as f64 / SEGS as f64;
            segs.push(Segment::new(t0, t1, lower, upper).expect("finite"));
        }
        tubes.push(Tube::new(format!("r{i}"), segs).expect("contiguous"));
    }
    // planted pairs above the random region: q's upper y-bound climbs 1e-5 m
    // above p's lower y-bound at t_j = k + 0.0005 s and falls back
    let mut planted = Vec::new();
    for j in 0..PLANTED {
        let x = 5.0 + 8.0 * j as f64;
        let z = l + 10.0;
        let tj = 17.0005 + 13.0 * j as f64;
        let (p, q) = (format!("p{j}"), format!("q{j}"));
        let pbox = ([x - HW, 5.0 - HW, z - HW], [x + HW, 5.0 + HW, z + HW]);
        let peak = 5.0 - HW + 1e-5;
        let qlo_y = 2.0 - HW;
        let qc = [x, 2.0, z];
        for (name, c) in [(&p, [x, 5.0, z]), (&q, qc)] {
            let lo = c.map(|v| v - 2.0 * HW);
            let hi = c.map(|v| v + 2.0 * HW);
            toml.push_str(&format!(
                "[[agents]]\nname = \"{name}\"\nstart = {{ lo = {}, hi = {} }}\ntarget = {{ lo = {}, hi = {} }}\n",
                pt(&lo),
                pt(&hi),
                pt(&lo),
                pt(&hi)
            ));
        }
        let still = |b: &([f64; 3], [f64; 3])| {
            Segment::new(
                0.0,
                H,
                b.0.iter().map(|&v| vec![v]).collect(),
                b.1.iter().map(|&v| vec![v]).collect(),
            )
            .expect("finite")
        };
        tubes.push(Tube::new(p.clone(), vec![still(&pbox)]).expect("tube"));
        let q_up = |a: f64, b: f64| vec![vec![x + HW], linear5(a, b), vec![z + HW]];
        let q_lo = |a: f64, b: f64| vec![vec![x - HW], linear5(a, b), vec![z - HW]];
        let w = 2.0 * HW;
        let up =
            Segment::new(0.0, tj, q_lo(qlo_y, peak - w), q_up(qlo_y + w, peak)).expect("finite");
        let down =
            Segment::new(tj, H, q_lo(peak - w, qlo_y), q_up(peak, qlo_y + w)).expect("finite");
        tubes.push(Tube::new(q.clone(), vec![up, down]).expect("tube"));
        planted.push((p, q));
    }
    let scenario =
        scenario::from_str(&toml, Syntax::Toml).unwrap_or_else(|e| panic!("{:?}", e.issues()));
    let plan = Plan::new(scenario.name.clone(), None, tubes, None).expect("plan");
    Bench {
        scenario,
        plan,
        planted,
    }
}

/// Dense sampling baseline at step `dt` over `[0, t_end]`: per instant, every
/// box evaluated in f64, then sweep-and-prune on x. Returns colliding pairs.
fn sample(tubes: &[&Tube], dt: f64, t_end: f64) -> Vec<(usize, usize)> {
    let n = tubes.len();
    let mut lo = vec![[0.0f64; 3]; n];
    let mut hi = vec![[0.0f64; 3]; n];
    let mut l = [0.0; 3];
    let mut h = [0.0; 3];
    let mut order: Vec<usize> = (0..n).collect();
    let mut hits = Vec::new();
    let steps = (t_end / dt).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * dt;
        for (i, tb) in tubes.iter().enumerate() {
            tb.eval_into(t, &mut l, &mut h);
            lo[i] = l;
            hi[i] = h;
        }
        order.sort_unstable_by(|&a, &b| lo[a][0].total_cmp(&lo[b][0]));
        for (ai, &a) in order.iter().enumerate() {
            for &b in &order[ai + 1..] {
                if lo[b][0] > hi[a][0] {
                    break;
                }
                if (1..3).all(|d| lo[a][d] <= hi[b][d] && lo[b][d] <= hi[a][d]) {
                    hits.push((a.min(b), a.max(b)));
                }
            }
        }
    }
    hits.sort_unstable();
    hits.dedup();
    hits
}

fn main() {
    let ns: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let ns = if ns.is_empty() {
        vec![10, 100, 1000]
    } else {
        ns
    };
    println!(
        "check benchmark: 3-D, horizon {H} s, {SEGS} degree-5 segments per tube, {PLANTED} planted pairs overlapping ~0.27 ms; rayon threads: {}",
        rayon::current_num_threads()
    );
    let settings = Settings::default();
    for n in ns {
        let b = build(n, 42 + n as u64);
        let agents = b.scenario.agents.len();
        let t = Instant::now();
        let report = check::check(&b.scenario, &b.plan, &settings).expect("plan matches");
        let check_s = t.elapsed().as_secs_f64();
        let (mut cert, mut refu, mut inc) = (0, 0, 0);
        for r in report
            .results
            .iter()
            .filter(|r| r.obligation.id.starts_with("pair/"))
        {
            match r.verdict {
                Verdict::Certified(_) => cert += 1,
                Verdict::Refuted(_) => refu += 1,
                Verdict::Inconclusive(_) => inc += 1,
            }
        }
        let found = b
            .planted
            .iter()
            .filter(|(p, q)| {
                let id = format!("pair/{p}/{q}");
                report
                    .results
                    .iter()
                    .any(|r| r.obligation.id == id && matches!(r.verdict, Verdict::Refuted(_)))
            })
            .count();
        let pr = Problem::new(&b.scenario, &b.plan).expect("plan matches");
        let t = Instant::now();
        let mut bad = 0;
        for r in &report.results {
            if let Verdict::Certified(w) = &r.verdict {
                if check::verify_witness(&pr, &r.obligation, w).is_err() {
                    bad += 1;
                }
            }
        }
        let verify_s = t.elapsed().as_secs_f64();
        println!(
            "N = {n} (+{} planted agents): check {check_s:.3} s; {} obligations; {} pairs, {} left by the broad phase; {} slabs examined; pairs certified {cert}, refuted {refu}, inconclusive {inc}; planted collisions found {found}/{PLANTED}; witness re-check {verify_s:.3} s ({bad} rejected)",
            2 * PLANTED,
            report.results.len(),
            report.stats.pairs,
            report.stats.narrow_pairs,
            report.stats.slabs,
        );
        if std::env::var_os("CHECK_BENCH_NO_SAMPLER").is_some() {
            continue;
        }
        let tubes: Vec<&Tube> = b
            .scenario
            .agents
            .iter()
            .map(|a| b.plan.tube(&a.name).expect("tube"))
            .collect();
        let (t_end, factor) = if agents > 500 {
            (10.0, H / 10.0)
        } else {
            (H, 1.0)
        };
        let t = Instant::now();
        let hits = sample(&tubes, 1e-3, t_end);
        let sample_s = t.elapsed().as_secs_f64() * factor;
        let mut missed = 0;
        for (p, q) in &b.planted {
            let pt = b.plan.tube(p).expect("tube");
            let qt = b.plan.tube(q).expect("tube");
            if sample(&[pt, qt], 1e-3, H).is_empty() {
                missed += 1;
            }
        }
        println!(
            "        1 ms sampler: {sample_s:.3} s{}; {} colliding pairs seen{}; check is {:.1}x faster; planted collisions missed by the sampler: {missed}/{PLANTED}",
            if factor > 1.0 { format!(" (extrapolated x{factor} from the first {t_end} s)") } else { String::new() },
            hits.len(),
            if factor > 1.0 { " in that window" } else { "" },
            sample_s / check_s,
        );
    }
}
