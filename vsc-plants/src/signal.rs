//! Disturbance and test signals: sums of windowed pulses.
//!
//! A [`Signal`] is the sum of up to [`Signal::CAPACITY`] [`Pulse`]s, each
//! zero outside its window `[start, end)`:
//!
//! | pulse | value inside its window |
//! |---|---|
//! | [`Pulse::Step`] | `value` |
//! | [`Pulse::Gust`] | `(peak / 2) (1 - cos(2 pi (t - start) / duration))` over `[start, start + duration)` |
//! | [`Pulse::Sine`] | `amplitude sin(2 pi (t - start) / period)` |
//!
//! The launch vehicle's unmatched disturbances (the paper's Figure 3) are two
//! such signals: `f11` a step plus a gust, `f12` a step plus a sine. A
//! signal is `Copy` and evaluates without allocation or division (the
//! angular frequencies are computed once, and a signal is zero without
//! looking at its pulses outside the hull of their windows). A
//! [`SignalLanes`] evaluates `L` signals in the lanes of one flight.

use vsc_core::scalar::{each, LaneMask, Lanes, Mask, Real};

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
    #[inline(always)]
    pub fn at(&self, t: f64) -> f64 {
        Window::of(self).at(t)
    }

    /// The window `[start, end)` (s) in which the pulse acts: `None` for
    /// [`Pulse::Zero`], a zero amplitude or an empty window.
    pub fn window(&self) -> Option<(f64, f64)> {
        let (amplitude, start, end) = match *self {
            Pulse::Zero => return None,
            Pulse::Step { value, start, end } => (value, start, end),
            Pulse::Gust {
                peak,
                start,
                duration,
            } => (peak, start, start + duration),
            Pulse::Sine {
                amplitude,
                start,
                end,
                ..
            } => (amplitude, start, end),
        };
        (amplitude != 0.0 && end > start).then_some((start, end))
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

/// A pulse in the uniform form the evaluation uses: a window `[start, end)`
/// and a shape, with the angular frequency precomputed (no division per
/// evaluation).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Window {
    start: f64,
    end: f64,
    amplitude: f64,
    omega: f64,
    shape: Shape,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Shape {
    Constant,
    OneMinusCos,
    Sine,
}

impl Window {
    /// A window that is never open.
    const CLOSED: Window = Window {
        start: f64::INFINITY,
        end: f64::INFINITY,
        amplitude: 0.0,
        omega: 0.0,
        shape: Shape::Constant,
    };

    fn of(p: &Pulse) -> Self {
        use core::f64::consts::PI;
        match *p {
            Pulse::Zero => Self::CLOSED,
            Pulse::Step { value, start, end } => Window {
                start,
                end,
                amplitude: value,
                omega: 0.0,
                shape: Shape::Constant,
            },
            Pulse::Gust {
                peak,
                start,
                duration,
            } => Window {
                start,
                end: start + duration,
                amplitude: 0.5 * peak,
                omega: 2.0 * PI / duration,
                shape: Shape::OneMinusCos,
            },
            Pulse::Sine {
                amplitude,
                start,
                period,
                end,
            } => Window {
                start,
                end,
                amplitude,
                omega: 2.0 * PI / period,
                shape: Shape::Sine,
            },
        }
    }

    #[inline(always)]
    fn at(&self, t: f64) -> f64 {
        if t >= self.start && t < self.end {
            match self.shape_at(t) {
                None => self.amplitude,
                Some(f) => self.amplitude * f,
            }
        } else {
            0.0
        }
    }

    /// The window's shape at `t` (inside it), without its amplitude: `None`
    /// for a constant, whose value is its amplitude, not a product.
    #[inline(always)]
    fn shape_at(&self, t: f64) -> Option<f64> {
        let phase = (t - self.start) * self.omega;
        match self.shape {
            Shape::Constant => None,
            Shape::OneMinusCos => Some(1.0 - phase.cos()),
            Shape::Sine => Some(phase.sin()),
        }
    }

    /// Whether `o` is this window but for its amplitude (bit for bit).
    fn same_but_amplitude(&self, o: &Window) -> bool {
        self.start.to_bits() == o.start.to_bits()
            && self.end.to_bits() == o.end.to_bits()
            && self.omega.to_bits() == o.omega.to_bits()
            && self.shape == o.shape
    }
}

/// A sum of up to [`Signal::CAPACITY`] pulses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signal {
    pulses: [Pulse; Signal::CAPACITY],
    windows: [Window; Signal::CAPACITY],
    len: usize,
    /// The hull `[first start, last end)` of the windows: zero outside.
    hull: (f64, f64),
}

