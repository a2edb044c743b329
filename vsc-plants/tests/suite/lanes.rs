//! The servo and the gyro over any scalar: several runs' blocks packed into
//! lanes compute, lane by lane, bit for bit what each run's block computes
//! (the rate and position limits included, as selects), and in `f32` they
//! track `f64` within f32's rounding.

use vsc_core::blocks::{Actuator, Sensor};
use vsc_core::nalgebra::SVector;
use vsc_core::scalar::{Lanes, Mask, Real};
use vsc_core::sim::{FnDynamicsOf, Integrator, Rk4};
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::sensor::SecondOrderSensor;

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || a.is_nan() && b.is_nan()
}

#[test]
fn packed_servos_limit_each_lane_on_its_own() {
    let servos = [
        FirstOrderActuator::new(0.1, 25f64.to_radians()).unwrap(),
        FirstOrderActuator::new(0.08, 25f64.to_radians())
            .unwrap()
            .with_position_limit(0.1)
            .unwrap(),
        FirstOrderActuator::new(0.12, f64::INFINITY).unwrap(),
        FirstOrderActuator::new(0.02, 1.0)
            .unwrap()
            .with_position_limit(0.05)
            .unwrap(),
    ];
    let packed = FirstOrderActuator::pack([&servos[0], &servos[1], &servos[2], &servos[3]]);
    // States on both sides of each limit, a NaN, commands of both signs.
    let deltas = [0.0, 0.1, -0.2, 0.05, 0.12, f64::NAN, -0.05, 1e-3];
    let commands = [0.5, -0.5, 1e-4, 0.3, -3.0, 0.0, f64::INFINITY, -0.06];
    let mut limited = 0;
    for d in deltas {
        for c in commands {
            for shift in 0..4 {
                // Each lane its own state and command.
                let x = Lanes::<4>::from_lanes(|i| deltas[(i + shift) % 8] * 0.5 + d);
                let u = Lanes::<4>::from_lanes(|i| commands[(i + 2 * shift) % 8] + c);
                let got = packed.derivative(&SVector::<Lanes<4>, 1>::new(x), &SVector::<Lanes<4>, 1>::new(u));
                let mask = packed.is_rate_limited(x, u);
                for (l, s) in servos.iter().enumerate() {
                    let want = s.derivative(&SVector::<f64, 1>::new(x.0[l]), &SVector::<f64, 1>::new(u.0[l]));
                    assert!(
                        same(got[0].0[l], want[0]),
                        "lane {l}: {:?} vs {:?}",
                        got[0].0[l],
                        want[0]
                    );
                    assert_eq!(mask.lane(l), s.is_rate_limited(x.0[l], u.0[l]));
                    limited += usize::from(mask.lane(l));
                }
            }
        }
    }
    assert!(limited > 50, "the rate limit was hardly exercised: {limited}");
}

