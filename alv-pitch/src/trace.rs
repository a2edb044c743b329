//! The trace of a flight: its channels, each with its unit, defined once.
//!
//! [`Channel`] is the one definition: its order is the order of the columns
//! of `trace.csv` and of a [`Run`](crate::study::Run)'s recorder, its
//! [`Channel::column`] the column's name with its unit as a suffix
//! (`theta_e_rad`, `q_rad_s`, `f12_rad_s2`, as every other CSV of the tool),
//! its [`Channel::unit`] the unit as written in docs/outputs.md. The flight
//! writes a row through [`TraceRow`], by channel, never by position; the
//! analysis names its loop states by the same columns.

use vsc_core::sim::Recorder;

use crate::study::Autopilot;

/// One channel of the trace. The first [`Channel::COMMON`] are recorded for
/// both laws, the last five for the DSM only.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Time, s.
    T,
    /// Commanded attitude `theta_c`, rad.
    ThetaC,
    /// Attitude `theta`, rad.
    Theta,
    /// Commanded pitch rate `q_c`, rad/s.
    QC,
    /// Pitch rate `q`, rad/s.
    Q,
    /// Measured pitch rate `q_m` (the gyro's output), rad/s.
    QM,
    /// Normal velocity `v_z`, m/s.
    Vz,
    /// Angle of attack `v_z / V`, rad.
    Alpha,
    /// Nozzle deflection `delta`, rad.
    Delta,
    /// Its command `delta_c`, rad.
    DeltaC,
    /// Attitude error `theta_c - theta`, rad.
    ThetaE,
    /// Rate error `q_c - q_m`, rad/s.
    QE,
    /// The sliding variable with the paper's sign: rad/s for the CSM's `S`,
    /// rad for the DSM's `Im`.
    Sigma,
    /// Disturbance `f11` of the `v_z` equation, m/s^2.
    F11,
    /// Disturbance `f12` of the `q` equation, rad/s^2.
    F12,
    /// `W(s)`'s index `a1`, rad/rad (DSM only).
    A1,
    /// `W(s)`'s index `a2`, 1/s (DSM only).
    A2,
    /// `W(s)`'s index `a3`, 1/s^2 (DSM only).
    A3,
    /// `W(s)`'s index `b2`, 1/s (DSM only).
    B2,
    /// The free pole `p` of the design, 1/s (DSM only).
    P,
}

impl Channel {
    /// Every channel, in column order.
    pub const ALL: [Channel; 20] = [
        Channel::T,
        Channel::ThetaC,
        Channel::Theta,
        Channel::QC,
        Channel::Q,
        Channel::QM,
        Channel::Vz,
        Channel::Alpha,
        Channel::Delta,
        Channel::DeltaC,
        Channel::ThetaE,
        Channel::QE,
        Channel::Sigma,
        Channel::F11,
        Channel::F12,
        Channel::A1,
        Channel::A2,
        Channel::A3,
        Channel::B2,
        Channel::P,
    ];

    /// The number of channels both laws record (the DSM adds five).
    pub const COMMON: usize = 15;

