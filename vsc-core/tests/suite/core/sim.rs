//! The driver: the integrators' orders and samples, spans as grids, uniform
//! series, and snapshots that name a missing column.

use super::*;

/// Exact solution of x' = A x by the matrix exponential of the damped
/// oscillator A = [[0, 1], [-w^2, -2 z w]] (closed form).
fn exact(t: f64, x0: Vector2<f64>) -> Vector2<f64> {
    let (w, z) = (2.0f64, 0.3f64);
    let wd = w * (1.0 - z * z).sqrt();
    let e = (-z * w * t).exp();
    let (s, c) = (wd * t).sin_cos();
    let a = Matrix2::new(c + z * w / wd * s, s / wd, -w * w / wd * s, c - z * w / wd * s) * e;
    a * x0
}

fn integrate<I: Integrator>(integ: I, h: f64) -> f64 {
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -4.0, -1.2);
    let f = FnDynamics(|_t: f64, x: &SVector<f64, 2>| a * x);
    let x0 = Vector2::new(1.0, 0.5);
    let n = (2.0 / h).round() as usize;
    let mut x = x0;
    let mut s = f.sample(0.0);
    for k in 0..n {
        let (x1, s1) = integ.step(&f, k as f64 * h, &s, &x, (k + 1) as f64 * h);
        x = x1;
        s = s1;
    }
    (x - exact(2.0, x0)).norm()
}

#[test]
fn rk4_is_fourth_order_and_euler_first_order() {
    let r4 = integrate(Rk4, 0.02) / integrate(Rk4, 0.01);
    assert!((r4 - 16.0).abs() < 1.0, "RK4 error ratio {r4}");
    let r1 = integrate(Euler, 0.002) / integrate(Euler, 0.001);
    assert!((r1 - 2.0).abs() < 0.1, "Euler error ratio {r1}");
}

/// Counts its samples: the integrators take one per distinct stage time.
struct Counted<'a> {
    samples: &'a std::cell::Cell<usize>,
}

impl Dynamics for Counted<'_> {
    type State = SVector<f64, 1>;
    type Sample = f64;
    fn sample(&self, t: f64) -> f64 {
        self.samples.set(self.samples.get() + 1);
        t
    }
    fn derivative(&self, t: &f64, x: &SVector<f64, 1>) -> SVector<f64, 1> {
        x * t.cos()
    }
}

#[test]
fn rk4_samples_twice_a_step_and_hands_on_the_end_sample() {
    let n = std::cell::Cell::new(0);
    let f = Counted { samples: &n };
    let mut s = f.sample(0.0);
    let mut x = SVector::<f64, 1>::new(1.0);
    let h = 0.01;
    for k in 0..300 {
        let (x1, s1) = Rk4.step(&f, k as f64 * h, &s, &x, (k + 1) as f64 * h);
        assert_eq!(s1, (k + 1) as f64 * h, "the end sample is the next start");
        x = x1;
        s = s1;
    }
    assert_eq!(n.get(), 1 + 2 * 300);
    // x' = x cos t: x = exp(sin t).
    assert!((x[0] - 3f64.sin().exp()).abs() < 1e-9, "{}", x[0]);
}

#[test]
fn spans_are_grids_and_bad_ones_are_typed_errors() {
    use vsc_core::sim::{Span, SpanError};
    let s = Span::new(0.0, 100.0, 1e-3).unwrap();
    assert_eq!(s.steps, 100_000);
    // t_k from k, never accumulated: within one ulp of the decimal time,
    // where 12 345 additions of h would have drifted by a hundred ulps.
    let exact = 12.345;
    assert!(
        (s.time(12_345) - exact).abs() <= exact * f64::EPSILON,
        "{}",
        s.time(12_345)
    );
    let summed = (0..12_345).fold(0.0, |t, _| t + 1e-3);
    assert!((summed - exact).abs() > 10.0 * exact * f64::EPSILON, "{summed}");
    assert_eq!(s.t_end(), 100.0);
    let s = Span::new(2.0, 3.0, 0.25).unwrap();
    assert_eq!((s.steps, s.time(4)), (4, 3.0));
    assert!(matches!(Span::new(0.0, 1.0, 0.0), Err(SpanError::Step { .. })));
    assert!(matches!(
        Span::new(0.0, 1.0, f64::NAN),
        Err(SpanError::Step { .. })
    ));
    assert!(matches!(
        Span::new(1.0, 0.0, 0.1),
        Err(SpanError::Interval { .. })
    ));
    assert!(matches!(
        Span::new(0.0, f64::INFINITY, 0.1),
        Err(SpanError::Interval { .. })
    ));
    assert!(matches!(
        Span::new(0.0, 1e6, 1e-9),
        Err(SpanError::TooLong { .. })
    ));
}

#[test]
fn uniform_series_clamps_and_interpolates() {
    use vsc_core::table::UniformSeries;
    let s = UniformSeries::new(1.0, 0.5, vec![0.0, 1.0, 4.0]).unwrap();
    for (t, v) in [
        (0.0, 0.0),
        (1.0, 0.0),
        (1.25, 0.5),
        (1.5, 1.0),
        (1.75, 2.5),
        (2.0, 4.0),
        (9.0, 4.0),
    ] {
        assert_eq!(s.eval(t), v, "t = {t}");
    }
    let (i, f) = s.locate(2.0);
    assert_eq!((i, f), (1, 1.0));
    assert_eq!(s.locate(f64::NAN).0, 0);
    assert!(UniformSeries::new(0.0, 0.1, vec![1.0]).is_err());
    assert!(UniformSeries::new(0.0, -0.1, vec![1.0, 2.0]).is_err());
}

