//! What the commands share: reading the scenario, checking outputs and
//! options, writing text.

use std::path::{Path, PathBuf};

use alv_pitch::error::{Error, Name, Param, Refusal};
use alv_pitch::{Autopilot, InputError, Scenario};
use alv_pitch_cli::output::{absolute, read_input, Destination, FileKind};

use super::args::ScenarioArgs;

/// The largest scenario file read, bytes (the commented default is about
/// 5 kB; a table of a thousand points is about 40 kB).
pub(super) const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// The scenario of a command: the defaults, the `--scenario` file over
/// them, then each `--set` in order. Not validated here: the library
/// validates it once, where it enters ([`Study::new`](alv_pitch::Study::new),
/// or [`set_param`](alv_pitch::campaign::set_param) for each value of a
/// sweep), after the command's own options (`--wn`, `--dt`, ...) are
/// applied, so that an option given in place of a file's value is the one
/// checked.
pub(super) fn load(args: &ScenarioArgs) -> Result<Scenario, Error> {
    let mut sc = match &args.scenario {
        None => Scenario::default(),
        Some(p) => {
            let text = read_input("scenario", p, MAX_SCENARIO_BYTES)?;
            Scenario::parse_toml_named(&text, &alv_pitch::error::shown(p))?
        }
    };
    for s in &args.set {
        sc = sc.with_set(s)?;
    }
    Ok(sc)
}

/// Refuses the option `name` unless `v` is finite and `ok`.
pub(super) fn finite_arg(name: Name, v: f64, ok: bool, allowed: &'static str) -> Result<(), Error> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(InputError::field(name, v, allowed).into())
    }
}

/// How the command line spells a parameter of the library: its option
/// (the shards of a merge are the command's arguments).
pub(super) fn flag(p: Param) -> &'static str {
    match p {
        Param::At => "--at",
        Param::Autopilot => "--law",
        Param::Runs => "--runs",
        Param::Shard => "--shard",
        Param::Threads => "--threads",
        Param::Lanes => "--lanes",
        Param::SweepParam => "--param",
        Param::Values => "--values",
        Param::Out => "--out",
        Param::Shards => "merge",
        Param::Set => "--set",
        Param::Force => "--force",
        Param::Every => "--every",
    }
}

/// `d` in ms with three significant digits.
pub(super) fn ms(d: std::time::Duration) -> String {
    let v = d.as_secs_f64() * 1e3;
    if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// Refuses an output that would overwrite, or replace the directory of,
/// the scenario file the command reads.
pub(super) fn not_the_scenario(
    cli_scenario: &Option<PathBuf>,
    option: &'static str,
    out: &Path,
) -> Result<(), Error> {
    if let Some(sc) = cli_scenario {
        let (o, s) = (absolute(out), absolute(sc));
        if s == o || s.starts_with(&o) {
            return Err(InputError::option(
                Name::Flag(option),
                Refusal::IsScenario {
                    out: out.to_path_buf(),
                    scenario: sc.clone(),
                },
            )
            .into());
        }
    }
    Ok(())
}

/// Checks the single-file outputs of a command, `(destination, kind,
/// option)`, before any work: no two name the same destination (standard
/// output counts as one), none is or holds the scenario file, and each can
/// take a file of its kind (an existing file is replaced only when it is
/// one, or with `force`).
pub(super) fn check_outputs(
    scenario: &Option<PathBuf>,
    outputs: &[(&Destination, FileKind, &'static str)],
    force: bool,
) -> Result<(), Error> {
    for (i, &(a, _, first)) in outputs.iter().enumerate() {
        for &(b, _, second) in &outputs[i + 1..] {
            let same = match (a, b) {
                (Destination::Stdout, Destination::Stdout) => true,
                (Destination::File(x), Destination::File(y)) => absolute(x) == absolute(y),
                _ => false,
            };
            if same {
                return Err(InputError::option(
                    Name::Flag(second),
                    Refusal::SameDestination {
                        first: Name::Flag(first),
                    },
                )
                .into());
            }
        }
    }
    for &(d, kind, option) in outputs {
        if let Destination::File(p) = d {
            not_the_scenario(scenario, option, p)?;
        }
        d.check(kind, force)?;
    }
    Ok(())
}

/// The TOML path of a `--set PATH=VALUE` (the whole text without `=`).
pub(super) fn set_path(assignment: &str) -> &str {
    assignment.split_once('=').map_or(assignment, |(p, _)| p).trim()
}

/// Refuses a `--set` whose table the command does not read (its value
/// would change nothing the command reports): `ignored` lists the tables
/// (`dispersions`, the other law's `csm`/`dsm`) and `why` says why.
pub(super) fn sets_apply(sc: &ScenarioArgs, ignored: &[&str], why: &'static str) -> Result<(), Error> {
    for s in &sc.set {
        let path = set_path(s);
        let table = path.split('.').next().unwrap_or("");
        if ignored.contains(&table) {
            return Err(InputError::option(
                Name::Flag("--set"),
                Refusal::ChangesNothing {
                    path: path.to_string(),
                    why,
                },
            )
            .into());
        }
    }
    Ok(())
}

/// The table of the other law than `law`.
pub(super) fn other_law(law: Autopilot) -> &'static str {
    match law {
        Autopilot::Csm => "dsm",
        Autopilot::Dsm => "csm",
    }
}

/// `e` with each scenario field that an option set named as that option
/// (`given`: the field's path and the option, for the options given), in
/// its causes too: a bad `--wn` is reported as `--wn`, not `dsm.wn`.
pub(super) fn as_options(e: InputError, given: &[(&str, &'static str)]) -> InputError {
    e.map_names(&|n| {
        let flag = given
            .iter()
            .find(|(path, _)| n.is_key(path))
            .map(|&(_, flag)| flag);
        flag.map_or(n, Name::Flag)
    })
}

/// Refuses an option that sets the scenario field `path` (`--wn` sets
/// `dsm.wn`) given together with a `--set` of that field: one of the two
/// would be dropped without a word.
pub(super) fn one_source(
    sc: &ScenarioArgs,
    path: &str,
    option: &'static str,
    given: bool,
) -> Result<(), Error> {
    let set_too = sc.set.iter().any(|s| set_path(s) == path);
    if given && set_too {
        return Err(InputError::option(
            Name::Flag(option),
            Refusal::SetTwice {
                path: path.to_string(),
                set: Name::Flag("--set"),
            },
        )
        .into());
    }
    Ok(())
}
