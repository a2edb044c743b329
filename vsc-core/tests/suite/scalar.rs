//! The framework's loop layer over any scalar: lanes are bit for bit the
//! scalar computation of each lane, branches become selects, and an `f32`
//! loop tracks the `f64` one within a bound derived from f32's epsilon.

use nalgebra::SVector;
use num_traits::Zero;
use proptest::prelude::*;
use vsc_core::controller::{ControlError, ControlInput, Controller};
use vsc_core::feedback::FeedbackLoop;
use vsc_core::plant::Plant;
use vsc_core::scalar::{LaneMask, Lanes, Mask, Real};
use vsc_core::sim::{simulate, Dynamics, Flow, FnDynamicsOf, Integrator, Rk4, Span};

/// Any f64, with the special values well represented.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1e6f64..1e6,
        1 => prop::sample::select(vec![0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e-310, -1e300]),
        1 => any::<f64>(),
    ]
}

proptest! {
    #[test]
    fn every_lane_operation_is_the_f64_operation(
        a in prop::array::uniform4(any_f64()),
        b in prop::array::uniform4(any_f64()),
    ) {
        let (x, y) = (Lanes(a), Lanes(b));
        let same = |got: Lanes<4>, want: &dyn Fn(f64, f64) -> f64, what: &str| {
            for i in 0..4 {
                let w = want(a[i], b[i]);
                // Bit for bit; any NaN is a NaN (its payload is the hardware's).
                prop_assert!(
                    got.0[i].to_bits() == w.to_bits() || (got.0[i].is_nan() && w.is_nan()),
                    "{} lane {}: {:?} vs {:?}", what, i, got.0[i], w
                );
            }
            Ok(())
        };
        same(x + y, &|p, q| p + q, "add")?;
        same(x - y, &|p, q| p - q, "sub")?;
        same(x * y, &|p, q| p * q, "mul")?;
        same(x / y, &|p, q| p / q, "div")?;
        same(-x, &|p, _| -p, "neg")?;
        same(x.abs(), &|p, _| p.abs(), "abs")?;
        same(x.sqrt(), &|p, _| p.sqrt(), "sqrt")?;
        same(x.sin(), &|p, _| p.sin(), "sin")?;
        same(x.cos(), &|p, _| p.cos(), "cos")?;
        let lo = Lanes([-1.0; 4]);
        let hi = Lanes([2.0; 4]);
        same(x.clamp_to(lo, hi), &|p, _| <f64 as Real>::clamp_to(p, -1.0, 2.0), "clamp")?;
        same(Real::select(x.lt(y), x, y), &|p, q| if p < q { p } else { q }, "select lt")?;
        for i in 0..4 {
            prop_assert_eq!(x.le(y).lanes()[i], a[i] <= b[i]);
            prop_assert_eq!(x.gt(y).lanes()[i], a[i] > b[i]);
            prop_assert_eq!(x.ge(y).lanes()[i], a[i] >= b[i]);
            prop_assert_eq!(x.is_finite().lanes()[i], a[i].is_finite());
        }
        let mut z = x;
        z += y;
        z *= y;
        z -= x;
        z /= y;
        same(z, &|p, q| ((p + q) * q - p) / q, "assign ops")?;
    }
}

