//! What is compiled and what is dispatched: the one place that decides
//! which copies of a flight a build holds and which one a CPU flies.
//!
//! A flight is generic code, inlined into one loop per closed-loop type;
//! each copy of that loop for another vector unit costs its whole build
//! again. So the framework compiles exactly these, and every front end
//! (the study's campaigns and sweeps, the Python module) flies through
//! them:
//!
//! | flight | copies (release, x86-64, `std`) | picked by |
//! |---|---|---|
//! | one flight, `f64` ([`simulate`](super::simulate)) | baseline, AVX2 | [`simulate_unit`] |
//! | [`LANES`] flights in the lanes of one register ([`on_lanes_unit`]) | AVX2, AVX-512 | [`lanes_unit`] |
//!
//! What each copy buys was measured on the launch-vehicle study
//! (docs/performance.md): the AVX2 copy of the scalar flight 16 % fewer
//! instructions a step (three-operand forms, not width); the lanes on AVX2
//! about 3x the scalar flight's throughput, on AVX-512 a fifth faster again.
//! A baseline (SSE2) copy of the lanes would buy a CPU without AVX2 1.4x
//! the scalar flight's throughput (4.0 s against 5.7 s for 1000 runs) for
//! about a tenth of the study's release build: such a CPU (or a cap below
//! AVX2) flies the runs one by one in the scalar flight instead
//! ([`on_lanes_unit`] returns `None`), with the same bytes.
//! Fewer lanes than [`LANES`] (a short group, or a caller that asks for 4)
//! fly in the same loop with their spare lanes holding copies, whose
//! results are dropped: lanes are independent, so each lane's bytes are
//! its own flight's whatever the others hold.
//!
//! Builds with debug assertions, without `std`, or off x86-64 hold only
//! the baseline copies, the lanes' too ([`VECTOR_CLONES`]), so that the
//! tests do not compile every flight again for each unit. The copies are the same
//! source: IEEE add, multiply, divide and square root are exact per lane
//! and Rust fuses no multiply-add, so every copy gives the same bits.
//! [`DISPATCH_ENV`] caps the unit, for every flight of a process.

/// The lane count of the framework's flights in lanes: eight `f64`, one
/// AVX-512 register or two AVX2 ones ([`on_lanes_unit`]).
pub const LANES: usize = 8;

/// The lane count to fly many runs in when the caller does not choose:
/// [`LANES`] in an optimised build, 1 (one run at a time) in a build with
/// debug assertions. The lanes pay only where they are optimised: in the
/// dev profile of the tests (opt-level 1, no loop vectoriser, the lanes
/// kept on the stack) a campaign flew 2.5x (DSM) to 4x (CSM) slower in 8
/// lanes than one by one, measured on this project's machine
/// (docs/performance.md). Every lane count gives the same bytes, so the
/// choice is one of speed only.
pub const fn best_lanes() -> usize {
    if cfg!(debug_assertions) {
        1
    } else {
        LANES
    }
}

/// Whether this build holds the vector copies of the flights (AVX2 for the
/// scalar flight, AVX2 and AVX-512 for the lanes, which then have no
/// baseline copy): release builds with `std` on x86-64 do; a build with
/// debug assertions (the dev profile of the tests) flies the baseline
/// copies only.
pub const VECTOR_CLONES: bool = cfg!(all(
    feature = "std",
    target_arch = "x86_64",
    not(debug_assertions)
));

/// The environment variable that caps [`vector_unit`]: `baseline` keeps
/// every dispatched loop ([`simulate`](super::simulate)'s, and a caller's such as a campaign's
/// lanes) on its baseline x86-64 copy, `avx2` at most on AVX2 (to compare,
/// or to profile on a tool that does not decode an extension), `avx512` (or
/// the variable unset, or empty) no cap. Read once a process; any other
/// value is refused by [`check_dispatch_env`], which every front end calls
/// before it flies.
pub const DISPATCH_ENV: &str = "VSC_DISPATCH";