#[test]
fn a_servo_and_gyro_chain_integrates_in_lanes_as_it_does_alone() {
    let servos = [0.1, 0.07, 0.13, 0.09].map(|tau| FirstOrderActuator::new(tau, 25f64.to_radians()).unwrap());
    let gyros = [(251.0, 0.25), (200.0, 0.4), (300.0, 0.2), (251.0, 0.7)]
        .map(|(wn, z)| SecondOrderSensor::new(wn, z).unwrap());
    let servo = FirstOrderActuator::pack([&servos[0], &servos[1], &servos[2], &servos[3]]);
    let gyro = SecondOrderSensor::pack([&gyros[0], &gyros[1], &gyros[2], &gyros[3]]);
    // delta' from the servo under a square-wave command; the gyro reads delta.
    fn chain<
        T: Real,
        A: Actuator<State = SVector<T, 1>, Command = SVector<T, 1>>,
        S: Sensor<State = SVector<T, 2>, Input = SVector<T, 1>>,
    >(
        a: &A,
        s: &S,
        t: f64,
        x: &SVector<T, 3>,
    ) -> SVector<T, 3> {
        let c = T::from_f64(if (t * 2.0) as i64 % 2 == 0 { 0.2 } else { -0.2 });
        let d = a.derivative(&SVector::<T, 1>::new(x[0]), &SVector::<T, 1>::new(c));
        let g = s.derivative(&SVector::<T, 2>::new(x[1], x[2]), &SVector::<T, 1>::new(x[0]));
        SVector::<T, 3>::new(d[0], g[0], g[1])
    }
    let h = 1e-3;
    let lanes = FnDynamicsOf::new(|t, x: &SVector<Lanes<4>, 3>| chain(&servo, &gyro, t, x));
    let mut xl = SVector::<Lanes<4>, 3>::zeros();
    let mut xs = [SVector::<f64, 3>::zeros(); 4];
    let mut xf = SVector::<f32, 3>::zeros();
    let (servo32, gyro32) = (servos[0].to_scalar::<f32>(), gyros[0].to_scalar::<f32>());
    let mut worst32: f64 = 0.0;
    let mut limited = 0;
    for k in 0..3000 {
        let t = k as f64 * h;
        let command = if (t * 2.0) as i64 % 2 == 0 { 0.2 } else { -0.2 };
        limited += usize::from(servos[0].is_rate_limited(xs[0][0], command));
        xl = Rk4.advance(&lanes, t, &xl, h);
        for (l, x) in xs.iter_mut().enumerate() {
            let one = FnDynamicsOf::new(|t, x: &SVector<f64, 3>| chain(&servos[l], &gyros[l], t, x));
            *x = Rk4.advance(&one, t, x, h);
            for i in 0..3 {
                assert!(same(xl[i].0[l], x[i]), "step {k} lane {l} x{i}");
            }
        }
        let f32s = FnDynamicsOf::new(|t, x: &SVector<f32, 3>| chain(&servo32, &gyro32, t, x));
        xf = Rk4.advance(&f32s, t, &xf, h);
        worst32 = worst32.max((xf[1] as f64 - xs[0][1]).abs());
    }
    // The servo rode its rate limit after each switch (a 0.4 rad swing at
    // 25 deg/s takes 0.9 s, the half period is 0.5 s), and never passed the
    // command (a first-order lag does not overshoot).
    assert!(limited > 1000, "{limited} rate-limited steps");
    assert!(xs.iter().all(|x| x[0].abs() < 0.2 + 1e-9));
    // f32: about 20 roundings a step of a state of size 0.2, over 3000
    // steps of a contracting chain.
    let bound = 20.0 * 3000.0 * <f32 as Real>::UNIT_ROUNDOFF * 0.2;
    assert!(worst32 > 0.0 && worst32 < bound, "{worst32:e} vs {bound:e}");
}

#[test]
fn signals_of_one_geometry_are_evaluated_once_for_all_lanes_bit_for_bit() {
    use vsc_plants::signal::{Pulse, Signal, SignalLanes};
    // f12 of the study: a step and a sine, amplitudes scaled per lane (a
    // campaign's draw), plus a gust and a constant to cover every shape.
    let signal = |a: f64, sine_start: f64, period: f64| {
        Signal::sum(&[
            Pulse::Step {
                value: 0.05 * a,
                start: 30.0,
                end: 60.0,
            },
            Pulse::Sine {
                amplitude: 0.02 * a,
                start: sine_start,
                period,
                end: 90.0,
            },
            Pulse::Gust {
                peak: -1.3 * a,
                start: 40.0,
                duration: 6.0,
            },
            Pulse::Step {
                value: -0.0,
                start: 0.0,
                end: f64::INFINITY,
            },
        ])
        .unwrap()
    };
    let of = |a: f64| signal(a, 10.0, 7.3);
    // One geometry (each window's shape taken once for all lanes), then
    // the same with another start, another period and another pulse count
    // among them (each lane its own).
    let shared = [of(1.0), of(0.5), of(1.4999), of(0.0)];
    let mixed = [
        of(1.0),
        signal(1.0, 10.5, 7.3),
        signal(0.7, 10.0, 7.4),
        Signal::pulse(Pulse::Step {
            value: 0.05,
            start: 30.0,
            end: 60.0,
        }),
    ];
    for lanes in [shared, mixed] {
        let packed = SignalLanes::pack(lanes);
        let mut inside = 0;
        for k in 0..=20_000 {
            let t = -1.0 + k as f64 * 0.00537;
            let v = packed.at(t);
            for i in 0..4 {
                assert!(
                    same(v[i], lanes[i].at(t)),
                    "lane {i} at t = {t}: {} vs {}",
                    v[i],
                    lanes[i].at(t)
                );
            }
            inside += usize::from(v[0] != 0.0);
        }
        assert!(inside > 10_000, "the windows were sampled: {inside}");
    }
    assert_eq!(SignalLanes::pack([Signal::zero(); 4]).at(3.0), [0.0; 4]);
}

