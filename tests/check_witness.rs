//! The witness checker accepts every witness the checker produces (also after
//! a JSON round trip) and rejects mutated ones: slabs removed, bounds shifted,
//! tiling broken, sides flipped, dimensions out of range, hyperplanes negated,
//! a broad-phase claim on a non-pair, and forged witnesses for refuted
//! obligations.

mod common;

use common::*;
use proptest::prelude::*;
use tubecert::check::{self, Problem, Sep, Settings, Side, SlabProof, Verdict, Witness};

/// Random tube: `segs` segments with random breakpoints, degrees 0..=5, exact
/// C⁰ joins, `γ_U − γ_L ≥ 0.05` coefficientwise.
fn random_tube(name: &str, dim: usize, h: f64, seed: &[f64], centre: &[f64]) -> tubecert::Tube {
    let mut it = seed.iter().copied().cycle();
    let mut next = move || it.next().expect("cycle");
    let nseg = 1 + (next() * 3.0) as usize;
    let mut cuts: Vec<f64> = (0..nseg - 1).map(|_| (0.05 + 0.9 * next()) * h).collect();
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut edges = vec![0.0];
    edges.extend(cuts);
    edges.push(h);
    let mut last_lo: Vec<f64> = centre.iter().map(|c| c + 2.0 * next() - 1.0).collect();
    let mut last_w: Vec<f64> = (0..dim).map(|_| 0.05 + next()).collect();
    let mut segs = Vec::new();
    for w in edges.windows(2) {
        let mut lower = Vec::new();
        let mut upper = Vec::new();
        for k in 0..dim {
            let deg = (next() * 5.99) as usize;
            let mut lo = vec![last_lo[k]];
            let mut wi = vec![last_w[k]];
            for _ in 0..deg {
                lo.push(centre[k] + 4.0 * next() - 2.0);
                wi.push(0.05 + next());
            }
            last_lo[k] = *lo.last().unwrap();
            last_w[k] = *wi.last().unwrap();
            upper.push(lo.iter().zip(&wi).map(|(a, b)| a + b).collect::<Vec<_>>());
            // the join value of the upper bound must also be exact: recompute it the same way
            lower.push(lo);
        }
        segs.push(seg(w[0], w[1], lower, upper));
    }
    // exact joins for the upper bounds: a + b is deterministic, so equal (lo, w) give equal sums
    tube(name, segs)
}

