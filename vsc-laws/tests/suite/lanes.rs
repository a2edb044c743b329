//! The reaching laws over any scalar: laws of four runs in lanes give, lane
//! by lane, bit for bit the rate (and the super-twisting memory) of each
//! run's own law, on both sides of every switch and at its edges; in `f32`
//! each rate is within a few roundings of the `f64` one.

use vsc_core::reaching::ReachingLaw;
use vsc_core::scalar::{Lanes, Real};
use vsc_laws::reaching::{
    ConstantProportional, Exponential, PowerRate, Saturation, Sign, Smooth, SuperTwisting, Twisting,
};

/// Values of sigma on both sides of every switch and layer edge used here.
const SIGMAS: [f64; 16] = [
    0.0,
    -0.0,
    1e-3,
    -1e-3,
    1.0000001e-3,
    -0.9999e-3,
    0.5,
    -0.5,
    7.0,
    -7.0,
    1e-300,
    -1e-300,
    1e300,
    -1e300,
    f64::NAN,
    f64::INFINITY,
];

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || a.is_nan() && b.is_nan()
}

/// Checks `lanes` (the laws `each` packed by `pack`) against each law, at
/// every combination of sigmas across the lanes.
fn check<L: ReachingLaw<f64>, P: ReachingLaw<Lanes<4>>>(name: &str, each: [L; 4], packed: P) {
    for k in 0..SIGMAS.len() {
        let s = Lanes::<4>::from_lanes(|l| SIGMAS[(k + 5 * l) % SIGMAS.len()]);
        let got = packed.rate(s);
        for (l, law) in each.iter().enumerate() {
            let want = law.rate(s.0[l]);
            assert!(
                same(got.0[l], want),
                "{name} lane {l} at {:?}: {:?} vs {:?}",
                s.0[l],
                got.0[l],
                want
            );
        }
    }
}

fn lanes(v: [f64; 4]) -> Lanes<4> {
    Lanes(v)
}

#[test]
fn every_law_in_lanes_is_each_runs_law() {
    let rho = [0.1, 1.0, 0.01, 5.0];
    let eps = [1e-3, 0.5, 1e-2, 2.0];
    check("sign", rho.map(|rho| Sign { rho }), Sign { rho: lanes(rho) });
    check(
        "saturation",
        std::array::from_fn(|i| Saturation {
            rho: rho[i],
            eps: eps[i],
        }),
        Saturation {
            rho: lanes(rho),
            eps: lanes(eps),
        },
    );
    check(
        "smooth",
        std::array::from_fn(|i| Smooth {
            rho: rho[i],
            eps: eps[i],
        }),
        Smooth {
            rho: lanes(rho),
            eps: lanes(eps),
        },
    );
    check(
        "constant proportional",
        std::array::from_fn(|i| ConstantProportional {
            rho: rho[i],
            k: eps[i],
        }),
        ConstantProportional {
            rho: lanes(rho),
            k: lanes(eps),
        },
    );
    let (d0, a, p) = ([0.1, 0.5, 0.9, 0.2], [2.0, 1.0, 5.0, 0.5], [1.0, 2.0, 0.5, 1.5]);
    check(
        "exponential",
        std::array::from_fn(|i| Exponential {
            k: rho[i],
            d0: d0[i],
            a: a[i],
            p: p[i],
        }),
        Exponential {
            k: lanes(rho),
            d0: lanes(d0),
            a: lanes(a),
            p: lanes(p),
        },
    );
    let alpha = [0.5, 0.2, 0.9, 0.7];
    check(
        "power rate",
        std::array::from_fn(|i| PowerRate {
            k: rho[i],
            alpha: alpha[i],
        }),
        PowerRate {
            k: lanes(rho),
            alpha: lanes(alpha),
        },
    );
}

