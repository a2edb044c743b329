//! One flight of the study: the loop of an autopilot flown over the span
//! with an observer that takes the metrics, stops a lost run and records a
//! trace, in one `f64` flight or in the lanes of a campaign.

use vsc_core::feedback::{FeedbackLoop, LoopSample, LoopState};
use vsc_core::nalgebra::SVector;
use vsc_core::scalar::{Mask, Real};
use vsc_core::sim::{simulate, simulate_inlined, ClosedLoop, Flow, Recorder, Rk4, Span, Step};
use vsc_core::state::StateVector;
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::launch::PitchSample;
use vsc_plants::sensor::{ChannelSensor, SecondOrderSensor};

use crate::autopilot::PitchAutopilot;
use crate::metrics::{Accumulator, LostReason, Metrics, Observation};
use crate::scenario::Loss;
use crate::study::{Autopilot, PitchLoop};
use crate::trace::{Channel, TraceRow};

/// Flies `sys` over `span` from the pitch-plane state `plant0 = (v_z, q,
/// theta)` (servo, gyro and compensator at rest), taking the metrics and,
/// when given, a trace of every `every`-th step; a loss of control (a
/// non-finite state or command, or `loss` exceeded) ends the run there.
/// Allocates nothing unless it records.
pub fn fly<'a, C>(
    sys: &mut PitchLoop<'a, C>,
    span: &Span,
    plant0: SVector<f64, 3>,
    law: Autopilot,
    loss: &Loss,
    every: usize,
    mut trace: Option<&mut Recorder>,
) -> Metrics
where
    C: PitchAutopilot,
    PitchLoop<'a, C>: ClosedLoop<
        State: StateVector<Scalar = f64>,
        Control = SVector<f64, 1>,
        Sample = LoopSample<PitchSample, C::Sample>,
    >,
{
    let every = if trace.is_some() { every } else { 0 };
    let record = |_lane: usize, row: &[f64]| {
        if let Some(tr) = trace.as_deref_mut() {
            tr.push(row);
        }
    };
    let [m] = fly_lanes::<1, f64, _, C, _>(sys, span, [plant0], law, loss, every, record);
    m
}

/// The loop of an autopilot `C` in the scalar `T` against the truth `P`
/// ([`PitchPlane`](vsc_plants::launch::PitchPlane) in `f64`, [`PitchPlanes`](vsc_plants::launch::PitchPlanes) in lanes).
pub type LanesLoop<P, T, C> =
    FeedbackLoop<P, FirstOrderActuator<T>, ChannelSensor<SecondOrderSensor<T>, 3, 1>, C>;

/// [`fly`] for the `L` runs in the lanes of `T` (`L = T::LANES`; `f64` is
/// one lane): lane `i` starts from `plant0[i]` and gets the metrics its own
/// scalar flight would get, bit for bit. A lane that is lost keeps the
/// metrics of the steps before (its state flies on, unobserved); the
/// flight ends when every lane is lost or at the end of the span. Every
/// `every`-th step of each live lane (`0`: none) goes to `record` as the
/// trace row of [`trace_columns`](crate::trace::trace_columns).
#[inline(always)]
pub fn fly_lanes<const L: usize, T, P, C, F>(
    sys: &mut LanesLoop<P, T, C>,
    span: &Span,
    plant0: [SVector<f64, 3>; L],
    law: Autopilot,
    loss: &Loss,
    every: usize,
    record: F,
) -> [Metrics; L]
where
    T: Real<Elem = f64>,
    P: vsc_core::plant::Plant<State = SVector<T, 3>, Input = SVector<T, 1>, Sample = PitchSample<T>>,
    C: PitchAutopilot<T>,
    LanesLoop<P, T, C>: ClosedLoop<
        State: StateVector<Scalar = T>,
        Control = SVector<T, 1>,
        Sample = LoopSample<PitchSample<T>, C::Sample>,
    >,
    F: FnMut(usize, &[f64]),
{
    assert_eq!(T::LANES, L, "fly_lanes: L must be the lanes of the scalar");
    // The plant's states come first in the loop state.
    let mut x0 = <LanesLoop<P, T, C> as ClosedLoop>::State::zeros();
    let start = LoopState {
        plant: SVector::<T, 3>::from_fn(|k, _| T::from_lanes(|i| plant0[i][k])),
        actuator: StateVector::zeros(),
        sensor: StateVector::zeros(),
        controller: StateVector::zeros(),
    };
    sys.write_parts(&start, x0.as_mut_slice());
    let layer = sys.controller.boundary_layer();
    let mut o = Observer {
        acc: Accumulator::<T>::new(loss, layer),
        lost: [None; L],
        live: T::Mask::splat(true),
        row: TraceRow::default(),
        law,
        every,
        h: span.h,
        record,
    };
    // One flight: `simulate` (a function of its own, which the profiles
    // name, with its own AVX2 clone, into which the observer is inlined);
    // lanes: inlined into the caller, which run-time dispatch compiles for
    // the vector unit.
    if L == 1 {
        simulate(
            sys,
            &Rk4,
            x0,
            span,
            #[inline(always)]
            |st| o.step::<P, C>(st),
        );
    } else {
        simulate_inlined(
            sys,
            &Rk4,
            x0,
            span,
            #[inline(always)]
            |st| o.step::<P, C>(st),
        );
    }
    let held = sys.controller.design().map_or(0, |d| d.held_steps);
    let commands = sys.held_commands();
    core::array::from_fn(|i| {
        let a = o.acc.lane(i);
        match o.lost[i] {
            Some((t, r, held, commands)) => a.finish(law, Some((t, r)), held, commands),
            None => a.finish(law, None, held, commands),
        }
    })
}