#[test]
fn masks_combine_lane_by_lane() {
    let m = LaneMask::new([true, false, true, false]);
    let n = LaneMask::new([true, true, false, false]);
    assert_eq!(m.and(n), LaneMask::new([true, false, false, false]));
    assert_eq!(m.or(n), LaneMask::new([true, true, true, false]));
    assert_eq!(m.not(), LaneMask::new([false, true, false, true]));
    assert!(!m.all() && m.any() && LaneMask::<4>::splat(true).all() && !LaneMask::<4>::splat(false).any());
    assert!(Mask::all(true) && !Mask::any(false));
    // The lanes read back, print as bools, and a compare's mask equals the
    // one built from the same bools (a mask is all ones or all zeros a lane).
    assert_eq!(m.lanes(), [true, false, true, false]);
    assert_eq!(format!("{m:?}"), "LaneMask([true, false, true, false])");
    let (x, y) = (Lanes([1.0, 2.0, f64::NAN, -0.0]), Lanes([2.0, 1.0, 0.0, 0.0]));
    assert_eq!(x.lt(y), LaneMask::new([true, false, false, false]));
    assert_eq!(x.le(y), LaneMask::new([true, false, false, true]));
    assert_eq!(x.lt(y).not().not(), x.lt(y));
    // A select takes each lane whole, bit for bit: a NaN's payload and the
    // sign of a zero survive.
    let nan = f64::from_bits(0x7ff8_0000_dead_beef);
    let a = Lanes([nan, -0.0, 1.0, f64::NEG_INFINITY]);
    let b = Lanes([0.5, 0.0, nan, 2.0]);
    let got = Lanes::select(LaneMask::new([true, true, false, true]), a, b);
    let want = [nan, -0.0, nan, f64::NEG_INFINITY];
    for (g, w) in got.0.iter().zip(want) {
        assert_eq!(g.to_bits(), w.to_bits());
    }
    assert_eq!(<f32 as Real>::UNIT_ROUNDOFF, f32::EPSILON as f64 / 2.0);
    assert_eq!(Lanes::<8>::from_f64(3.0).0, [3.0; 8]);
    assert_eq!(Lanes::<4>::from_lanes(|i| i as f64).lane(3), 3.0);
    // Conversions: f64 to f32 rounds once; one lane fills all; lanes to one
    // lane takes the first.
    assert_eq!(vsc_core::scalar::convert::<f64, f32>(0.1), 0.1f32);
    assert_eq!(vsc_core::scalar::convert::<f64, Lanes<4>>(2.5), Lanes([2.5; 4]));
    assert_eq!(
        vsc_core::scalar::convert::<Lanes<4>, f64>(Lanes([1.0, 2.0, 3.0, 4.0])),
        1.0
    );
}

/// A damped pendulum under a saturated PD law: a branch (the saturation)
/// in every derivative, written once for any scalar.
fn pendulum<T: Real>(_t: f64, x: &SVector<T, 2>) -> SVector<T, 2> {
    let c = T::from_f64;
    let u = (-(c(3.0) * x[0] + c(0.8) * x[1])).clamp_to(c(-0.5), c(0.5));
    SVector::<T, 2>::new(x[1], -c(9.81) * x[0].sin() - c(0.1) * x[1] + u)
}

/// `steps` RK4 steps of `f` from `x0`.
fn integrate<D: Dynamics>(f: &D, x0: D::State, h: f64, steps: usize) -> D::State {
    (0..steps).fold(x0, |x, k| Rk4.advance(f, k as f64 * h, &x, h))
}

#[test]
fn rk4_in_lanes_is_the_scalar_rk4_of_each_lane() {
    let x0 = [[0.3, 0.0], [-1.2, 0.5], [f64::NAN, 0.0], [2.5, -3.0]];
    let lanes = integrate(
        &FnDynamicsOf::new(pendulum::<Lanes<4>>),
        SVector::<Lanes<4>, 2>::new(Lanes::from_lanes(|l| x0[l][0]), Lanes::from_lanes(|l| x0[l][1])),
        1e-3,
        5000,
    );
    for (l, x) in x0.iter().enumerate() {
        let scalar = integrate(
            &FnDynamicsOf::new(pendulum::<f64>),
            SVector::<f64, 2>::new(x[0], x[1]),
            1e-3,
            5000,
        );
        for i in 0..2 {
            let (a, b) = (lanes[i].lane(l), scalar[i]);
            assert!(
                a.to_bits() == b.to_bits() || a.is_nan() && b.is_nan(),
                "lane {l} x{i}: {a:?} vs {b:?}"
            );
        }
    }
    // The lost (NaN) lane did not leak into the others.
    assert!(lanes[0].lane(2).is_nan() && lanes[0].lane(0).is_finite() && lanes[0].lane(3).is_finite());
}

