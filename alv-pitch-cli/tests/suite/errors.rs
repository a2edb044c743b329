//! Typed bad-input errors: the library names its parameters (never a
//! command-line option), carries the values at fault as data, and a front
//! end spells the parameters its own way (`named_by`).

use alv_pitch::error::{chain, Allowed, Name, Param, Refusal, Value};
use alv_pitch::{analysis, Autopilot, InputError, Scenario, Study};
use alv_pitch_cli::campaign::{check_arguments, parse_shard, set_param, Campaign, LaneCount, Shard};

fn campaign(runs: usize, [k, n]: [usize; 2]) -> Campaign {
    Campaign {
        laws: vec![Autopilot::Dsm],
        runs,
        seed: 1,
        shard: Shard::new(k, n).expect("a shard"),
    }
}

/// Errors of library calls made with bad arguments, each with the
/// parameter it must name.
fn library_errors() -> Vec<(InputError, Param)> {
    let study = Study::new(Scenario::default()).expect("the default study");
    let horizon = study.nominal().horizon();
    vec![
        (LaneCount::new(3).unwrap_err(), Param::Lanes),
        (check_arguments(&campaign(0, [1, 1]), 1).unwrap_err(), Param::Runs),
        (parse_shard("3/2").unwrap_err(), Param::Shard),
        (parse_shard("0/2").unwrap_err(), Param::Shard),
        (
            check_arguments(&campaign(4, [1, 8]), 1).unwrap_err(),
            Param::Shard,
        ),
        (
            check_arguments(&campaign(4, [1, 1]), 1 << 20).unwrap_err(),
            Param::Threads,
        ),
        (parse_shard("3/x").unwrap_err(), Param::Shard),
        (
            analysis::analyse(&study, Autopilot::Dsm, &[horizon + 1.0]).unwrap_err(),
            Param::At,
        ),
        (
            alv_pitch_cli::sweep::scenarios(
                &Scenario::default(),
                "dsm.wn",
                &vec![1.0; 10_001],
                Autopilot::Dsm,
            )
            .unwrap_err(),
            Param::Values,
        ),
        (
            alv_pitch_cli::sweep::scenarios(&Scenario::default(), "csm.k", &[1.0], Autopilot::Dsm)
                .unwrap_err(),
            Param::SweepParam,
        ),
        (
            alv_pitch_cli::sweep::scenarios(
                &Scenario::default(),
                "dispersions.mass_rel",
                &[0.1],
                Autopilot::Dsm,
            )
            .unwrap_err(),
            Param::SweepParam,
        ),
        (
            set_param(&Scenario::default(), "dsm.nothing", 1.0).unwrap_err(),
            Param::SweepParam,
        ),
        (Scenario::default().with_set("dsm.wn").unwrap_err(), Param::Set),
        (
            Scenario::default().with_set("dsm.wn=1\n2").unwrap_err(),
            Param::Set,
        ),
        (
            Scenario::default().with_set("dsm.nothing=1").unwrap_err(),
            Param::Set,
        ),
    ]
}

#[test]
fn library_errors_name_their_parameter_and_no_option() {
    for (e, p) in library_errors() {
        let text = chain(&e);
        assert_eq!(e.name(), Some(&Name::Param(p)), "{text}");
        assert!(!text.contains("--"), "a library error names an option: {text}");
        assert!(
            text.starts_with(p.name()),
            "{text} does not start with {}",
            p.name()
        );
    }
}

#[test]
fn a_front_end_spells_each_parameter_its_own_way_and_only_those() {
    let flag = |p: Param| match p {
        Param::Lanes => "--lanes",
        Param::At => "--every",
        _ => "--other",
    };
    let e = LaneCount::new(3).unwrap_err().named_by(&flag);
    assert_eq!(
        chain(&e),
        "--lanes = 3: must be 1, 4 or 8 (0: the best for this CPU)"
    );
    // The instant of an analysis is named as the front end gave it: here
    // by a spacing (analyze --every), not as --at.
    let study = Study::new(Scenario::default()).unwrap();
    let h = study.nominal().horizon();
    let e = analysis::analyse(&study, Autopilot::Csm, &[h + 1.0])
        .unwrap_err()
        .named_by(&flag);
    assert!(chain(&e).starts_with(&format!(
        "--every = {:?}: must be an instant of the flight",
        h + 1.0
    )));
    // A scenario field keeps its name; a field set through a parameter
    // shows the parameter's spelling beside it.
    let e = set_param(&Scenario::default(), "dsm.wn", -1.0).unwrap_err();
    assert_eq!(e.name(), Some(&Name::Through("dsm.wn".into(), Param::Values)));
    let e = e.named_by(&|_| "--values");
    assert!(
        chain(&e).starts_with("dsm.wn (--values) = -1.0: must be in [0.1, 200.0] rad/s"),
        "{}",
        chain(&e)
    );
    let e = Scenario::default()
        .with_set("servo.tau=0")
        .and_then(|s| s.validate().map(|()| s))
        .unwrap_err();
    assert_eq!(e.named_by(&flag).name(), Some(&Name::key("servo.tau")));
}

#[test]
fn the_values_at_fault_are_data() {
    match check_arguments(&campaign(4, [1, 1]), 1 << 20).unwrap_err() {
        InputError::Field {
            value: Value::Count(n),
            allowed:
                Allowed::Bound {
                    bound: Value::Count(max),
                    ..
                },
            ..
        } => {
            assert_eq!(n, 1 << 20);
            assert!(max < n);
        }
        e => panic!("not a counted field: {e:?}"),
    }
    let mut sc = Scenario::default();
    sc.dsm.wn = 500.0;
    match sc.validate().unwrap_err() {
        InputError::Field {
            field,
            value: Value::Number(v),
            allowed: Allowed::Within { lo, hi, unit },
        } => {
            assert!(field.is_key("dsm.wn"));
            assert_eq!((v, lo, hi, unit), (500.0, 0.1, 200.0, "rad/s"));
        }
        e => panic!("not dsm.wn's range: {e:?}"),
    }
    let reason = |e: InputError| match e {
        InputError::Option { reason, .. } => *reason,
        e => panic!("not an option: {e:?}"),
    };
    match reason(Scenario::default().with_set("dsm.nothing=1").unwrap_err()) {
        Refusal::NoKey { key, keys, here, .. } => {
            assert_eq!((key.as_str(), here.as_str()), ("nothing", "dsm"));
            assert!(keys.iter().any(|k| k == "wn"), "{keys:?}");
        }
        e => panic!("not an unknown key: {e:?}"),
    }
    match reason(
        alv_pitch_cli::sweep::scenarios(&Scenario::default(), "csm.k", &[1.0], Autopilot::Dsm).unwrap_err(),
    ) {
        Refusal::OtherAutopilot { param, law } => {
            assert_eq!((param.as_str(), law), ("csm.k", Autopilot::Dsm))
        }
        e => panic!("not the other autopilot: {e:?}"),
    }
}