/// The observer of [`fly_lanes`]: the running metrics and which lanes
/// still fly.
struct Observer<T: Real, F, const L: usize> {
    acc: Accumulator<T>,
    /// Per lane: when and why it was lost, and the hold counts then.
    lost: [Option<(f64, LostReason, u64, u64)>; L],
    live: T::Mask,
    row: TraceRow,
    law: Autopilot,
    every: usize,
    h: f64,
    record: F,
}

impl<T: Real<Elem = f64>, F: FnMut(usize, &[f64]), const L: usize> Observer<T, F, L> {
    /// The lanes that still fly. One lane flies only while it lives (its
    /// loss stops the flight), so for `L = 1` this is the constant `true`,
    /// which lets the compiler drop every select by it.
    #[inline(always)]
    fn flying(&self) -> T::Mask {
        if L == 1 {
            T::Mask::splat(true)
        } else {
            self.live
        }
    }

    /// Observes one step (inlined into the flight, so that it compiles for
    /// the flight's vector unit).
    #[inline(always)]
    fn step<P, C>(&mut self, st: &Step<'_, LanesLoop<P, T, C>>) -> Flow
    where
        P: vsc_core::plant::Plant<State = SVector<T, 3>, Input = SVector<T, 1>, Sample = PitchSample<T>>,
        C: PitchAutopilot<T>,
        LanesLoop<P, T, C>: ClosedLoop<
            State: StateVector<Scalar = T>,
            Control = SVector<T, 1>,
            Sample = LoopSample<PitchSample<T>, C::Sample>,
        >,
    {
        let zero = T::zero();
        let p = st.system.parts(st.x.as_slice());
        let cmd = C::command(&st.sample.controller);
        let pl = &st.sample.plant;
        let delta_c = st.u[0];
        let (vz, q, theta) = (p.plant[0], p.plant[1], p.plant[2]);
        let (delta, q_m) = (p.actuator[0], p.sensor[0]);
        let v = pl.coeffs.airspeed();
        let obs = Observation {
            t: st.t,
            theta_e: T::splat(cmd.theta) - theta,
            q_e: T::splat(cmd.q) - q_m,
            delta,
            delta_c,
            alpha: T::select(v.gt(zero), vz / v, zero),
            speed: v,
            sigma: st.system.controller.sigma(),
            rate_limited: st.system.actuator.is_rate_limited(delta, delta_c),
        };
        // The sum is finite when every state, the command and the running
        // sums of the metrics after this step are (a value beyond 1e308
        // would overflow it and count as lost too): one test for all.
        let sum =
            st.x.as_slice()
                .iter()
                .fold(delta_c + self.acc.sums_after(delta_c), |a, x| a + *x);
        let finite = (sum * zero).le(zero);
        let (theta_out, alpha_out) = self.acc.beyond(&obs);
        let live = self.flying();
        let newly = live.and(finite.not().or(theta_out).or(alpha_out));
        if newly.any() {
            let held = st.system.controller.design().map_or(0, |d| d.held_steps);
            for (i, l) in self.lost.iter_mut().enumerate() {
                if newly.lane(i) {
                    let reason = if !finite.lane(i) {
                        LostReason::NonFinite
                    } else if theta_out.lane(i) {
                        LostReason::ThetaE
                    } else {
                        LostReason::Alpha
                    };
                    *l = Some((st.t, reason, held, st.system.held_commands()));
                }
            }
            self.live = live.and(newly.not());
        }
        if !self.live.any() {
            return Flow::Stop;
        }
        let live = self.flying();
        self.acc.add(&obs, self.h, live);
        if self.every > 0 && st.k.is_multiple_of(self.every) {
            for i in (0..L).filter(|&i| live.lane(i)) {
                let r = &mut self.row;
                r.set(Channel::T, st.t);
                r.set(Channel::ThetaC, cmd.theta);
                r.set(Channel::Theta, theta.lane(i));
                r.set(Channel::QC, cmd.q);
                r.set(Channel::Q, q.lane(i));
                r.set(Channel::QM, q_m.lane(i));
                r.set(Channel::Vz, vz.lane(i));
                r.set(Channel::Alpha, obs.alpha.lane(i));
                r.set(Channel::Delta, delta.lane(i));
                r.set(Channel::DeltaC, delta_c.lane(i));
                r.set(Channel::ThetaE, obs.theta_e.lane(i));
                r.set(Channel::QE, obs.q_e.lane(i));
                r.set(Channel::Sigma, obs.sigma.lane(i));
                r.set(Channel::F11, pl.f11.lane(i));
                r.set(Channel::F12, pl.f12.lane(i));
                if let Some(d) = st.system.controller.design() {
                    let [a1, a2, a3, b2] = d.current.w.indices();
                    r.set(Channel::A1, a1);
                    r.set(Channel::A2, a2);
                    r.set(Channel::A3, a3);
                    r.set(Channel::B2, b2);
                    r.set(Channel::P, d.current.free[0]);
                }
                (self.record)(i, self.row.of(self.law));
            }
        }
        Flow::Continue
    }
}
