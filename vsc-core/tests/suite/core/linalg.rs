//! The small dense algebra of the per-step path: schedules of regular models,
//! three-state transfer functions and their declared zeros, the
//! servo-augmented form.

use super::*;

#[test]
fn a_schedule_of_regular_models_interpolates_every_block_entry_by_entry() {
    use vsc_core::plant::RegularModel;
    use vsc_core::table::UniformSeries;
    // Two models whose every entry differs, so that a block left out of
    // the blend (or blended with a wrong fraction) shows.
    let model = |k: f64| {
        let mut m = RegularModel::<2, 1>::zeros();
        m.a11 = Matrix2::new(1.0, 2.0, 3.0, 4.0) * k;
        m.a12 = SMatrix::<f64, 2, 1>::new(5.0, 6.0) * k;
        m.a21 = SMatrix::<f64, 1, 2>::new(7.0, 8.0) * k;
        m.a22[(0, 0)] = 9.0 * k;
        m.b2[(0, 0)] = 10.0 * k;
        m.c1 = Vector2::new(11.0, 12.0) * k;
        m.c2[0] = 13.0 * k;
        m
    };
    let (a, b) = (model(1.0), model(-3.0));
    let s = UniformSeries::new(2.0, 0.5, vec![a, b]).unwrap();
    assert_eq!(s.eval(2.0), a);
    assert_eq!(s.eval(2.5), b);
    assert_eq!(s.eval(-1.0), a, "held before the grid");
    assert_eq!(s.eval(7.0), b, "held after the grid");
    // A quarter of the way: every entry is 1 + 0.25 (-3 - 1) = 0 times its
    // base value, exactly; at 0.75, -2 times.
    assert_eq!(s.eval(2.125), model(0.0));
    assert_eq!(s.eval(2.375), model(-2.0));
}

#[test]
fn three_state_transfer_function_agrees_with_faddeev_leverrier() {
    use vsc_core::linalg::{siso_transfer, siso_transfer3, OutputRow};
    let mut seed = 7u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
    };
    for _ in 0..200 {
        let a = SMatrix::<f64, 3, 3>::from_fn(|_, _| rnd());
        let b = SVector::<f64, 3>::from_fn(|_, _| rnd());
        let c = SVector::<f64, 3>::from_fn(|_, _| rnd());
        let (n, d) = siso_transfer3(&a, &b, &c);
        let (nf, df) = siso_transfer(&a, &b, &c);
        for k in 0..3 {
            assert!((n[k] - nf[k]).abs() < 1e-12 * (1.0 + nf[k].abs()), "n{k}");
            assert!((d[k] - df[k]).abs() < 1e-12 * (1.0 + df[k].abs()), "d{k}");
        }
        // A unit row takes the fast path and gives the same transfer function.
        for k in 0..3 {
            let e = SVector::<f64, 3>::from_fn(|i, _| if i == k { 1.0 } else { 0.0 });
            assert_eq!(OutputRow::new(e).unit(), Some(k));
            let (nu, du) = siso_transfer3(&a, &b, &e);
            let (ng, dg) = siso_transfer(&a, &b, &e);
            for j in 0..3 {
                assert!((nu[j] - ng[j]).abs() < 1e-12 * (1.0 + ng[j].abs()));
                assert!((du[j] - dg[j]).abs() < 1e-12 * (1.0 + dg[j].abs()));
            }
        }
    }
    assert_eq!(OutputRow::new(SVector::<f64, 3>::new(0.0, 2.0, 0.0)).unit(), None);
}