/// A double integrator `x'' = u` at scalar `T`, written once for any
/// scalar.
#[derive(Clone, Copy, Debug)]
struct At<T>(core::marker::PhantomData<T>);

impl<T: Real> Plant for At<T> {
    type State = SVector<T, 2>;
    type Input = SVector<T, 1>;
    type Sample = ();
    fn sample(&self, _t: f64) {}
    fn derivative(&self, _s: &(), x: &SVector<T, 2>, u: &SVector<T, 1>) -> SVector<T, 2> {
        SVector::<T, 2>::new(x[1], u[0])
    }
}

/// A saturated PD law with an integral state, and a lane whose command is
/// not finite "held" by a select (the loop's own hold is per loop).
#[derive(Clone, Copy, Debug)]
struct Pd<T> {
    kp: f64,
    kd: f64,
    ki: f64,
    limit: f64,
    scalar: core::marker::PhantomData<T>,
}

impl<T: Real> Controller for Pd<T> {
    type Measurement = SVector<T, 2>;
    type Applied = SVector<T, 1>;
    type Command = SVector<T, 1>;
    type State = SVector<T, 1>;
    type Sample = ();
    type Preview = ();
    fn sample(&self, _t: f64) {}
    fn preview(&self, _t: f64) {}
    fn control(&mut self, i: &ControlInput<'_, Self>) -> Result<SVector<T, 1>, ControlError> {
        let c = T::from_f64;
        let raw = -(c(self.kp) * i.y[0] + c(self.kd) * i.y[1] + c(self.ki) * i.z[0]);
        let u = raw.clamp_to(c(-self.limit), c(self.limit));
        // A branch per lane: a lane whose command is not finite keeps zero.
        Ok(SVector::<T, 1>::new(T::select(u.is_finite(), u, T::zero())))
    }
    fn derivative(
        &self,
        _s: &(),
        y: &SVector<T, 2>,
        _a: &SVector<T, 1>,
        _z: &SVector<T, 1>,
    ) -> SVector<T, 1> {
        SVector::<T, 1>::new(y[0])
    }
}

fn pd<T>() -> Pd<T> {
    Pd {
        kp: 4.0,
        kd: 2.5,
        ki: 0.5,
        limit: 1.5,
        scalar: core::marker::PhantomData,
    }
}

/// Flies the loop at scalar `T` from `x0` (lanes set by `x0(lane)`), and
/// returns the plant state at the end of every step, lane by lane.
fn fly<T: Real>(x0: impl Fn(usize) -> [f64; 2], span: &Span) -> Vec<Vec<[f64; 2]>> {
    let mut sys = FeedbackLoop::new(At::<T>(core::marker::PhantomData), pd::<T>());
    let start = SVector::<T, 2>::new(T::from_lanes(|l| x0(l)[0]), T::from_lanes(|l| x0(l)[1]));
    let x = sys.state(start);
    let mut out = vec![Vec::new(); T::LANES];
    simulate(&mut sys, &Rk4, x, span, |st| {
        for (l, o) in out.iter_mut().enumerate() {
            o.push([st.x[0].lane(l), st.x[1].lane(l)]);
        }
        Flow::Continue
    });
    out
}

