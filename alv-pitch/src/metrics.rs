//! The metrics of a run (spec section 8), taken by a running accumulator
//! that works in the lanes of a campaign as in one flight.

use serde::Serialize;
use vsc_core::scalar::{Mask, Real};

use crate::scenario::Loss;
use crate::study::Autopilot;

/// What the metrics see of one step, in the scalar of the flight.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Observation<T: Real> {
    pub(crate) t: f64,
    pub(crate) theta_e: T,
    pub(crate) q_e: T,
    pub(crate) delta: T,
    pub(crate) delta_c: T,
    pub(crate) alpha: T,
    pub(crate) speed: T,
    pub(crate) sigma: T,
    pub(crate) rate_limited: T::Mask,
}

/// Why a run was lost.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum LostReason {
    /// A state, the command or a metric left the finite numbers.
    #[serde(rename = "non-finite")]
    NonFinite,
    /// `|theta_e|` exceeded `loss.theta_e_max_deg`.
    #[serde(rename = "theta_e")]
    ThetaE,
    /// `|alpha|` exceeded `loss.alpha_max_deg` above `loss.alpha_min_speed`.
    #[serde(rename = "alpha")]
    Alpha,
}

impl LostReason {
    /// The reason's name in the outputs: `non-finite`, `theta_e` or `alpha`.
    pub fn name(self) -> &'static str {
        match self {
            LostReason::NonFinite => "non-finite",
            LostReason::ThetaE => "theta_e",
            LostReason::Alpha => "alpha",
        }
    }
}

/// The metrics of one run (spec section 8 and 9). Every number is finite:
/// a run whose state, command or metrics leave the finite numbers is lost
/// with [`LostReason::NonFinite`], and its metrics are those of the steps
/// before.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// `"csm"` or `"dsm"`.
    pub law: Autopilot,
    /// Whether the run reached the horizon.
    pub completed: bool,
    /// When control was lost, s.
    #[serde(serialize_with = "crate::output::serialize_option_number")]
    pub lost_at: Option<f64>,
    /// max |theta_e|, deg.
    #[serde(serialize_with = "crate::output::serialize_number")]
    pub max_abs_theta_e_deg: f64,
    /// RMS of theta_e, deg.
    #[serde(serialize_with = "crate::output::serialize_number")]
    pub rms_theta_e_deg: f64,
    /// max |q_e|, deg/s.
    #[serde(serialize_with = "crate::output::serialize_number")]
    pub max_abs_q_e_deg_s: f64,
    /// Integral of t |theta_e| dt, rad s^2.
    #[serde(serialize_with = "crate::output::serialize_number")]
    pub itae_theta_e: f64,
    /// max |delta|, deg.
    #[serde(serialize_with = "crate::output::serialize_number")]
    pub max_abs_delta_deg: f64,
    /// max |alpha| = max |v_z / V| where V > the loss speed, deg.
    #[serde(serialize_with = "crate::output::serialize_number")]
    pub max_abs_alpha_deg: f64,
    /// Total variation of delta_c, deg.
    #[serde(serialize_with = "crate::output::serialize_number")]
    pub tv_delta_c_deg: f64,
    /// Control steps at which the DSM held its design.
    pub held_steps: u64,
    /// Steps taken.
    pub steps: u64,
    /// Switchings of the sliding variable: sign changes counted with a
    /// hysteresis of 1 % of the boundary layer (`sigma` going from above
    /// `+eps/100` to below `-eps/100` or back), so that rounding-level
    /// wiggles around zero do not count (without it the count moved by 6 %
    /// when the design changed by one ulp).
    pub sigma_sign_changes: u64,
    /// Steps at which the servo ran at its rate limit.
    pub rate_limited_steps: u64,
    /// Control steps at which the loop held the last command because the
    /// autopilot could not form one (a singular input gain).
    pub held_commands: u64,
    /// Why the run was lost (`None` for a completed run).
    pub lost_reason: Option<LostReason>,
}

impl Metrics {
    /// The keys of the metrics JSON (`simulate --metrics`), in its order.
    pub const JSON_KEYS: [&'static str; 16] = [
        "law",
        "completed",
        "lost_at",
        "max_abs_theta_e_deg",
        "rms_theta_e_deg",
        "max_abs_q_e_deg_s",
        "itae_theta_e",
        "max_abs_delta_deg",
        "max_abs_alpha_deg",
        "tv_delta_c_deg",
        "held_steps",
        "steps",
        "sigma_sign_changes",
        "rate_limited_steps",
        "held_commands",
        "lost_reason",
    ];