/// Zero patterns of three-state models, declared to `siso_transfer3_zeros`.
mod zeros {
    use vsc_core::linalg::Zeros3;
    /// The launch vehicle's pitch plane (`vsc_plants::launch::PitchZeros`).
    pub struct Pitch;
    impl Zeros3 for Pitch {
        const A: [[bool; 3]; 3] = [[false, false, false], [false, false, true], [true, false, true]];
        const B: [bool; 3] = [false, false, true];
    }
    /// Controllable canonical form: `A = [0 1 0; 0 0 1; * * *]`, `b = e3`.
    pub struct Companion;
    impl Zeros3 for Companion {
        const A: [[bool; 3]; 3] = [[true, false, true], [true, true, false], [false, false, false]];
        const B: [bool; 3] = [true, true, false];
    }
    /// Upper triangular `A`, full `b`.
    pub struct Upper;
    impl Zeros3 for Upper {
        const A: [[bool; 3]; 3] = [[false, false, false], [true, false, false], [true, true, false]];
        const B: [bool; 3] = [false; 3];
    }
    /// Everything zero.
    pub struct All;
    impl Zeros3 for All {
        const A: [[bool; 3]; 3] = [[true; 3]; 3];
        const B: [bool; 3] = [true; 3];
    }
}

/// `siso_transfer3_zeros::<Z>` against the dense expansion: on models with
/// `Z`'s zeros the same values (`==`, so only a zero's sign may differ),
/// within 1e-12 of Faddeev-LeVerrier; on models that break `Z` (one declared
/// entry not zero) the dense bits exactly.
fn zeros_agree_with_the_dense_expansion<Z: vsc_core::linalg::Zeros3>(name: &str, seed: u64) {
    use vsc_core::linalg::{siso_transfer, siso_transfer3_row, siso_transfer3_zeros, OutputRow};
    let mut seed = seed;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
    };
    let declared: Vec<(usize, usize)> = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .filter(|&(i, j)| Z::A[i][j])
        .collect();
    let rows = [
        SVector::<f64, 3>::new(1.0, 0.0, 0.0),
        SVector::<f64, 3>::new(0.0, 1.0, 0.0),
        SVector::<f64, 3>::new(0.0, 0.0, 1.0),
        SVector::<f64, 3>::new(0.5, -1.5, 2.0),
    ];
    let mut broken = 0;
    for case in 0..300 {
        let mut a = SMatrix::<f64, 3, 3>::from_fn(|i, j| if Z::A[i][j] { 0.0 } else { rnd() });
        let mut b = SVector::<f64, 3>::from_fn(|i, _| if Z::B[i] { 0.0 } else { rnd() });
        // Every third model breaks the pattern in one declared entry.
        let has_zeros = !declared.is_empty() || Z::B.contains(&true);
        let breaks = case % 3 == 2 && has_zeros;
        if breaks {
            let pick = case / 3;
            let nb = Z::B.iter().filter(|&&z| z).count();
            let k = pick % (declared.len() + nb);
            if k < declared.len() {
                a[declared[k]] = rnd();
            } else {
                let i = (0..3).filter(|&i| Z::B[i]).nth(k - declared.len()).unwrap();
                b[i] = rnd();
            }
            broken += 1;
        }
        for h in &rows {
            let out = OutputRow::new(*h);
            let (n, d) = siso_transfer3_zeros::<Z, f64>(&a, &b, &out);
            let (nd, dd) = siso_transfer3_row(&a, &b, &out);
            let (nf, df) = siso_transfer(&a, &b, h);
            for k in 0..3 {
                if breaks {
                    assert_eq!(
                        n[k].to_bits(),
                        nd[k].to_bits(),
                        "{name} case {case} n{k}: broken pattern"
                    );
                    assert_eq!(
                        d[k].to_bits(),
                        dd[k].to_bits(),
                        "{name} case {case} d{k}: broken pattern"
                    );
                } else {
                    assert_eq!(n[k], nd[k], "{name} case {case} n{k}");
                    assert_eq!(d[k], dd[k], "{name} case {case} d{k}");
                }
                assert!((n[k] - nf[k]).abs() < 1e-12 * (1.0 + nf[k].abs()), "{name} n{k}");
                assert!((d[k] - df[k]).abs() < 1e-12 * (1.0 + df[k].abs()), "{name} d{k}");
            }
        }
    }
    assert!(
        broken > 0 || declared.is_empty(),
        "{name}: no model broke the pattern"
    );
}