impl Default for Signal {
    fn default() -> Self {
        Self::zero()
    }
}

impl Signal {
    /// The largest number of pulses in one signal.
    pub const CAPACITY: usize = 4;

    /// The zero signal.
    pub fn zero() -> Self {
        Self {
            pulses: [Pulse::Zero; Self::CAPACITY],
            windows: [Window::CLOSED; Self::CAPACITY],
            len: 0,
            hull: (f64::INFINITY, f64::INFINITY),
        }
    }

    /// The sum of `pulses` (at most [`Signal::CAPACITY`]; `None` for more).
    pub fn sum(pulses: &[Pulse]) -> Option<Self> {
        if pulses.len() > Self::CAPACITY {
            return None;
        }
        let mut s = Self::zero();
        s.pulses[..pulses.len()].copy_from_slice(pulses);
        s.len = pulses.len();
        for (w, p) in s.windows.iter_mut().zip(pulses) {
            *w = Window::of(p);
        }
        let open = s.windows.iter().filter(|w| w.start < w.end);
        let lo = open.clone().map(|w| w.start).fold(f64::INFINITY, f64::min);
        let hi = open.map(|w| w.end).fold(f64::NEG_INFINITY, f64::max);
        s.hull = if lo < hi {
            (lo, hi)
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        Some(s)
    }

    /// One pulse.
    pub fn pulse(p: Pulse) -> Self {
        let mut s = Self::zero();
        s.pulses[0] = p;
        s.windows[0] = Window::of(&p);
        s.len = 1;
        let w = s.windows[0];
        if w.start < w.end {
            s.hull = (w.start, w.end);
        }
        s
    }

    /// The pulses.
    pub fn pulses(&self) -> &[Pulse] {
        &self.pulses[..self.len.min(Self::CAPACITY)]
    }

    /// Value at `t`: the pulses added in order.
    #[inline(always)]
    pub fn at(&self, t: f64) -> f64 {
        if !(t >= self.hull.0 && t < self.hull.1) {
            return 0.0;
        }
        let w = &self.windows;
        match self.len {
            0 => 0.0,
            1 => w[0].at(t),
            2 => w[0].at(t) + w[1].at(t),
            3 => w[0].at(t) + w[1].at(t) + w[2].at(t),
            _ => w[0].at(t) + w[1].at(t) + w[2].at(t) + w[3].at(t),
        }
    }
}

/// `L` signals packed for evaluation in the lanes of one flight (the
/// disturbances of a campaign's runs): [`SignalLanes::at`] is bit for bit
/// `[signals[0].at(t), ..., signals[L - 1].at(t)]`, but
///
/// - outside the hull of every lane's windows it is zeros after one test;
/// - the `k`-th windows of the lanes are compared, opened and scaled in
///   lanes (vector compares and blends), from arrays packed once;
/// - a `sin` or `cos` is taken only for the lanes whose window is open at
///   `t`, and once for all where the lanes' `k`-th windows are the same but
///   for their amplitudes (the same phase, so the same `sin`: a campaign's
///   `f12`, whose dispersions scale its amplitudes only).
///
/// Evaluated lane by lane, a campaign's `f11` (its gust shifted run by
/// run) was a call a lane at every stage: 17.7 % of an 8-lane CSM
/// campaign's instructions (docs/performance.md, "The disturbances in
/// lanes").
#[derive(Clone, Copy, Debug)]
pub struct SignalLanes<const L: usize> {
    signals: [Signal; L],
    windows: [WindowLanes<L>; Signal::CAPACITY],
    /// The largest pulse count of the lanes.
    len: usize,
    /// The hull of the lanes' hulls: every lane is zero outside.
    hull: (f64, f64),
}

/// The `k`-th windows of `L` signals, packed.
#[derive(Clone, Copy, Debug)]
struct WindowLanes<const L: usize> {
    start: Lanes<L>,
    end: Lanes<L>,
    amplitude: Lanes<L>,
    /// Whether lane `i` has a `k`-th pulse (its value is added).
    present: LaneMask<L>,
    shape: ShapeLanes,
}

/// How the lanes' `k`-th windows take their shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ShapeLanes {
    /// Every lane's is a constant: no shape to take.
    Constant,
    /// The same window in every lane but for the amplitude: one `sin` or
    /// `cos` for all.
    Shared,
    /// Each open lane takes its own.
    PerLane,
}