/// An x86-64 vector extension a loop can be dispatched to at run time,
/// narrowest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum VectorUnit {
    /// The baseline (SSE2) code.
    Baseline,
    /// AVX2.
    Avx2,
    /// AVX-512 (foundation).
    Avx512,
}

/// What [`DISPATCH_ENV`] takes, as a field error says it (every front end
/// refuses another value with these words).
pub const DISPATCH_VALUES: &str =
    "one of baseline, avx2, avx512 (the environment variable unset or empty: the widest unit of this CPU)";

/// An environment variable holding a value it does not take.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the environment variable {var} = {value:?}: must be one of {} (or unset, or empty: no cap)", .accepted.join(", "))]
pub struct EnvValueError {
    /// The variable.
    pub var: &'static str,
    /// Its value (lossy UTF-8), as given.
    pub value: alloc::string::String,
    /// The values it takes.
    pub accepted: &'static [&'static str],
}

impl VectorUnit {
    /// Every unit, narrowest first.
    pub const ALL: [VectorUnit; 3] = [VectorUnit::Baseline, VectorUnit::Avx2, VectorUnit::Avx512];

    /// The names the dispatch variables take, narrowest first.
    pub const NAMES: [&'static str; 3] = [Self::ALL[0].name(), Self::ALL[1].name(), Self::ALL[2].name()];

    /// The unit's name in the dispatch variables (`baseline`, `avx2`,
    /// `avx512`).
    pub const fn name(self) -> &'static str {
        match self {
            VectorUnit::Baseline => "baseline",
            VectorUnit::Avx2 => "avx2",
            VectorUnit::Avx512 => "avx512",
        }
    }

    /// The widest unit the environment variable `var` allows: `baseline`,
    /// `avx2` or `avx512` (exactly, in lower case), or no cap
    /// ([`VectorUnit::Avx512`]) when it is unset or empty.
    ///
    /// # Errors
    /// [`EnvValueError`] for any other value, naming the variable and the
    /// values it takes: a cap that is not understood is never ignored.
    #[cfg(feature = "std")]
    pub fn cap_from_env(var: &'static str) -> Result<VectorUnit, EnvValueError> {
        let Some(v) = std::env::var_os(var) else {
            return Ok(VectorUnit::Avx512);
        };
        if v.is_empty() {
            return Ok(VectorUnit::Avx512);
        }
        Self::ALL
            .into_iter()
            .find(|u| v == u.name())
            .ok_or_else(|| EnvValueError {
                var,
                value: v.to_string_lossy().into_owned(),
                accepted: &Self::NAMES,
            })
    }
}

/// Checks [`DISPATCH_ENV`]: what a front end calls before it flies, so that
/// a value it does not take is refused instead of ignored.
///
/// # Errors
/// As [`VectorUnit::cap_from_env`].
#[cfg(feature = "std")]
pub fn check_dispatch_env() -> Result<(), EnvValueError> {
    VectorUnit::cap_from_env(DISPATCH_ENV).map(|_| ())
}

/// The widest [`VectorUnit`] of this CPU that a dispatched loop may use,
/// capped by [`DISPATCH_ENV`], found at the first call (a value that
/// [`check_dispatch_env`] refuses keeps the baseline: the one copy that is
/// always safe). Always [`VectorUnit::Baseline`] in builds that hold no
/// vector copies: with debug assertions, without `std`, or off x86-64.
pub fn vector_unit() -> VectorUnit {
    #[cfg(all(feature = "std", target_arch = "x86_64", not(debug_assertions)))]
    {
        static UNIT: std::sync::OnceLock<VectorUnit> = std::sync::OnceLock::new();
        *UNIT.get_or_init(|| {
            let cap = VectorUnit::cap_from_env(DISPATCH_ENV).unwrap_or(VectorUnit::Baseline);
            let cpu = if std::arch::is_x86_feature_detected!("avx512f") {
                VectorUnit::Avx512
            } else if std::arch::is_x86_feature_detected!("avx2") {
                VectorUnit::Avx2
            } else {
                VectorUnit::Baseline
            };
            cpu.min(cap)
        })
    }
    #[cfg(not(all(feature = "std", target_arch = "x86_64", not(debug_assertions))))]
    VectorUnit::Baseline
}