proptest! {
    /// For any length, start, step and time (NaN, infinities and far outside
    /// the grid among them) the interval `locate` gives is in range with its
    /// fraction in `[0, 1]`, and `eval` is bit for bit that interval's step.
    #[test]
    fn uniform_series_locates_in_range_at_any_time(
        samples in proptest::collection::vec(-1e3f64..1e3, 2..40),
        t0 in -1e3f64..1e3,
        dt in 1e-3f64..10.0,
        t in prop_oneof![
            -1e6f64..1e6,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(f64::MAX),
            Just(-0.0),
        ],
    ) {
        use vsc_core::table::{Lerp, UniformSeries};
        let n = samples.len();
        let s = UniformSeries::new(t0, dt, samples).unwrap();
        let (i, f) = s.locate(t);
        prop_assert!(i + 1 < n, "i = {i} of {n} samples at t = {t}");
        prop_assert!((0.0..=1.0).contains(&f), "f = {f}");
        let (a, d) = s.interval(i);
        prop_assert_eq!(s.eval(t).to_bits(), a.step(d, f).to_bits());
    }
}

#[test]
fn a_snapshot_of_a_missing_column_names_it() {
    use vsc_core::sim::{MissingChannel, Recorder, SnapshotText};
    let mut r = Recorder::new(["t", "x0"], 1);
    r.push(&[0.0, 1.0]);
    let text = SnapshotText {
        digits: 3,
        floor: 1e-12,
        every: 1,
        columns: &["t", "q", "x0"],
    };
    let e = text.render(&r).unwrap_err();
    assert_eq!(e, MissingChannel { name: "q" });
    assert_eq!(e.to_string(), "no channel \"q\" in the trace");
    let ok = SnapshotText {
        columns: &["x0", "t"],
        ..text
    };
    assert_eq!(ok.render(&r).unwrap(), "x0 t\n1.00e0 0\n");
}

#[test]
fn a_grid_reference_interpolates_its_samples_and_holds_the_ends() {
    use vsc_core::manifold::{GridReference, Reference, Setpoint};
    let x1: Vec<SVector<f64, 2>> = vec![
        Vector2::new(0.0, 1.0),
        Vector2::new(2.0, 1.0),
        Vector2::new(2.0, -1.0),
    ];
    let x2: Vec<SVector<f64, 1>> = vec![
        SVector::<f64, 1>::new(0.0),
        SVector::<f64, 1>::new(1.0),
        SVector::<f64, 1>::new(3.0),
    ];
    let r = GridReference::<2, 1>::new(1.0, 0.5, x1, x2).unwrap();
    let at = |t: f64| -> Setpoint<2, 1> { Reference::<2, 1, f64>::sample(&r, t) };
    // Inside an interval: linear, its slope the derivative.
    let s = at(1.25);
    assert_eq!((s.x1[0], s.x1[1], s.x2[0]), (1.0, 1.0, 0.5));
    assert_eq!((s.x1_dot[0], s.x1_dot[1], s.x2_dot[0]), (4.0, 0.0, 2.0));
    let s = at(1.75);
    assert_eq!(
        (s.x1[1], s.x1_dot[1], s.x2[0], s.x2_dot[0]),
        (0.0, -4.0, 2.0, 4.0)
    );
    // On a sample: its value; before and after the grid: held, at rest.
    assert_eq!(at(1.5).x1[0], 2.0);
    for (t, k) in [(0.0, 0usize), (1.0, 0), (2.0, 2), (9.0, 2)] {
        let s = at(t);
        let want = [[0.0, 1.0, 0.0], [2.0, 1.0, 1.0], [2.0, -1.0, 3.0]][k];
        assert_eq!(
            (s.x1[0], s.x1[1], s.x2[0]),
            (want[0], want[1], want[2]),
            "t = {t}"
        );
        assert_eq!(s.x1_dot, SVector::<f64, 2>::zeros(), "t = {t}");
    }
    // No samples: regulation; bad samples: refused.
    let reg = GridReference::<2, 1>::regulation();
    assert!(reg.is_regulation());
    assert_eq!(Reference::<2, 1, f64>::sample(&reg, 3.0), Setpoint::zero());
    assert!(GridReference::<1, 1>::new(
        0.0,
        0.1,
        vec![SVector::<f64, 1>::new(0.0)],
        vec![SVector::<f64, 1>::new(0.0)]
    )
    .is_err());
    let two = || vec![SVector::<f64, 1>::new(0.0), SVector::<f64, 1>::new(1.0)];
    assert!(GridReference::<1, 1>::new(0.0, 0.0, two(), two()).is_err());
    assert!(GridReference::<1, 1>::new(0.0, f64::NAN, two(), two()).is_err());
    assert!(
        GridReference::<1, 1>::new(0.0, 0.1, two(), vec![SVector::<f64, 1>::new(f64::INFINITY); 2]).is_err()
    );
}