impl<const L: usize> SignalLanes<L> {
    /// Packs `signals`, lane `i` evaluating `signals[i]`.
    pub fn pack(signals: [Signal; L]) -> Self {
        let len = signals
            .iter()
            .map(|s| s.len.min(Signal::CAPACITY))
            .max()
            .unwrap_or(0);
        let windows = core::array::from_fn(|k| {
            let windows: [Window; L] = core::array::from_fn(|i| signals[i].windows[k]);
            let shape = if windows.iter().all(|w| w.shape == Shape::Constant) {
                ShapeLanes::Constant
            } else if windows.iter().all(|w| windows[0].same_but_amplitude(w)) {
                ShapeLanes::Shared
            } else {
                ShapeLanes::PerLane
            };
            WindowLanes {
                start: Lanes(windows.map(|w| w.start)),
                end: Lanes(windows.map(|w| w.end)),
                amplitude: Lanes(windows.map(|w| w.amplitude)),
                present: LaneMask::new(core::array::from_fn(|i| k < signals[i].len)),
                shape,
            }
        });
        let open = signals.iter().filter(|s| s.hull.0 < s.hull.1);
        let lo = open.clone().map(|s| s.hull.0).fold(f64::INFINITY, f64::min);
        let hi = open.map(|s| s.hull.1).fold(f64::NEG_INFINITY, f64::max);
        Self {
            signals,
            windows,
            len,
            hull: if lo < hi {
                (lo, hi)
            } else {
                (f64::INFINITY, f64::INFINITY)
            },
        }
    }

    /// The signals, lane by lane.
    pub fn signals(&self) -> &[Signal; L] {
        &self.signals
    }

    /// The lanes' values at `t`: bit for bit each signal's [`Signal::at`]
    /// (the same phases, products and sums in the same order; a lane's
    /// missing pulses are not added, so a `-0` stays `-0`).
    #[inline(always)]
    pub fn at(&self, t: f64) -> [f64; L] {
        let zero = Lanes::splat(0.0);
        if !(t >= self.hull.0 && t < self.hull.1) {
            return zero.0;
        }
        // In lanes of f64 and their masks, which stay in vector registers
        // (arrays of `bool` cost a pack and an unpack at every use).
        let at = Lanes::<L>::splat(t);
        let mut out = zero;
        for (k, w) in self.windows[..self.len].iter().enumerate() {
            let open = at.ge(w.start).and(at.lt(w.end));
            let v = match w.shape {
                // `Window::at` of a constant: its amplitude inside.
                ShapeLanes::Constant => Lanes::select(open, w.amplitude, zero),
                // One window for all lanes: all open or all closed.
                ShapeLanes::Shared if open.lane(0) => match self.signals[0].windows[k].shape_at(t) {
                    None => w.amplitude,
                    Some(f) => w.amplitude * Lanes::splat(f),
                },
                ShapeLanes::Shared => zero,
                ShapeLanes::PerLane if open.any() => Lanes(each(|i| self.signals[i].windows[k].at(t))),
                ShapeLanes::PerLane => zero,
            };
            out = if k == 0 {
                v
            } else {
                Lanes::select(w.present, out + v, out)
            };
        }
        out.0
    }
}
