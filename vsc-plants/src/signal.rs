//! Disturbance and test signals: sums of windowed pulses.
//!
//! A [`Signal`] is the sum of up to [`Signal::CAPACITY`] [`Pulse`]s, each
//! zero outside its window `[start, end)`:
//!
//! | pulse | value inside its window |
//! |---|---|
//! | [`Pulse::Step`] | `value` |
//! | [`Pulse::Gust`] | `peak (1 - cos(2 pi (t - start) / duration)) / 2` over `[start, start + duration)` |
//! | [`Pulse::Sine`] | `amplitude sin(2 pi (t - start) / period)` |
//!
//! The launch vehicle's unmatched disturbances (the paper's Figure 3) are two
//! such signals: `f11` a step plus a gust, `f12` a step plus a sine. A
//! signal is `Copy` and evaluates without allocation.

/// One windowed pulse.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Pulse {
    /// Nothing.
    #[default]
    Zero,
    /// `value` on `[start, end)`.
    Step {
        /// Amplitude.
        value: f64,
        /// Start, s.
        start: f64,
        /// End, s (infinite for a step that stays).
        end: f64,
    },
    /// A `1 - cos` gust of height `peak` on `[start, start + duration)`.
    Gust {
        /// Peak.
        peak: f64,
        /// Start, s.
        start: f64,
        /// Duration, s.
        duration: f64,
    },
    /// `amplitude sin(2 pi (t - start) / period)` on `[start, end)`.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Start (zero phase), s.
        start: f64,
        /// Period, s.
        period: f64,
        /// End, s (infinite for none).
        end: f64,
    },
}

impl Pulse {
    /// A step of `value` from `start` on, for ever.
    pub fn step_from(value: f64, start: f64) -> Self {
        Pulse::Step {
            value,
            start,
            end: f64::INFINITY,
        }
    }

    /// `amplitude sin(omega (t - start))` from `start` on, for ever.
    pub fn sine_from(amplitude: f64, omega: f64, start: f64) -> Self {
        Pulse::Sine {
            amplitude,
            start,
            period: 2.0 * core::f64::consts::PI / omega,
            end: f64::INFINITY,
        }
    }

    /// Value at `t`.
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        use core::f64::consts::PI;
        match *self {
            Pulse::Zero => 0.0,
            Pulse::Step { value, start, end } => {
                if t >= start && t < end {
                    value
                } else {
                    0.0
                }
            }
            Pulse::Gust {
                peak,
                start,
                duration,
            } => {
                if t >= start && t < start + duration {
                    peak * 0.5 * (1.0 - (2.0 * PI * (t - start) / duration).cos())
                } else {
                    0.0
                }
            }
            Pulse::Sine {
                amplitude,
                start,
                period,
                end,
            } => {
                if t >= start && t < end {
                    amplitude * (2.0 * PI * (t - start) / period).sin()
                } else {
                    0.0
                }
            }
        }
    }

    /// The instants where the pulse starts or ends (finite ones only;
    /// `None` where there is none).
    pub fn switch_times(&self) -> [Option<f64>; 2] {
        let fin = |t: f64| t.is_finite().then_some(t);
        match *self {
            Pulse::Zero => [None, None],
            Pulse::Step { start, end, .. } | Pulse::Sine { start, end, .. } => [fin(start), fin(end)],
            Pulse::Gust { start, duration, .. } => [fin(start), fin(start + duration)],
        }
    }
}

/// A sum of up to [`Signal::CAPACITY`] pulses.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Signal {
    pulses: [Pulse; Signal::CAPACITY],
}

impl Signal {
    /// The largest number of pulses in one signal.
    pub const CAPACITY: usize = 4;

    /// The zero signal.
    pub fn zero() -> Self {
        Self::default()
    }

    /// The sum of `pulses` (at most [`Signal::CAPACITY`]; `None` for more).
    pub fn sum(pulses: &[Pulse]) -> Option<Self> {
        if pulses.len() > Self::CAPACITY {
            return None;
        }
        let mut s = Self::default();
        s.pulses[..pulses.len()].copy_from_slice(pulses);
        Some(s)
    }

    /// One pulse.
    pub fn pulse(p: Pulse) -> Self {
        let mut s = Self::default();
        s.pulses[0] = p;
        s
    }

    /// The pulses (unused slots are [`Pulse::Zero`]).
    pub fn pulses(&self) -> &[Pulse; Signal::CAPACITY] {
        &self.pulses
    }

    /// Value at `t`: the pulses added in order.
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        let mut v = 0.0;
        for p in &self.pulses {
            v += p.at(t);
        }
        v
    }
}