#[test]
fn declared_zeros_give_the_dense_transfer_function() {
    use vsc_core::linalg::{siso_transfer3_row, siso_transfer3_zeros, Dense, OutputRow};
    zeros_agree_with_the_dense_expansion::<zeros::Pitch>("pitch", 11);
    zeros_agree_with_the_dense_expansion::<zeros::Companion>("companion", 12);
    zeros_agree_with_the_dense_expansion::<zeros::Upper>("upper", 13);
    zeros_agree_with_the_dense_expansion::<zeros::All>("all", 14);
    zeros_agree_with_the_dense_expansion::<Dense>("dense", 15);
    // The controllable canonical form has the textbook transfer function
    // 1 / (s^3 + a2 s^2 + a1 s + a0) from b = e3 to x1 (and s, s^2 to x2, x3).
    let (a0, a1, a2) = (6.0, 11.0, 6.0);
    let a = SMatrix::<f64, 3, 3>::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -a0, -a1, -a2);
    let b = SVector::<f64, 3>::new(0.0, 0.0, 1.0);
    for (k, num) in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        .iter()
        .enumerate()
    {
        let e = SVector::<f64, 3>::from_fn(|i, _| if i == k { 1.0 } else { 0.0 });
        let (n, d) = siso_transfer3_zeros::<zeros::Companion, f64>(&a, &b, &OutputRow::new(e));
        assert_eq!(&n, num, "x{}", k + 1);
        assert_eq!(d, [a0, a1, a2]);
    }
    // Left out means left out: an infinite partner of a declared zero makes
    // the dense expansion NaN, the declared one finite.
    let mut a = SMatrix::<f64, 3, 3>::new(-0.5, 0.2, 0.1, 0.3, -0.4, 0.0, 0.0, 1.0, 0.0);
    let b = SVector::<f64, 3>::new(0.1, 2.0, 0.0);
    let row = OutputRow::new(SVector::<f64, 3>::new(0.0, 0.0, 1.0));
    let (n, _) = siso_transfer3_zeros::<zeros::Pitch, f64>(&a, &b, &row);
    assert_eq!(n[1], 2.0, "n1 = b[1]");
    assert_eq!(n[0], 0.3 * 0.1 - (-0.5) * 2.0, "n0 = m10 b0 - m00 b1");
    a[(0, 2)] = f64::INFINITY;
    let (_, d_dense) = siso_transfer3_row(&a, &b, &row);
    let (_, d_zeros) = siso_transfer3_zeros::<zeros::Pitch, f64>(&a, &b, &row);
    assert!(d_dense[1].is_nan(), "dense: inf * 0 in d1");
    assert_eq!(d_zeros[1], -0.5 * -0.4 - 0.2 * 0.3);
}

#[test]
fn servo_augmented_form_has_the_actuator_in_its_matched_part() {
    use vsc_core::plant::{LinearModel, LinearPlant, RegularForm, ServoAugmented};
    #[derive(Debug)]
    struct P;
    impl LinearPlant<2, 1> for P {
        fn linear(&self, t: f64) -> LinearModel<2, 1> {
            LinearModel {
                a: Matrix2::new(0.0, 1.0, -t, -0.5),
                b: SVector::<f64, 2>::new(0.0, 3.0),
                c: SVector::<f64, 2>::new(0.1, 0.0),
            }
        }
    }
    let m = ServoAugmented::new(P, [0.25]).unwrap().model(2.0);
    assert_eq!(m.a11, Matrix2::new(0.0, 1.0, -2.0, -0.5));
    assert_eq!(m.a12, SVector::<f64, 2>::new(0.0, 3.0));
    assert_eq!((m.a22[0], m.b2[0]), (-4.0, 4.0));
    assert_eq!(m.a21, SMatrix::<f64, 1, 2>::zeros());
    assert_eq!(m.c1, SVector::<f64, 2>::new(0.1, 0.0));
    let e = ServoAugmented::new(P, [0.0]).unwrap_err();
    assert_eq!((e.channel, e.tau), (0, 0.0));
    assert!(e.to_string().contains("tau[0] = 0"));
}
