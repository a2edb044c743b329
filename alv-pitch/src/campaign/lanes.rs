//! The lane counts a campaign flies in, and the vector extension each is
//! dispatched to on this CPU.

use vsc_core::sim::VectorUnit;

use crate::error::{InputError, Param};

/// The lane counts a campaign can fly in: 1 (the scalar flight), 4 or 8.
pub const LANE_COUNTS: [usize; 3] = [1, 4, 8];

/// The best lane count for this CPU: 8 where the lanes run on a vector
/// unit ([`dispatch`] names AVX2 or AVX-512), 4 on the baseline code.
/// Measured on this project's machine (docs/campaigns.md), 1000 DSM runs on
/// 2 threads: 8 lanes 1.01 s on AVX-512 and 1.30 s on AVX2, 4 lanes 1.56 s,
/// the scalar flight 4.3 s; in the baseline (SSE2) code 4 lanes 2.3 s and
/// 8 lanes 3.4 s.
pub fn best_lanes() -> usize {
    if dispatch(8) == "baseline" {
        4
    } else {
        8
    }
}

/// The environment variable that, set to `baseline`, keeps the lanes on the
/// baseline x86-64 code, and set to `avx2`, at most on AVX2 (to compare, or
/// to profile under valgrind, which does not decode AVX-512); `avx512`,
/// empty or unset, no cap. It caps the lanes only; the framework's
/// [`vsc_core::sim::DISPATCH_ENV`] caps the lanes and the scalar flight.
/// Any other value of either is refused by [`check_environment`].
pub const DISPATCH_ENV: &str = "ALV_PITCH_DISPATCH";

/// Whether this build holds the vector clones of the campaign's lane groups
/// (AVX2 for 4 and 8 lanes, AVX-512 for 8): release builds do; a build with
/// debug assertions (the dev profile of the tests and the figures) flies
/// its lanes in the baseline code only. The clones are the same source
/// compiled for wider units, which without fast-math gives the same bytes
/// (IEEE add, multiply, divide and square root are exact per lane, and Rust
/// fuses no multiply-add); compiling them again at opt-level 1 for the tests
/// cost a third of the library's build (docs/performance.md).
pub const VECTOR_CLONES: bool = cfg!(all(target_arch = "x86_64", not(debug_assertions)));

/// The vector extension a flight in `lanes` lanes is dispatched to on this
/// CPU (`"avx512f"`, `"avx2"` or `"baseline"`; see [`DISPATCH_ENV`] and
/// [`VECTOR_CLONES`]): AVX-512 for 8 lanes, AVX2 for 4 and 8. The scalar
/// flight (1 lane) is the framework's [`vsc_core::sim::simulate`], which
/// dispatches by itself ([`vsc_core::sim::simulate_unit`]). The CPU's
/// extensions come from [`vsc_core::sim::vector_unit`]; both it and
/// [`DISPATCH_ENV`] are read once a process.
pub fn dispatch(lanes: usize) -> &'static str {
    match (unit(), lanes) {
        (_, 0..4) => vsc_core::sim::simulate_unit(),
        (VectorUnit::Avx512, 8..) => "avx512f",
        (VectorUnit::Avx512 | VectorUnit::Avx2, _) => "avx2",
        _ => "baseline",
    }
}

/// The framework's [`vsc_core::sim::vector_unit`], capped by this crate's
/// [`DISPATCH_ENV`] (read at the first call).
fn unit() -> VectorUnit {
    static CAP: std::sync::OnceLock<VectorUnit> = std::sync::OnceLock::new();
    let cap = *CAP.get_or_init(|| VectorUnit::cap_from_env(DISPATCH_ENV).unwrap_or(VectorUnit::Baseline));
    vsc_core::sim::vector_unit().min(cap)
}

/// Calls `f`, a flight in `L` lanes inlined into it, from a copy of this
/// function compiled for the widest vector unit [`dispatch`] names for `L`
/// lanes (AVX-512 for 8 lanes only: 4 lanes do not fill its registers), so
/// that the flight's lane arithmetic is compiled for that unit; in a build
/// without [`VECTOR_CLONES`], `f` itself. The campaign's groups and the
/// sweeps in lanes call their flights through it.
#[inline(always)]
pub(crate) fn on_vector_unit<const L: usize, R>(f: impl FnOnce() -> R) -> R {
    #[cfg(all(target_arch = "x86_64", not(debug_assertions)))]
    {
        let unit = dispatch(L);
        if L >= 8 && unit == "avx512f" {
            // SAFETY: the CPU has the extension (detected at run time).
            return unsafe { avx512(f) };
        }
        if unit == "avx2" {
            // SAFETY: as above.
            return unsafe { avx2(f) };
        }
    }
    f()
}

/// `f()` compiled for AVX2 (see [`on_vector_unit`]).
#[cfg(all(target_arch = "x86_64", not(debug_assertions)))]
#[target_feature(enable = "avx2")]
fn avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// `f()` compiled for AVX-512 (see [`on_vector_unit`]).
#[cfg(all(target_arch = "x86_64", not(debug_assertions)))]
#[target_feature(enable = "avx512f")]
fn avx512<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// The variable by which rayon sizes a pool of one thread per core.
pub const RAYON_ENV: &str = "RAYON_NUM_THREADS";

/// Checks the environment variables that cap the dispatch of this crate's
/// flights ([`DISPATCH_ENV`], [`vsc_core::sim::DISPATCH_ENV`]) and that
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
    for var in [vsc_core::sim::DISPATCH_ENV, DISPATCH_ENV] {
        VectorUnit::cap_from_env(var).map_err(|e| dispatch_refused(&e))?;
    }
    Ok(())
}

/// A dispatch variable's refused value as the field error every front end
/// gives, naming the variable and the values it takes.
pub fn dispatch_refused(e: &vsc_core::sim::EnvValueError) -> InputError {
    InputError::text_field(
        crate::error::Name::key(e.var),
        &e.value,
        "one of baseline, avx2, avx512 (the environment variable unset or empty: the widest unit of this CPU)",
    )
}

/// Checks the lanes asked for.
///
/// # Errors
/// [`InputError::Field`] naming [`Param::Lanes`].
pub fn check_lanes(lanes: usize) -> Result<(), InputError> {
    if lanes == 0 || LANE_COUNTS.contains(&lanes) {
        Ok(())
    } else {
        Err(InputError::count(
            Param::Lanes,
            lanes as u64,
            "1, 4 or 8 (0: the best for this CPU)",
        ))
    }
}