    /// The CSV columns of [`Metrics::csv_fields`].
    pub const CSV_COLUMNS: [&'static str; 11] = [
        "completed",
        "lost_at_s",
        "max_abs_theta_e_deg",
        "rms_theta_e_deg",
        "max_abs_q_e_deg_s",
        "itae_theta_e_rad_s2",
        "max_abs_delta_deg",
        "max_abs_alpha_deg",
        "tv_delta_c_deg",
        "held_steps",
        "lost_reason",
    ];

    /// The float metrics, in the order of [`Metrics::CSV_COLUMNS`] (the
    /// third to the ninth column).
    pub fn floats(&self) -> [f64; 7] {
        [
            self.max_abs_theta_e_deg,
            self.rms_theta_e_deg,
            self.max_abs_q_e_deg_s,
            self.itae_theta_e,
            self.max_abs_delta_deg,
            self.max_abs_alpha_deg,
            self.tv_delta_c_deg,
        ]
    }

    /// The metrics as CSV fields (no newline), floats in shortest round-trip form, and
    /// empty `lost_at` and `lost_reason` for a completed run.
    pub fn csv_fields(&self) -> String {
        let lost = self.lost_at.map(crate::output::number).unwrap_or_default();
        let mut s = format!("{},{lost},", self.completed);
        crate::output::push_row(&mut s, &self.floats());
        s.pop();
        // A count is written as an integer.
        s.push_str(&format!(",{},", self.held_steps));
        s.push_str(self.lost_reason.map_or("", LostReason::name));
        s
    }
}

/// The running metrics of the runs in the lanes of `T`, each lane its own
/// run's, bit for bit (every branch of the scalar bookkeeping is a select;
/// counts are whole numbers in `T`, exact below 2^53).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Accumulator<T: Real> {
    max_te: T,
    sum_te2: T,
    max_qe: T,
    itae: T,
    max_delta: T,
    max_alpha: T,
    tv: T,
    last_dc: T,
    last_side: T,
    band: T,
    sign_changes: T,
    steps: T,
    rate_limited: T,
    theta_e_max: T,
    alpha_max: T,
    alpha_speed: T,
    last_t: T,
}

impl<T: Real> Accumulator<T> {
    pub(crate) fn new(loss: &Loss, layer: f64) -> Self {
        let z = T::zero();
        let c = T::from_f64;
        Self {
            max_te: z,
            sum_te2: z,
            max_qe: z,
            itae: z,
            max_delta: z,
            max_alpha: z,
            tv: z,
            last_dc: z,
            last_side: z,
            band: c(0.01 * layer),
            sign_changes: z,
            steps: z,
            rate_limited: z,
            theta_e_max: c(loss.theta_e_max_deg.to_radians()),
            alpha_max: c(loss.alpha_max_deg.to_radians()),
            alpha_speed: c(loss.alpha_min_speed),
            last_t: z,
        }
    }

    /// Lane `i`'s accumulator.
    pub(crate) fn lane(&self, i: usize) -> Accumulator<f64> {
        let l = |v: T| v.lane(i);
        Accumulator {
            max_te: l(self.max_te),
            sum_te2: l(self.sum_te2),
            max_qe: l(self.max_qe),
            itae: l(self.itae),
            max_delta: l(self.max_delta),
            max_alpha: l(self.max_alpha),
            tv: l(self.tv),
            last_dc: l(self.last_dc),
            last_side: l(self.last_side),
            band: l(self.band),
            sign_changes: l(self.sign_changes),
            steps: l(self.steps),
            rate_limited: l(self.rate_limited),
            theta_e_max: l(self.theta_e_max),
            alpha_max: l(self.alpha_max),
            alpha_speed: l(self.alpha_speed),
            last_t: l(self.last_t),
        }
    }

