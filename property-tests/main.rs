//! Property tests of the tube controller and the falsifier's machinery
//! (docs/design.md §3.4, §3.5). Failures are persisted to
//! `property-tests/regressions/*.txt` (committed; proptest replays them first).
//!
//! - invariance: random continuous tubes of positive width, random
//!   single-integrator gains, bounded random piecewise-constant disturbances,
//!   random initial states inside `R(0)`, continuous evaluation at the default
//!   (fine) step: the state never leaves the tube;
//! - the step choice: halving the step gives the same verdict and nearly the
//!   same margin;
//! - planted failures: an input bound below the wall speed with the push-out
//!   adversary always leaves;
//! - replay: a recorded disturbance trace reproduces the violation exactly
//!   (time, component, error) and the end state up to rounding;
//! - shards partition the cases.

use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;

use tubecert::control::sim::NoDisturbance;
use tubecert::control::{simulate, Plant, SimSettings, State, TubeController};
use tubecert::falsify::adversary::{
    CaseInput, Mode, Piece, ProgramDisturbance, Recording, TraceDisturbance,
};
use tubecert::falsify::Shard;
use tubecert::tube::{Segment, Tube};

fn config(file: &'static str, cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(file))),
        ..ProptestConfig::default()
    }
}

/// Fewer cases in unoptimised builds (the simulator is ~20× slower there).
const CASES: u32 = if cfg!(debug_assertions) { 8 } else { 256 };

/// A continuous tube: `dim` dimensions, 1–3 cubic segments of 0.5–2 s with
/// exactly shared join coefficients, centre steps of at most 0.5 per control
/// point, half widths in [0.1, 0.5] (so the width is at least 0.2).
fn tube_strategy() -> impl Strategy<Value = Tube> {
    (1usize..=3, 1usize..=3).prop_flat_map(|(dim, segs)| {
        (
            proptest::collection::vec(0.5f64..2.0, segs),
            proptest::collection::vec(
                proptest::collection::vec((-0.5f64..0.5, 0.1f64..0.5), 3 * segs + 1),
                dim,
            ),
        )
            .prop_map(move |(lens, dims)| {
                let mut segments = Vec::new();
                let mut t0 = 0.0;
                for (i, len) in lens.iter().enumerate() {
                    let t1 = t0 + len;
                    let mut lower = Vec::new();
                    let mut upper = Vec::new();
                    for pts in &dims {
                        // Control points 3i ..= 3i+3 of a running sum: the
                        // join point is the same f64 in both segments.
                        let mut c = 0.0;
                        let mut cs = Vec::new();
                        for (j, (d, _)) in pts.iter().enumerate() {
                            c += if j == 0 { 0.0 } else { *d };
                            cs.push(c);
                        }
                        let lo: Vec<f64> = (3 * i..=3 * i + 3).map(|j| cs[j] - pts[j].1).collect();
                        let hi: Vec<f64> = (3 * i..=3 * i + 3).map(|j| cs[j] + pts[j].1).collect();
                        lower.push(lo);
                        upper.push(hi);
                    }
                    segments.push(Segment::new(t0, t1, lower, upper).expect("finite, t0 < t1"));
                    t0 = t1;
                }
                Tube::new("p", segments).expect("contiguous by construction")
            })
    })
}

fn disturbance_program(n: usize) -> impl Strategy<Value = Vec<Piece>> {
    proptest::collection::vec(
        (0.01f64..1.0, proptest::collection::vec(-1.0f64..=1.0, n)).prop_map(|(duration, f)| {
            Piece {
                duration,
                mode: Mode::Constant(f),
            }
        }),
        1..8,
    )
}

fn setup() -> impl Strategy<Value = (Tube, Vec<f64>, Vec<f64>, Vec<Piece>, f64)> {
    tube_strategy().prop_flat_map(|tube| {
        let d = tube.dim();
        (
            Just(tube),
            proptest::collection::vec(0.3f64..2.0, d),
            proptest::collection::vec(-0.999f64..0.999, d),
            disturbance_program(d),
            0.0f64..0.5,
        )
    })
}

fn plant(gains: &[f64]) -> Plant {
    let mut g = State::zeros();
    for (k, x) in gains.iter().enumerate() {
        g[k] = *x;
    }
    Plant::SingleIntegrator { gains: g }
}

proptest! {
    #![proptest_config(config("property-tests/regressions/invariance.txt", CASES))]

    #[test]
    fn the_state_never_leaves_a_continuous_tube((tube, gains, e0, prog, wbar) in setup(), kappa in 0.2f64..3.0) {
        let c = TubeController::new(&tube, kappa, None);
        let p = plant(&gains);
        let s = SimSettings::choose(&c, &p, None, None);
        let mut d = ProgramDisturbance::new(&prog, wbar, tube.dim());
        let r = simulate(&c, &p, c.state_from_errors(0.0, &e0), &mut d, &s);
        prop_assert_eq!(r.violation, None);
        prop_assert!(!r.stalled);
        prop_assert_eq!(r.t_end, tube.horizon());
        prop_assert!(r.margin() > 0.0);
    }

    #[test]
    fn halving_the_step_keeps_the_verdict_and_the_margin((tube, gains, e0, prog, wbar) in setup()) {
        let c = TubeController::new(&tube, 1.0, None);
        let p = plant(&gains);
        let s = SimSettings::choose(&c, &p, None, None);
        let half = SimSettings { step: 0.5 * s.step, stiffness: 0.5 * s.stiffness, ..s };
        let x0 = c.state_from_errors(0.0, &e0);
        let a = simulate(&c, &p, x0, &mut ProgramDisturbance::new(&prog, wbar, tube.dim()), &s);
        let b = simulate(&c, &p, x0, &mut ProgramDisturbance::new(&prog, wbar, tube.dim()), &half);
        prop_assert_eq!(a.violation.is_some(), b.violation.is_some());
        // The state (integration error) agrees to a small fraction of the
        // tube's width; the margin is a maximum over substep ends, so a
        // coarser grid may sample a sharp peak of |e| a little lower (fast
        // walls move |e| by ~0.1 per step).
        let (lo, hi) = tube.eval(tube.horizon());
        for k in 0..tube.dim() {
            let tol = 1e-3 * (hi[k] - lo[k]);
            prop_assert!((a.state[k] - b.state[k]).abs() < tol, "state {} vs {}", a.state[k], b.state[k]);
        }
        prop_assert!((a.margin() - b.margin()).abs() < 2e-2, "{} vs {}", a.margin(), b.margin());
    }
}