#[test]
fn a_feedback_loop_flies_in_lanes_bit_for_bit_and_in_f32_within_its_epsilon() {
    let span = Span::new(0.0, 10.0, 1e-3).unwrap();
    let starts = [[1.0, 0.0], [-3.0, 2.0], [0.25, -0.5], [f64::INFINITY, 0.0]];
    let lanes = fly::<Lanes<4>>(|l| starts[l], &span);
    for (l, s) in starts.iter().enumerate() {
        let scalar = fly::<f64>(|_| *s, &span).remove(0);
        assert_eq!(lanes[l].len(), scalar.len());
        for (k, (a, b)) in lanes[l].iter().zip(&scalar).enumerate() {
            for i in 0..2 {
                assert!(
                    a[i].to_bits() == b[i].to_bits() || a[i].is_nan() && b[i].is_nan(),
                    "lane {l} step {k} x{i}: {:?} vs {:?}",
                    a[i],
                    b[i]
                );
            }
        }
    }
    // The finite lanes settled; the infinite one is lost alone.
    for (l, lane) in lanes.iter().take(3).enumerate() {
        let last = lane.last().unwrap();
        assert!(last[0].abs() < 0.05 && last[1].abs() < 0.05, "lane {l}: {last:?}");
    }
    assert!(!lanes[3].last().unwrap()[0].is_finite());
    // In f32: each step rounds each of its ~30 operations once, at most u
    // relative; the loop is contracting, so the error stays within the
    // rounding of the steps taken times the state's size.
    let steps = span.steps as f64;
    for s in &starts[..3] {
        let (a, b) = (
            fly::<f32>(|_| *s, &span).remove(0),
            fly::<f64>(|_| *s, &span).remove(0),
        );
        let size = b.iter().map(|x| x[0].abs().max(x[1].abs())).fold(0.0, f64::max);
        let bound = 30.0 * steps * <f32 as Real>::UNIT_ROUNDOFF * size;
        let err = a
            .iter()
            .zip(&b)
            .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
            .fold(0.0, f64::max);
        assert!(err <= bound, "f32 error {err:e} > bound {bound:e}");
        // And it is an f32 computation, not f64 in disguise.
        assert!(err > 0.0);
    }
    assert_eq!(<Lanes<4> as Zero>::zero(), Lanes([0.0; 4]));
}

/// A mass-spring-damper `x'' = -k x - c x' + u + F2(t)` in regular form
/// (`x1 = x`, `x2 = x'`), its gains and disturbance amplitude in the scalar
/// `T`: per lane, a different run.
#[derive(Clone, Copy, Debug)]
struct Msd<T> {
    k: T,
    c: T,
    amp: T,
}

impl<T: Real> vsc_core::plant::RegularForm<1, 1, T> for Msd<T> {
    fn model(&self, _t: f64) -> vsc_core::plant::RegularModel<1, 1, T> {
        let mut m = vsc_core::plant::RegularModel::<1, 1, T>::zeros();
        m.a12[0] = T::one();
        m.a21[0] = -self.k;
        m.a22[0] = -self.c;
        m
    }
    fn disturbance(&self, t: f64) -> (SVector<T, 1>, SVector<T, 1>) {
        (
            SVector::zeros(),
            SVector::<T, 1>::new(self.amp * T::from_f64(t).sin()),
        )
    }
}

#[test]
fn a_regular_form_plant_flies_in_lanes_as_each_run_flies_alone() {
    use vsc_core::plant::RegularPlant;
    let (k, c, amp) = ([1.0, 4.0, 0.5, 9.0], [0.2, 1.0, 0.0, 3.0], [0.0, 0.3, 1.0, 0.1]);
    let span = Span::new(0.0, 5.0, 1e-3).unwrap();
    let lanes = {
        let plant = RegularPlant::new(Msd {
            k: Lanes(k),
            c: Lanes(c),
            amp: Lanes(amp),
        });
        let mut sys = FeedbackLoop::new(plant, pd::<Lanes<4>>());
        let x = sys.state(SVector::<Lanes<4>, 2>::new(
            Lanes([1.0, -1.0, 0.5, 2.0]),
            Lanes([0.0; 4]),
        ));
        simulate(&mut sys, &Rk4, x, &span, |_| Flow::Continue).x
    };
    for l in 0..4 {
        let plant = RegularPlant::new(Msd {
            k: k[l],
            c: c[l],
            amp: amp[l],
        });
        let mut sys = FeedbackLoop::new(plant, pd::<f64>());
        let x0 = [1.0, -1.0, 0.5, 2.0][l];
        let x = sys.state(SVector::<f64, 2>::new(x0, 0.0));
        let alone = simulate(&mut sys, &Rk4, x, &span, |_| Flow::Continue).x;
        for i in 0..3 {
            assert_eq!(lanes[i].lane(l).to_bits(), alone[i].to_bits(), "lane {l} x{i}");
        }
    }
}