/// Which copy of the loop [`simulate`](super::simulate) flies on this CPU:
/// [`VectorUnit::Avx2`] or [`VectorUnit::Baseline`] (see [the AVX2
/// clone](super::simulate#the-avx2-clone)).
pub fn simulate_unit() -> VectorUnit {
    if vector_unit() >= VectorUnit::Avx2 {
        VectorUnit::Avx2
    } else {
        VectorUnit::Baseline
    }
}

/// The code a flight runs on: the copy compiled for a vector unit, or, for
/// flights in lanes on a CPU this build holds no copy of the lanes for, the
/// scalar flight, one run at a time (with the same bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FlightCode {
    /// The copy compiled for this unit.
    Vector(VectorUnit),
    /// No copy of the lanes for this CPU: the runs fly one by one.
    Scalar,
}

impl FlightCode {
    /// Its name in the tools' reports: `baseline`, `avx2`, `avx512f` (the
    /// target feature) or `scalar`.
    pub const fn name(self) -> &'static str {
        match self {
            FlightCode::Vector(VectorUnit::Baseline) => "baseline",
            FlightCode::Vector(VectorUnit::Avx2) => "avx2",
            FlightCode::Vector(VectorUnit::Avx512) => "avx512f",
            FlightCode::Scalar => "scalar",
        }
    }
}

impl core::fmt::Display for FlightCode {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// Which copy of a flight in [`LANES`] lanes [`on_lanes_unit`] flies on
/// this CPU: AVX-512, AVX2, the baseline (the one copy of a build without
/// [`VECTOR_CLONES`]) or [`FlightCode::Scalar`] (a build with the clones on
/// a CPU, or under a [`DISPATCH_ENV`] cap, below AVX2: no copy of the
/// lanes, the runs fly one by one in the scalar flight).
pub fn lanes_unit() -> FlightCode {
    match vector_unit() {
        VectorUnit::Baseline if VECTOR_CLONES => FlightCode::Scalar,
        unit => FlightCode::Vector(unit),
    }
}

/// Calls `f`, a flight in [`LANES`] lanes inlined into it, from the copy of
/// this function compiled for the widest unit of this CPU
/// ([`lanes_unit`]), so that the flight's lane arithmetic is compiled for
/// that unit; without [`VECTOR_CLONES`], `f` itself.
///
/// `None` (and `f` not called) where this build holds no copy of the lanes
/// for this CPU: with [`VECTOR_CLONES`], on a unit below AVX2 (the CPU's,
/// or a cap of [`DISPATCH_ENV`]). The caller then flies its runs one by
/// one in its scalar flight, which gives the same bytes (see the
/// [module](self) for why the copy is not built).
///
/// Every call of it compiles `f` once for each vector unit: call it from
/// one place for each flight type (a function that is not inlined, holding
/// the only call of the flight), never from each caller that groups runs.
#[inline(always)]
pub fn on_lanes_unit<R>(f: impl FnOnce() -> R) -> Option<R> {
    #[cfg(all(feature = "std", target_arch = "x86_64", not(debug_assertions)))]
    {
        match vector_unit() {
            // SAFETY: the CPU has the extension (detected at run time).
            VectorUnit::Avx512 => Some(unsafe { avx512(f) }),
            // SAFETY: as above.
            VectorUnit::Avx2 => Some(unsafe { avx2(f) }),
            VectorUnit::Baseline => None,
        }
    }
    #[cfg(not(all(feature = "std", target_arch = "x86_64", not(debug_assertions))))]
    Some(f())
}

/// `f()` compiled for AVX2 (see [`on_lanes_unit`]).
#[cfg(all(feature = "std", target_arch = "x86_64", not(debug_assertions)))]
#[target_feature(enable = "avx2")]
fn avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// `f()` compiled for AVX-512 (see [`on_lanes_unit`]).
#[cfg(all(feature = "std", target_arch = "x86_64", not(debug_assertions)))]
#[target_feature(enable = "avx512f")]
fn avx512<R>(f: impl FnOnce() -> R) -> R {
    f()
}