fn obstacles(dim: usize, c: &[f64]) -> String {
    let pt = |d: &[f64]| {
        format!(
            "[{}]",
            (0..dim)
                .map(|k| format!("{:?}", c[k] + d[k % d.len()]))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    format!(
        "[[obstacles]]\nname = \"box\"\nbox = {{ lo = {}, hi = {} }}\n\
         [[obstacles]]\nname = \"ball\"\nball = {{ center = {}, radius = 0.7 }}\n\
         [[obstacles]]\nname = \"hull\"\nconvex = {{ points = [{}, {}, {}, {}] }}\n",
        pt(&[1.5]),
        pt(&[2.5]),
        pt(&[-2.0, 1.5]),
        pt(&[-1.0, -3.0]),
        pt(&[0.5, -3.0]),
        pt(&[-1.0, -1.8]),
        pt(&[-0.2, -2.5, 0.3]),
    )
}

fn mutations(w: &Witness) -> Vec<(String, Witness)> {
    let mut out = Vec::new();
    let Witness::Slabs { slabs } = w else {
        return out;
    };
    let mk = |s: Vec<SlabProof>| Witness::Slabs { slabs: s };
    out.push(("no slabs".into(), mk(vec![])));
    let n = slabs.len();
    if n > 1 {
        for i in [0, n / 2, n - 1] {
            let mut s = slabs.clone();
            s.remove(i);
            out.push((format!("slab {i} removed"), mk(s)));
        }
        let mut s = slabs.clone();
        s.swap(0, 1);
        out.push(("slabs out of order".into(), mk(s)));
    }
    for i in [0, n / 2, n - 1] {
        let mut s = slabs.clone();
        let t = s[i].t;
        let width = (t[1] - t[0]).max(1e-12);
        s[i].t[1] = t[1] - 0.25 * width - f64::EPSILON;
        out.push((format!("slab {i} end shifted (gap)"), mk(s)));
        let mut s = slabs.clone();
        s[i].t[0] = t[0] - 0.25 * width - 1e-9;
        out.push((format!("slab {i} start shifted (overlap)"), mk(s)));
        match &slabs[i].sep {
            Some(Sep::Axis { dim, side }) => {
                let mut s = slabs.clone();
                let flipped = if *side == Side::Below {
                    Side::Above
                } else {
                    Side::Below
                };
                s[i].sep = Some(Sep::Axis {
                    dim: *dim,
                    side: flipped,
                });
                out.push((format!("slab {i} side flipped"), mk(s)));
                let mut s = slabs.clone();
                s[i].sep = Some(Sep::Axis {
                    dim: 7,
                    side: *side,
                });
                out.push((format!("slab {i} dimension out of range"), mk(s)));
                let mut s = slabs.clone();
                s[i].sep = None;
                out.push((format!("slab {i} separation dropped"), mk(s)));
            }
            Some(Sep::Plane { normal }) => {
                let mut s = slabs.clone();
                s[i].sep = Some(Sep::Plane {
                    normal: normal.iter().map(|x| -x).collect(),
                });
                out.push((format!("slab {i} hyperplane negated"), mk(s)));
                let mut s = slabs.clone();
                s[i].sep = Some(Sep::Axis {
                    dim: 0,
                    side: Side::Below,
                });
                out.push((format!("slab {i} plane replaced by axis"), mk(s)));
            }
            Some(Sep::Euclidean {}) => {
                // recorded only where no axis separates, so none does now
                for (dim, side) in [(0, Side::Below), (1, Side::Above)] {
                    let mut s = slabs.clone();
                    s[i].sep = Some(Sep::Axis { dim, side });
                    out.push((format!("slab {i} euclidean replaced by an axis"), mk(s)));
                }
                let mut s = slabs.clone();
                s[i].sep = None;
                out.push((format!("slab {i} separation dropped"), mk(s)));
            }
            None => {
                let mut s = slabs.clone();
                s[i].sep = Some(Sep::Axis {
                    dim: 0,
                    side: Side::Below,
                });
                out.push((format!("slab {i} spurious separation"), mk(s)));
            }
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    #[test]
    fn witness_checker_accepts_produced_and_rejects_mutated(
        dim in 2usize..=3,
        h in 5.0..200.0f64,
        seeds in prop::collection::vec(prop::collection::vec(0.0..1.0f64, 40), 3),
        spread in 1.0..6.0f64,
    ) {
        let centre = vec![0.0; dim];
        let s = scenario(3, dim, h, 0.05, 0.02, &obstacles(dim, &centre));
        let tubes: Vec<_> = seeds.iter().enumerate().map(|(i, sd)| {
            let c: Vec<f64> = (0..dim).map(|k| spread * (sd[k] - 0.5) * 2.0).collect();
            random_tube(&format!("a{i}"), dim, h, sd, &c)
        }).collect();
        let p = plan(&s, tubes);
        let report = check::check(&s, &p, &Settings::default()).unwrap();
        let pr = Problem::new(&s, &p).unwrap();
        for r in &report.results {
            let ob = &r.obligation;
            if std::env::var("WITNESS_STATS").is_ok() {
                let plane = matches!(&r.verdict, Verdict::Certified(Witness::Slabs { slabs }) if slabs.iter().any(|s| matches!(s.sep, Some(Sep::Plane { .. }))));
                eprintln!("STAT {} {} {} slabs={} {:?}", ob.id.split('/').next().unwrap(), r.verdict.name(), plane, r.slabs, if r.slabs > 1000 { format!("{:?}", r.verdict) } else { String::new() });
            }
            match &r.verdict {
                Verdict::Certified(w) => {
                    prop_assert!(check::verify_witness(&pr, ob, w).is_ok(), "{}: own witness rejected", ob.id);
                    let json = serde_json::to_string(w).unwrap();
                    let back: Witness = serde_json::from_str(&json).unwrap();
                    prop_assert!(check::verify_witness(&pr, ob, &back).is_ok());
                    for (what, m) in mutations(w) {
                        prop_assert!(check::verify_witness(&pr, ob, &m).is_err(), "{}: mutation accepted: {what}", ob.id);
                    }
                    if !ob.id.starts_with("pair/") {
                        prop_assert!(check::verify_witness(&pr, ob, &Witness::BroadPhase).is_err());
                    }
                }
                Verdict::Refuted(ce) => {
                    // no forged witness may certify a refuted obligation: one slab
                    // per merged breakpoint interval, every dimension and side
                    let [w0, w1] = ob.window;
                    for dim_k in 0..dim {
                        for side in [Side::Below, Side::Above] {
                            let forged = Witness::Slabs { slabs: vec![SlabProof { t: [w0, w1], sep: Some(Sep::Axis { dim: dim_k, side }) }] };
                            prop_assert!(check::verify_witness(&pr, ob, &forged).is_err(), "{} refuted at {} but forged witness accepted", ob.id, ce.time);
                        }
                    }
                    let forged = Witness::Slabs { slabs: vec![SlabProof { t: [w0, w1], sep: None }] };
                    prop_assert!(check::verify_witness(&pr, ob, &forged).is_err());
                    prop_assert!(check::verify_witness(&pr, ob, &Witness::BroadPhase).is_err());
                }
                Verdict::Inconclusive(_) => {}
            }
        }
    }
}

/// A plan of long still segments over a long horizon: `check` lengthens its
/// sweep's pieces to fit the piece limit and certifies; a witness that
/// claims the default 2 s pieces (2^9 per 1,000 s segment, above the limit)
/// is refused by `verify_sweep` with the counts named, before any piece is
/// built.
#[test]
fn a_sweep_witness_beyond_the_piece_limit_is_refused() {
    let h = 2_000_000.0;
    let s = scenario(2, 2, h, 0.05, 0.02, "");
    let segments = |x: f64| {
        (0..2_000)
            .map(|k| {
                let t0 = 1000.0 * k as f64;
                still(t0, t0 + 1000.0, &[x, 0.0], &[x + 0.5, 0.5])
            })
            .collect::<Vec<_>>()
    };
    let p = plan(
        &s,
        vec![tube("a0", segments(0.0)), tube("a1", segments(5.0))],
    );
    let report = check::check(&s, &p, &Settings::default()).unwrap();
    let broad = report
        .results
        .iter()
        .find(|r| r.obligation.id == check::bulk::ID)
        .expect("pairs/broad");
    let Verdict::Certified(
        w @ Witness::Sweep {
            max_piece, pieces, ..
        },
    ) = &broad.verdict
    else {
        panic!("pairs/broad not certified by a sweep: {:?}", broad.verdict)
    };
    assert_eq!((*max_piece, *pieces), (32.0, 4_000 * 32));
    let pr = Problem::new(&s, &p).unwrap();
    assert!(check::verify_sweep(&pr, w).is_ok());
    let fine = Witness::Sweep {
        max_piece: check::bulk::DEFAULT_MAX_PIECE,
        pieces: 4_000 << 9,
        candidates: 0,
        pairs: 1,
    };
    let err = check::verify_sweep(&pr, &fine).unwrap_err();
    assert!(
        err.contains("2048000 pieces, above the sweep's limit of 128000"),
        "{err}"
    );
}