#[test]
fn packed_signals_give_each_lanes_own_value_bit_for_bit() {
    use vsc_plants::signal::{Pulse, Signal, SignalLanes};
    // A small deterministic generator (no dependency): xorshift64*.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn pick<T: Copy>(&mut self, of: &[T]) -> T {
            of[((self.next() * of.len() as f64) as usize).min(of.len() - 1)]
        }
        /// A pulse whose value may be -0 (a negative amplitude times a
        /// zero shape, a step of -0) and whose window may share an edge
        /// with other lanes'.
        fn pulse(&mut self, edge: f64) -> Pulse {
            let a = self.pick(&[-1.5, -0.0, 0.0, 2.0, 0.25]);
            let free = 2.0 + 6.0 * self.next();
            let start = self.pick(&[edge, edge + 1.0, free]);
            let len = self.pick(&[0.0, 1.0, 3.0, f64::INFINITY]);
            match self.pick(&[0, 1, 2, 3]) {
                0 => Pulse::Step {
                    value: a,
                    start,
                    end: start + len,
                },
                1 => Pulse::Gust {
                    peak: a,
                    start,
                    duration: if len.is_finite() { len } else { 2.5 },
                },
                2 => {
                    let period = 0.7 + self.next();
                    Pulse::Sine {
                        amplitude: a,
                        start,
                        period,
                        end: start + len,
                    }
                }
                _ => Pulse::Zero,
            }
        }
    }
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let times: Vec<f64> = (0..=2400)
        .map(|k| -0.5 + k as f64 * 0.005)
        .chain([1.0, 2.0, 3.0, 4.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY])
        .collect();
    let mut kinds = [0usize; 3];
    for case in 0..300 {
        let edge = 1.0 + (case % 3) as f64;
        // Every fourth case: one geometry, amplitudes per lane (shared).
        let template: Vec<Pulse> = (0..1 + case % 4).map(|_| rng.pulse(edge)).collect();
        let signals: [Signal; 8] = core::array::from_fn(|i| {
            if case % 4 == 0 {
                let scale = [1.0, -1.0, 0.5, 0.0][i % 4];
                let scaled: Vec<Pulse> = template
                    .iter()
                    .map(|p| match *p {
                        Pulse::Step { value, start, end } => Pulse::Step {
                            value: value * scale,
                            start,
                            end,
                        },
                        Pulse::Gust {
                            peak,
                            start,
                            duration,
                        } => Pulse::Gust {
                            peak: peak * scale,
                            start,
                            duration,
                        },
                        Pulse::Sine {
                            amplitude,
                            start,
                            period,
                            end,
                        } => Pulse::Sine {
                            amplitude: amplitude * scale,
                            start,
                            period,
                            end,
                        },
                        Pulse::Zero => Pulse::Zero,
                    })
                    .collect();
                Signal::sum(&scaled).unwrap()
            } else {
                // Each lane its own pulses, 0 to 4 of them.
                let n = rng.pick(&[0, 1, 2, 3, 4]);
                let pulses: Vec<Pulse> = (0..n).map(|_| rng.pulse(edge)).collect();
                Signal::sum(&pulses).unwrap()
            }
        });
        let packed = SignalLanes::pack(signals);
        assert_eq!(packed.signals(), &signals);
        for &t in &times {
            let lanes = packed.at(t);
            for (i, s) in signals.iter().enumerate() {
                let v = s.at(t);
                assert!(
                    v.to_bits() == lanes[i].to_bits(),
                    "case {case}, lane {i}, t = {t}: {} packed vs {v} ({:?})",
                    lanes[i],
                    s.pulses()
                );
                let negative_zero = v.to_bits() == (-0.0f64).to_bits();
                kinds[if negative_zero { 2 } else { usize::from(v != 0.0) }] += 1;
            }
        }
    }
    // The cases reached nonzero values and negative zeros, not only zeros.
    assert!(
        kinds.iter().all(|&n| n > 1000),
        "+0, nonzero, -0 values: {kinds:?}"
    );
    // One lane packs too.
    let one = SignalLanes::pack([Signal::pulse(Pulse::step_from(-0.0, 1.0))]);
    assert_eq!(one.at(2.0)[0].to_bits(), (-0.0f64).to_bits());
}