    /// Where the observation is beyond the loss thresholds: `(|theta_e|,
    /// |alpha| above the loss speed)`; `theta_e` is tested first.
    #[inline(always)]
    pub(crate) fn beyond(&self, o: &Observation<T>) -> (T::Mask, T::Mask) {
        let theta = o.theta_e.abs().gt(self.theta_e_max);
        let alpha = o.speed.gt(self.alpha_speed).and(o.alpha.abs().gt(self.alpha_max));
        (theta, alpha)
    }

    /// A bound of the running sums after a step with command `delta_c`
    /// (finite when each of them will be): the total variation's increment
    /// is `|delta_c - last|`; those of the other sums are bounded by the
    /// loss thresholds, checked before they are added.
    #[inline(always)]
    pub(crate) fn sums_after(&self, delta_c: T) -> T {
        self.tv + (delta_c - self.last_dc).abs() + self.itae + self.sum_te2
    }

    /// Adds the observation to the lanes of `live`.
    #[inline(always)]
    pub(crate) fn add(&mut self, o: &Observation<T>, h: f64, live: T::Mask) {
        let zero = T::zero();
        let one = T::one();
        // The values are finite here (checked before): a plain compare is
        // the maximum, without f64::max's NaN handling.
        let up = |m: &mut T, v: T, when: T::Mask| *m = T::select(when.and(v.gt(*m)), v, *m);
        let keep = |m: &mut T, v: T| *m = T::select(live, v, *m);
        up(&mut self.max_te, o.theta_e.abs(), live);
        let v = self.sum_te2 + o.theta_e * o.theta_e;
        keep(&mut self.sum_te2, v);
        up(&mut self.max_qe, o.q_e.abs(), live);
        let v = self.itae + T::from_f64(o.t) * o.theta_e.abs() * T::from_f64(h);
        keep(&mut self.itae, v);
        up(&mut self.max_delta, o.delta.abs(), live);
        up(
            &mut self.max_alpha,
            o.alpha.abs(),
            live.and(o.speed.gt(self.alpha_speed)),
        );
        // The first step has no predecessor: its increment is zero.
        let last = T::select(self.steps.le(zero), o.delta_c, self.last_dc);
        let v = self.tv + (o.delta_c - last).abs();
        keep(&mut self.tv, v);
        keep(&mut self.last_dc, o.delta_c);
        let outside = live.and(o.sigma.abs().gt(self.band));
        let side = T::select(o.sigma.gt(zero), one, -one);
        let switched = outside
            .and(self.last_side.lt(zero).or(self.last_side.gt(zero)))
            .and(side.lt(self.last_side).or(self.last_side.lt(side)));
        self.sign_changes = T::select(switched, self.sign_changes + one, self.sign_changes);
        self.last_side = T::select(outside, side, self.last_side);
        self.rate_limited = T::select(
            live.and(o.rate_limited),
            self.rate_limited + one,
            self.rate_limited,
        );
        let v = self.steps + one;
        keep(&mut self.steps, v);
        keep(&mut self.last_t, T::from_f64(o.t));
    }
}

impl Accumulator<f64> {
    pub(crate) fn finish(
        &self,
        law: Autopilot,
        lost: Option<(f64, LostReason)>,
        held: u64,
        held_commands: u64,
    ) -> Metrics {
        let n = self.steps.max(1.0);
        let mut m = Metrics {
            law,
            completed: lost.is_none(),
            lost_at: lost.map(|l| l.0),
            lost_reason: lost.map(|l| l.1),
            max_abs_theta_e_deg: self.max_te.to_degrees(),
            rms_theta_e_deg: (self.sum_te2 / n).sqrt().to_degrees(),
            max_abs_q_e_deg_s: self.max_qe.to_degrees(),
            itae_theta_e: self.itae,
            max_abs_delta_deg: self.max_delta.to_degrees(),
            max_abs_alpha_deg: self.max_alpha.to_degrees(),
            tv_delta_c_deg: self.tv.to_degrees(),
            held_steps: held,
            held_commands,
            steps: self.steps as u64,
            sigma_sign_changes: self.sign_changes as u64,
            rate_limited_steps: self.rate_limited as u64,
        };
        // The per-step test keeps the sums finite; a metric can still
        // overflow in its conversion to degrees: then the run is lost too.
        if m.completed && !m.floats().iter().all(|v| v.is_finite()) {
            m.completed = false;
            m.lost_at = Some(self.last_t);
            m.lost_reason = Some(LostReason::NonFinite);
        }
        m
    }
}
