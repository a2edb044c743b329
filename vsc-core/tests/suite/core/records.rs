//! Recordings and dispatch: a recording's channels and CSV, the dispatch
//! cap and the names of the code a flight runs on, and poles given in
//! conjugate pairs.

use super::*;

#[test]
fn a_recording_takes_your_channel_names_and_writes_csv_that_reads_back_exactly() {
    use vsc_core::sim::{ChannelCount, Recorder};
    let mut r = Recorder::new(["t", "x0", "u0"], 2);
    r.push(&[0.0, 0.1, -0.0]);
    r.push(&[0.5, 1.0 / 3.0, f64::INFINITY]);
    assert_eq!(
        r.clone().renamed(["t_s", "x1_m"]).unwrap_err(),
        ChannelCount {
            given: 2,
            channels: 3
        }
    );
    let r = r.renamed(["t_s", "x1_m", "u_N"]).unwrap();
    assert_eq!(r.channel("x1_m").unwrap(), vec![0.1, 1.0 / 3.0]);
    let csv = r.to_csv();
    assert_eq!(csv.lines().next(), Some("t_s,x1_m,u_N"));
    assert_eq!(csv.lines().nth(1), Some("0.0,0.1,0.0"), "no negative zero");
    // Every value reads back to the same bits.
    let back: Vec<f64> = csv
        .lines()
        .nth(2)
        .unwrap()
        .split(',')
        .map(|f| f.parse().unwrap())
        .collect();
    assert_eq!(back, [0.5, 1.0 / 3.0, f64::INFINITY]);
}

#[test]
fn channels_are_dropped_from_every_row_in_order() {
    use vsc_core::sim::Recorder;
    let mut r = Recorder::new(["t", "x0", "x1", "x2", "u0"], 3);
    for k in 0..3 {
        let k = k as f64;
        r.push(&[k, 10.0 + k, 20.0 + k, 30.0 + k, 40.0 + k]);
    }
    let mut all = r.clone();
    all.retain_channels(|_, _| true);
    assert_eq!(all, r, "keeping every channel changes nothing");
    // By index and by name, as a block's idle states are dropped.
    r.retain_channels(|j, name| j != 1 && name != "x2");
    assert_eq!(r.names(), ["t", "x1", "u0"]);
    assert_eq!(r.len(), 3);
    assert_eq!(r.row(0), [0.0, 20.0, 40.0]);
    assert_eq!(r.row(2), [2.0, 22.0, 42.0]);
    assert_eq!(r.channel("u0").unwrap(), vec![40.0, 41.0, 42.0]);
    let mut none = r.clone();
    none.retain_channels(|_, _| false);
    assert!(none.names().is_empty() && none.is_empty());
}

/// A dispatch cap is one of its names, exactly; unset or empty is no cap;
/// anything else is an error naming the variable and the names.
#[test]
fn a_dispatch_cap_is_read_exactly_or_refused() {
    use vsc_core::sim::VectorUnit;
    // A variable of this test's own: the process environment is shared.
    let var = "VSC_CORE_TEST_DISPATCH_CAP";
    std::env::remove_var(var);
    assert_eq!(VectorUnit::cap_from_env(var), Ok(VectorUnit::Avx512));
    for (v, unit) in [
        ("", VectorUnit::Avx512),
        ("baseline", VectorUnit::Baseline),
        ("avx2", VectorUnit::Avx2),
        ("avx512", VectorUnit::Avx512),
    ] {
        std::env::set_var(var, v);
        assert_eq!(VectorUnit::cap_from_env(var), Ok(unit), "{v:?}");
        if !v.is_empty() {
            assert_eq!(unit.name(), v);
        }
    }
    for v in ["AVX2", "Baseline", " avx2", "avx", "avx512f"] {
        std::env::set_var(var, v);
        let e = VectorUnit::cap_from_env(var).unwrap_err();
        assert_eq!((e.var, e.value.as_str()), (var, v));
        let text = e.to_string();
        assert!(
            text.contains(var) && text.contains("baseline, avx2, avx512"),
            "{text}"
        );
    }
    std::env::remove_var(var);
}

/// The code a flight runs on is named in reports as the target feature
/// (`avx512f`, not the cap's `avx512`), or `scalar`; the scalar flight's
/// copy is never AVX-512 and the lanes' agree with the vector unit.
#[test]
fn the_code_a_flight_runs_on_is_named_by_its_target_feature() {
    use vsc_core::sim::{lanes_unit, simulate_unit, vector_unit, FlightCode, VectorUnit, VECTOR_CLONES};
    let names: Vec<String> = [
        FlightCode::Vector(VectorUnit::Baseline),
        FlightCode::Vector(VectorUnit::Avx2),
        FlightCode::Vector(VectorUnit::Avx512),
        FlightCode::Scalar,
    ]
    .iter()
    .map(|c| c.to_string())
    .collect();
    assert_eq!(names, ["baseline", "avx2", "avx512f", "scalar"]);
    assert!(simulate_unit() <= VectorUnit::Avx2);
    assert_eq!(
        simulate_unit() == VectorUnit::Avx2,
        vector_unit() >= VectorUnit::Avx2
    );
    match lanes_unit() {
        FlightCode::Scalar => assert!(VECTOR_CLONES && vector_unit() == VectorUnit::Baseline),
        FlightCode::Vector(u) => assert_eq!(u, vector_unit()),
    }
}

/// A set of poles is real only in conjugate pairs: each complex pole
/// without its conjugate is refused by name, a paired set (any order, real
/// poles among them) gives the product of its factors.
#[test]
fn poles_must_come_in_conjugate_pairs() {
    use vsc_core::design::real_polynomial;
    let c = |re: f64, im: f64| Complex::new(re, im);
    let p = real_polynomial(&[c(-1.0, 2.0), c(-3.0, 0.0), c(-1.0, -2.0)]).unwrap();
    // (s + 3)(s^2 + 2 s + 5) = s^3 + 5 s^2 + 11 s + 15
    assert_eq!(p.coeffs(), &[15.0, 11.0, 5.0, 1.0]);
    for bad in [
        vec![c(-1.0, 2.0), c(-2.0, 0.0)],
        vec![c(-1.0, 2.0), c(-1.0, 2.0)],
        vec![c(-1.0, 2.0), c(-1.0, -2.0), c(-5.0, 1.0), c(-5.0, 1.0)],
        vec![c(-1.0, 2.0), c(-1.0 + 1e-3, -2.0)],
    ] {
        match real_polynomial(&bad) {
            Err(DesignError::Unpaired { im, .. }) => assert!(im != 0.0),
            other => panic!("{bad:?}: {other:?}"),
        }
    }
    // Rounding of a computed pair is a pair.
    let z = c(-0.7, 1.3);
    let w = c(-0.7 * (1.0 + 1e-14), -1.3);
    assert!(real_polynomial(&[z, w]).is_ok());
}