#[test]
fn super_twisting_memory_in_lanes_follows_each_run() {
    let (k1, k2) = ([1.5, 0.3, 2.0, 1.0], [1.1, 0.2, 3.0, 0.5]);
    let mut each: [SuperTwisting; 4] = std::array::from_fn(|i| SuperTwisting::new(k1[i], k2[i]));
    let mut packed = SuperTwisting {
        k1: lanes(k1),
        k2: lanes(k2),
        v: Lanes([0.0; 4]),
    };
    // A sigma that changes sign at a different step in each lane.
    for k in 0..2000 {
        let s = Lanes::<4>::from_lanes(|l| ((k as f64) * 1e-3 * (l as f64 + 1.0)).sin() - 0.3);
        let got = packed.rate(s);
        packed.update(s, 1e-3);
        for (l, law) in each.iter_mut().enumerate() {
            let want = law.rate(s.0[l]);
            law.update(s.0[l], 1e-3);
            assert!(same(got.0[l], want), "step {k} lane {l}");
            assert!(same(packed.v.0[l], law.v), "step {k} lane {l}: v");
        }
    }
    packed.reset();
    assert_eq!(packed.v, Lanes([0.0; 4]));
}

#[test]
fn twisting_memory_in_lanes_follows_each_run() {
    let (r1, r2) = ([3.0, 1.0, 5.0, 2.0], [1.0, 0.5, 4.0, 0.1]);
    let mut each: [Twisting; 4] = std::array::from_fn(|i| Twisting::new(r1[i], r2[i]));
    let mut packed = Twisting {
        r1: lanes(r1),
        r2: lanes(r2),
        v: Lanes([0.0; 4]),
        last: None,
    };
    for k in 0..2000 {
        let s = Lanes::<4>::from_lanes(|l| ((k as f64) * 1e-3 * (l as f64 + 1.0)).sin() - 0.3);
        let got = packed.rate(s);
        packed.update(s, 1e-3);
        for (l, law) in each.iter_mut().enumerate() {
            let want = law.rate(s.0[l]);
            law.update(s.0[l], 1e-3);
            assert!(same(got.0[l], want), "step {k} lane {l}");
            assert!(same(packed.v.0[l], law.v), "step {k} lane {l}: v");
        }
    }
    packed.reset();
    assert_eq!((packed.v, packed.last), (Lanes([0.0; 4]), None));
}

#[test]
fn laws_in_f32_are_within_a_few_roundings_of_f64() {
    let u = <f32 as Real>::UNIT_ROUNDOFF;
    for s in [0.0, 1e-4, -2e-3, 0.3, -4.0] {
        let pairs: [(f64, f64, f64); 4] = [
            (
                Sign { rho: 0.1f32 }.rate(s as f32) as f64,
                Sign { rho: 0.1 }.rate(s),
                0.1,
            ),
            (
                Saturation {
                    rho: 0.1f32,
                    eps: 1e-3,
                }
                .rate(s as f32) as f64,
                Saturation { rho: 0.1, eps: 1e-3 }.rate(s),
                0.1,
            ),
            (
                Smooth {
                    rho: 0.1f32,
                    eps: 1e-3,
                }
                .rate(s as f32) as f64,
                Smooth { rho: 0.1, eps: 1e-3 }.rate(s),
                0.1,
            ),
            (
                PowerRate {
                    k: 2.0f32,
                    alpha: 0.5,
                }
                .rate(s as f32) as f64,
                PowerRate { k: 2.0, alpha: 0.5 }.rate(s),
                2.0 * 4f64.sqrt(),
            ),
        ];
        for (i, (a, b, size)) in pairs.into_iter().enumerate() {
            // The inputs rounded to f32 (relative u each) and about five
            // operations, each rounded once: inside a layer s/eps carries
            // about 3u relative, on a value of at most 1 (tanh' x <= 1/x).
            let bound = 8.0 * u * size;
            assert!(
                (a - b).abs() <= bound,
                "law {i} at {s}: {a} vs {b} (bound {bound:e})"
            );
        }
    }
}
