//! The lane counts a campaign flies in, and the vector extension each is
//! dispatched to on this CPU.

use crate::error::{InputError, Param};

/// The lane counts a campaign can be asked to fly in: 1 (the scalar
/// flight), 4 or 8. Both 4 and 8 fly in the framework's one flight in
/// [`LANES`] lanes (`vsc_core::sim::dispatch`): a group of 4 fills its
/// spare lanes with copies of its last run, whose results are dropped, so
/// that the bytes are the same and the build holds one lane flight, not
/// two. (Four lanes of their own were faster than eight only in the
/// baseline code: 3.1 s against 4.1 s for 1000 DSM runs; that copy was
/// given up, docs/performance.md. A release build has no baseline copy of
/// the lanes at all: a CPU without AVX2 flies them one by one.)
pub const LANE_COUNTS: [usize; 3] = [1, 4, 8];

/// The lanes of the framework's flight in lanes (8).
pub use vsc_core::sim::LANES;

/// The code a flight runs on ([`dispatch`]).
pub use vsc_core::sim::FlightCode;

/// The best lane count for this build and CPU: the framework's
/// [`vsc_core::sim::best_lanes`], [`LANES`] in an optimised build and 1 in
/// a build with debug assertions. Measured on this project's machine
/// (docs/performance.md, "What a release build costs"), 1000 DSM runs on 2
/// threads: 8 lanes 1.4 s on AVX-512 and 1.8 s on AVX2, the scalar flight
/// 5.7 s (which a release build on a CPU without AVX2 flies for every lane
/// count: it holds no baseline copy of the lanes, which took 4.0 s).
pub use vsc_core::sim::best_lanes;

/// The variable that capped the lanes alone before the dispatch became the
/// framework's: now refused by [`check_environment`] when set, naming
/// [`vsc_core::sim::DISPATCH_ENV`] (the same values), so that a script
/// that sets it is told instead of silently ignored.
pub const RETIRED_DISPATCH_ENV: &str = "ALV_PITCH_DISPATCH";

/// Whether this build holds the vector clones of the flights (the
/// framework's [`vsc_core::sim::VECTOR_CLONES`]): release builds do; a
/// build with debug assertions (the dev profile of the tests and the
/// figures) flies the baseline code only.
pub use vsc_core::sim::VECTOR_CLONES;

/// The code a flight in `lanes` lanes runs on on this CPU: the scalar
/// flight (1 lane) on [`vsc_core::sim::simulate_unit`]'s copy, 4 or 8 lanes
/// the framework's flight in [`LANES`] lanes, [`vsc_core::sim::lanes_unit`]
/// ([`FlightCode::Scalar`]: no copy of the lanes for this CPU, the runs fly
/// one by one; the DSM of the rate reading always does). Both read the CPU
/// and [`vsc_core::sim::DISPATCH_ENV`] once a process.
pub fn dispatch(lanes: usize) -> FlightCode {
    if lanes < 4 {
        FlightCode::Vector(vsc_core::sim::simulate_unit())
    } else {
        vsc_core::sim::lanes_unit()
    }
}

/// The variable by which rayon sizes a pool of one thread per core.
pub const RAYON_ENV: &str = "RAYON_NUM_THREADS";

/// Checks the environment variable that caps the dispatch of the flights
/// ([`vsc_core::sim::DISPATCH_ENV`]; [`RETIRED_DISPATCH_ENV`] is refused
/// when set) and the one that
/// size its pools of "one per core" ([`RAYON_ENV`], at most
/// [`MAX_THREADS`](super::MAX_THREADS) as `--threads`): every front
/// end calls it before it flies, so that a value they do not take is
/// refused, naming the variable and the values it takes, never ignored.
///
/// # Errors
/// [`InputError::Field`] naming the variable.
pub fn check_environment() -> Result<(), InputError> {
    // rayon sizes a pool of "one per core" (`--threads 0`) by this variable
    // when it is set, and ignores it without a word when it does not parse.
    if let Some(v) = std::env::var_os(RAYON_ENV).filter(|v| !v.is_empty()) {
        let n = v.to_str().and_then(|s| s.parse::<usize>().ok());
        if n.is_none_or(|n| n > super::MAX_THREADS) {
            return Err(InputError::text_field(
                crate::error::Name::key(RAYON_ENV),
                &v.to_string_lossy(),
                "a whole number from 0 to 256, the threads of a pool of \"one per core\" (the environment variable unset, empty or 0: one per core)",
            ));
        }
    }
    if let Some(v) = std::env::var_os(RETIRED_DISPATCH_ENV).filter(|v| !v.is_empty()) {
        return Err(InputError::text_field(
            crate::error::Name::key(RETIRED_DISPATCH_ENV),
            &v.to_string_lossy(),
            "unset: the dispatch of every flight is capped by VSC_DISPATCH now (the same values: baseline, avx2, avx512)",
        ));
    }
    vsc_core::sim::check_dispatch_env().map_err(|e| dispatch_refused(&e))?;
    Ok(())
}

/// A dispatch variable's refused value as the field error every front end
/// gives, naming the variable and the values it takes.
pub fn dispatch_refused(e: &vsc_core::sim::EnvValueError) -> InputError {
    InputError::text_field(
        crate::error::Name::key(e.var),
        &e.value,
        vsc_core::sim::DISPATCH_VALUES,
    )
}

/// How many runs a campaign or a sweep flies at once in the lanes of one
/// register: one of [`LANE_COUNTS`], or the best for this build and CPU.
/// [`LaneCount::new`] is the one check of a count, so a flight is never
/// handed one it does not fly. The bytes of every output are the same for
/// every count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LaneCount {
    /// [`best_lanes`]: [`LANES`] in an optimised build, 1 in a build with
    /// debug assertions.
    #[default]
    Best,
    /// One by one: the scalar flight.
    One,
    /// Four at a time, in the flight in [`LANES`] lanes with the spare
    /// lanes filled by copies of the group's last run (their results
    /// dropped).
    Four,
    /// Eight at a time.
    Eight,
}

impl LaneCount {
    /// The count `lanes`: 1, 4 or 8, or 0 for [`LaneCount::Best`].
    ///
    /// # Errors
    /// [`InputError::Field`] naming [`Param::Lanes`] for any other count.
    pub fn new(lanes: usize) -> Result<Self, InputError> {
        match lanes {
            0 => Ok(LaneCount::Best),
            1 => Ok(LaneCount::One),
            4 => Ok(LaneCount::Four),
            8 => Ok(LaneCount::Eight),
            _ => Err(InputError::count(
                Param::Lanes,
                lanes as u64,
                "1, 4 or 8 (0: the best for this CPU)",
            )),
        }
    }

    /// The runs flown at once: 1, 4 or 8 ([`best_lanes`] for
    /// [`LaneCount::Best`]).
    pub fn get(self) -> usize {
        match self {
            LaneCount::Best => best_lanes(),
            LaneCount::One => 1,
            LaneCount::Four => 4,
            LaneCount::Eight => 8,
        }
    }
}