    /// The channels recorded for `law`, in column order.
    pub fn of(law: Autopilot) -> &'static [Channel] {
        match law {
            Autopilot::Csm => &Self::ALL[..Self::COMMON],
            Autopilot::Dsm => &Self::ALL,
        }
    }

    /// The column of this channel in a trace of either law.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The quantity's name, without its unit (`theta_e`).
    pub const fn quantity(self) -> &'static str {
        match self {
            Channel::T => "t",
            Channel::ThetaC => "theta_c",
            Channel::Theta => "theta",
            Channel::QC => "q_c",
            Channel::Q => "q",
            Channel::QM => "q_m",
            Channel::Vz => "v_z",
            Channel::Alpha => "alpha",
            Channel::Delta => "delta",
            Channel::DeltaC => "delta_c",
            Channel::ThetaE => "theta_e",
            Channel::QE => "q_e",
            Channel::Sigma => "sigma",
            Channel::F11 => "f11",
            Channel::F12 => "f12",
            Channel::A1 => "a1",
            Channel::A2 => "a2",
            Channel::A3 => "a3",
            Channel::B2 => "b2",
            Channel::P => "p",
        }
    }

    /// The unit of this channel under `law` (only `sigma`'s differs), as
    /// docs/outputs.md writes it; `rad/rad` for the dimensionless `a1`.
    pub const fn unit(self, law: Autopilot) -> &'static str {
        match self {
            Channel::T => "s",
            Channel::ThetaC
            | Channel::Theta
            | Channel::Alpha
            | Channel::Delta
            | Channel::DeltaC
            | Channel::ThetaE => "rad",
            Channel::QC | Channel::Q | Channel::QM | Channel::QE => "rad/s",
            Channel::Vz => "m/s",
            Channel::Sigma => match law {
                Autopilot::Csm => "rad/s",
                Autopilot::Dsm => "rad",
            },
            Channel::F11 => "m/s^2",
            Channel::F12 => "rad/s^2",
            Channel::A1 => "rad/rad",
            Channel::A2 | Channel::B2 | Channel::P => "1/s",
            Channel::A3 => "1/s^2",
        }
    }

    /// The column's name: the quantity with its unit as a suffix, written as
    /// every CSV of the tool writes units (`/` and `^` dropped, `1/s` as
    /// `1_s`): `theta_e_rad`, `q_rad_s`, `f12_rad_s2`, `a3_1_s2`, `a1` (a
    /// ratio has no suffix).
    pub const fn column(self, law: Autopilot) -> &'static str {
        match (self, law) {
            (Channel::T, _) => "t_s",
            (Channel::ThetaC, _) => "theta_c_rad",
            (Channel::Theta, _) => "theta_rad",
            (Channel::QC, _) => "q_c_rad_s",
            (Channel::Q, _) => "q_rad_s",
            (Channel::QM, _) => "q_m_rad_s",
            (Channel::Vz, _) => "v_z_m_s",
            (Channel::Alpha, _) => "alpha_rad",
            (Channel::Delta, _) => "delta_rad",
            (Channel::DeltaC, _) => "delta_c_rad",
            (Channel::ThetaE, _) => "theta_e_rad",
            (Channel::QE, _) => "q_e_rad_s",
            (Channel::Sigma, Autopilot::Csm) => "sigma_rad_s",
            (Channel::Sigma, Autopilot::Dsm) => "sigma_rad",
            (Channel::F11, _) => "f11_m_s2",
            (Channel::F12, _) => "f12_rad_s2",
            (Channel::A1, _) => "a1",
            (Channel::A2, _) => "a2_1_s",
            (Channel::A3, _) => "a3_1_s2",
            (Channel::B2, _) => "b2_1_s",
            (Channel::P, _) => "p_1_s",
        }
    }

    /// This channel's values in the trace `trace` of a flight of `law`
    /// (`None` when the trace does not hold it: a CSM trace has no `a1`).
    pub fn read(self, trace: &Recorder, law: Autopilot) -> Option<Vec<f64>> {
        trace.channel(self.column(law))
    }
}

/// The names of the trace columns of a law, with units (the header of
/// `trace.csv`).
pub fn trace_columns(law: Autopilot) -> Vec<&'static str> {
    Channel::of(law).iter().map(|c| c.column(law)).collect()
}

/// One row of the trace, written by channel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceRow {
    values: [f64; 20],
}

impl TraceRow {
    /// Sets `channel` to `v`.
    #[inline(always)]
    pub fn set(&mut self, channel: Channel, v: f64) {
        self.values[channel.index()] = v;
    }

    /// The row as recorded for `law`: the values of [`Channel::of`]`(law)`.
    pub fn of(&self, law: Autopilot) -> &[f64] {
        &self.values[..Channel::of(law).len()]
    }
}