proptest! {
    #![proptest_config(config("property-tests/regressions/planted.txt", CASES))]

    #[test]
    fn an_input_bound_below_the_wall_speed_is_always_left(
        speed in 0.5f64..2.0, width in 0.2f64..1.0, e0 in -0.9f64..0.9, frac in 0.1f64..0.5,
    ) {
        // A 1-D band moving at `speed` for 4 s; the input may only reach
        // `frac · speed`, and push-out adds to the lag. The lag grows at
        // least (1 − frac)·speed ≥ 0.25 m/s, so within 4 s it exceeds the
        // largest width (1 m): the state must leave, from any start. (With
        // frac up to 0.9 the lag could stay below the width — a regression
        // found `speed = 0.5, width = 0.88, frac = 0.9` staying inside.)
        let seg = Segment::new(0.0, 4.0, vec![vec![0.0, 4.0 * speed]], vec![vec![width, width + 4.0 * speed]]).unwrap();
        let tube = Tube::new("w", vec![seg]).unwrap();
        let c = TubeController::new(&tube, 1.0, None);
        let p = plant(&[1.0]);
        let s = SimSettings::choose(&c, &p, None, Some(frac * speed));
        let prog = [Piece { duration: 4.0, mode: Mode::PushOut }];
        let r = simulate(&c, &p, c.state_from_errors(0.0, &[e0]), &mut ProgramDisturbance::new(&prog, 0.05, 1), &s);
        let v = r.violation.expect("must leave");
        prop_assert!(v.e <= -1.0);
        // Without the bound (and without disturbance) it stays.
        let ok = simulate(&c, &p, c.state_from_errors(0.0, &[e0]), &mut NoDisturbance, &SimSettings { input_bound: None, ..s });
        prop_assert_eq!(ok.violation, None);
    }

    #[test]
    fn a_recorded_trace_replays_the_same_violation((tube, gains, e0, _prog, wbar) in setup(), push in any::<bool>(), period in 0.01f64..0.3) {
        let n = tube.dim();
        let c = TubeController::new(&tube, 1.0, None);
        // Feedback and chatter pieces exercise the recorder's switch points.
        let prog = vec![
            Piece { duration: 0.3, mode: if push { Mode::PushOut } else { Mode::Constant(vec![1.0; n]) } },
            Piece { duration: 0.5, mode: Mode::Chatter { signs: vec![1.0; n], period } },
            Piece { duration: 1.0, mode: Mode::PushOut },
        ];
        let input = CaseInput { e0, gains, program: prog.clone() };
        let p = plant(&input.gains);
        for s in [SimSettings::choose(&c, &p, None, None), SimSettings::choose(&c, &p, Some(0.05), Some(0.5))] {
            let x0 = c.state_from_errors(0.0, &input.e0);
            let mut rec = Recording::new(ProgramDisturbance::new(&prog, wbar, n), n);
            let a = simulate(&c, &p, x0, &mut rec, &s);
            let b = simulate(&c, &p, x0, &mut TraceDisturbance::new(rec.finish()), &s);
            // The same violation (component and time exactly), and the same
            // end state and errors up to rounding. (Where the original halved
            // a substep and the trace then marks a switch, the replay's grid
            // can differ by an ulp, so the states differ by rounding and so
            // do the normalised errors computed from them; substep counts may
            // differ slightly.)
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * (1.0 + x.abs());
            match (a.violation, b.violation) {
                (Some(va), Some(vb)) => {
                    prop_assert_eq!((va.t, va.dim), (vb.t, vb.dim));
                    prop_assert!(close(va.e, vb.e), "{} vs {}", va.e, vb.e);
                }
                (va, vb) => prop_assert_eq!(va, vb),
            }
            prop_assert_eq!(a.t_end, b.t_end);
            for k in 0..n {
                prop_assert!(close(a.state[k], b.state[k]));
            }
            prop_assert_eq!(a.t_max_abs_e, b.t_max_abs_e);
            prop_assert!(close(a.max_abs_e, b.max_abs_e), "{} vs {}", a.max_abs_e, b.max_abs_e);
        }
    }

    #[test]
    fn shards_partition_the_cases(count in 1u32..16, cases in 0u64..200) {
        for i in 0..cases {
            let owners = (1..=count).filter(|&s| Shard { index: s, count }.contains(i)).count();
            prop_assert_eq!(owners, 1);
        }
    }
}