/// A flight inside a cancelled scope stops at its next check (every
/// `CHECK_EVERY` steps), from another thread, within a fraction of a
/// second; the same flight outside any scope, or in a scope never
/// cancelled, flies the same bits to the end.
#[test]
fn a_cancelled_flight_stops_at_its_next_check_and_an_uncancelled_one_is_unchanged() {
    use std::time::{Duration, Instant};
    use vsc_core::sim::cancel::{cancelled, Cancel, CHECK_EVERY};
    assert!(!cancelled());
    let short = Span::new(0.0, 300.0, 1e-3).unwrap();
    let plain = fly::<f64>(|_| [1.0, 0.0], &short);
    let token = Cancel::new();
    let scoped = token.scope(|| fly::<f64>(|_| [1.0, 0.0], &short));
    assert_eq!(plain, scoped);
    assert!(Cancel::current().is_none(), "the scope leaked");
    // A billion steps: hours, unless cancelled.
    let long = Span::new(0.0, 1e6, 1e-3).unwrap();
    let token = Cancel::new();
    let start = Instant::now();
    let outcome = std::thread::scope(|s| {
        let t = token.clone();
        s.spawn(move || {
            std::thread::sleep(Duration::from_millis(100));
            t.cancel();
        });
        token.scope(|| {
            assert!(Cancel::current().is_some());
            let mut sys = FeedbackLoop::new(At::<f64>(core::marker::PhantomData), pd::<f64>());
            let x = sys.state(SVector::<f64, 2>::new(1.0, 0.0));
            simulate(&mut sys, &Rk4, x, &long, |_| Flow::Continue)
        })
    });
    assert!(outcome.stopped);
    assert!(outcome.observed < long.steps);
    assert_eq!((outcome.observed - 1) % CHECK_EVERY, 0, "{}", outcome.observed);
    assert!(start.elapsed() < Duration::from_secs(20), "{:?}", start.elapsed());
    assert!(token.is_cancelled() && !cancelled());
}

/// An exact span refuses a step that does not divide it (rounding it would
/// end the flight elsewhere than asked), and a step longer than the span;
/// the RK4 bound refuses a step past 1.4 over the fastest rate.
#[test]
fn an_exact_span_and_the_rk4_bound_refuse_what_would_fly_wrong() {
    use vsc_core::sim::{check_rk4_step, whole_steps, SpanError};
    assert_eq!(Span::exact(0.0, 1.0, 0.25).unwrap().steps, 4);
    assert_eq!(Span::exact(0.0, 100.0, 1e-3).unwrap().steps, 100_000);
    assert_eq!(whole_steps(0.3, 0.1), Some(3));
    for (t_end, h) in [(1.0, 0.7), (1.0, 5.0), (1.0, 0.3), (0.0, 0.1)] {
        match Span::exact(0.0, t_end, h) {
            Err(SpanError::NotWhole { nearest, .. }) => {
                for n in nearest {
                    assert!(whole_steps(t_end, n).is_some() || t_end == 0.0, "{n}");
                }
            }
            other => panic!("{t_end}/{h}: {other:?}"),
        }
    }
    assert!(check_rk4_step(1e-3, &[10.0, 1000.0]).is_ok());
    assert!(check_rk4_step(1.4e-3, &[1000.0]).is_ok());
    let e = check_rk4_step(2e-3, &[10.0, 1000.0]).unwrap_err();
    assert_eq!((e.fastest, e.bound), (1000.0, 1.4e-3));
    assert!(check_rk4_step(f64::NAN, &[1.0]).is_err());
}
