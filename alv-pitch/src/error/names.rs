//! What a bad-input error names, typed: the field or parameter
//! ([`Name`], [`Param`]), the value given ([`Value`]) and what is allowed
//! ([`Allowed`]).
//!
//! The library names its own parameters ([`Param`]: `runs`, `lanes`, the
//! analysis instant `at`); a front end says how its user spelt them: the
//! command-line tool as its options (`--runs`), the Python module as its
//! arguments, through [`InputError::named_by`](super::InputError::named_by).

use std::borrow::Cow;
use std::fmt;
use std::path::PathBuf;

/// What an input error is about.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Name {
    /// A scenario field by its TOML path (`dsm.wn`), or a field of a
    /// framework block by `Owner.field` (`Servo.tau`): an identifier, not
    /// a message.
    Key(Cow<'static, str>),
    /// A parameter of a library call, before a front end names it.
    Param(Param),
    /// A front end's spelling of a parameter: a command-line option
    /// (`--lanes`) or a Python argument (`lanes`).
    Flag(&'static str),
    /// A scenario field set through a parameter (`dsm.wn` through the
    /// sweep's values).
    Through(Cow<'static, str>, Param),
    /// A file or directory the user named.
    Path(PathBuf),
}

impl Name {
    /// A scenario field (or block field) by its path.
    pub fn key(path: impl Into<Cow<'static, str>>) -> Self {
        Name::Key(path.into())
    }

    /// This name as the front end `flag` spells parameters (a key or a
    /// path is kept).
    pub fn named_by(self, flag: &impl Fn(Param) -> &'static str) -> Self {
        match self {
            Name::Param(p) => Name::Flag(flag(p)),
            Name::Through(k, p) => Name::Key(format!("{k} ({})", flag(p)).into()),
            other => other,
        }
    }

    /// Whether this names the scenario field `path`.
    pub fn is_key(&self, path: &str) -> bool {
        matches!(self, Name::Key(k) if k == path)
    }
}

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Name::Key(k) => f.write_str(&super::clip(k, super::MAX_SHOWN)),
            Name::Param(p) => f.write_str(p.name()),
            Name::Flag(s) => f.write_str(s),
            Name::Through(k, p) => write!(f, "{} ({})", super::clip(k, super::MAX_SHOWN), p.name()),
            Name::Path(p) => f.write_str(&super::clip(&p.display().to_string(), super::MAX_SHOWN)),
        }
    }
}

impl From<Param> for Name {
    fn from(p: Param) -> Self {
        Name::Param(p)
    }
}

/// A parameter of the library's calls that a front end fills from its
/// user's input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Param {
    /// The instant of a frozen-time analysis or design, s.
    At,
    /// The autopilot(s) flown.
    Autopilot,
    /// The runs of a campaign.
    Runs,
    /// The shard `k/N` of a campaign.
    Shard,
    /// The worker threads.
    Threads,
    /// The runs flown side by side in SIMD lanes.
    Lanes,
    /// The scenario field a sweep varies.
    SweepParam,
    /// The values a sweep takes.
    Values,
    /// An output file or directory.
    Out,
    /// The shard directories a merge reads.
    Shards,
    /// A scenario assignment `PATH=VALUE`.
    Set,
    /// Replacing an existing output.
    Force,
}

impl Param {
    /// The library's name of the parameter (`at`, `runs`, `sweep_param`).
    pub fn name(self) -> &'static str {
        match self {
            Param::At => "at",
            Param::Autopilot => "law",
            Param::Runs => "runs",
            Param::Shard => "shard",
            Param::Threads => "threads",
            Param::Lanes => "lanes",
            Param::SweepParam => "sweep_param",
            Param::Values => "values",
            Param::Out => "out",
            Param::Shards => "shards",
            Param::Set => "set",
            Param::Force => "force",
        }
    }
}

/// The value an input error shows.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A number, shown in shortest round-trip form (`0.5`, `1e-9`).
    Number(f64),
    /// A count, shown as an integer.
    Count(u64),
    /// Text the user gave, clipped to [`MAX_SHOWN`](super::MAX_SHOWN)
    /// characters.
    Text(String),
}

impl Value {
    /// Text the user gave, clipped.
    pub fn text(s: &str) -> Self {
        Value::Text(super::clip(s, super::MAX_SHOWN))
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Number(v) => write!(f, "{v:?}"),
            Value::Count(n) => write!(f, "{n}"),
            Value::Text(s) => f.write_str(s),
        }
    }
}

/// What a field allows.
#[derive(Clone, Debug, PartialEq)]
pub enum Allowed {
    /// A domain in words (`a finite number > 0`).
    Text(&'static str),
    /// `in [lo, hi] unit`.
    Within {
        /// The least value.
        lo: f64,
        /// The largest value.
        hi: f64,
        /// The unit (empty for none).
        unit: &'static str,
    },
    /// `in (0, hi] unit`.
    PositiveTo {
        /// The largest value.
        hi: f64,
        /// The unit (empty for none).
        unit: &'static str,
    },
    /// A bound that depends on other inputs: `before`, the bound, `after`
    /// (`at most program.horizon / 10 = 12.0 s`).
    Bound {
        /// The words before the bound.
        before: &'static str,
        /// The bound.
        bound: Value,
        /// The words after it.
        after: &'static str,
    },
    /// A whole fraction of another field: `a whole fraction of {of} =
    /// {span} s (the nearest are .. and .. s)`.
    WholeFraction {
        /// The field divided.
        of: &'static str,
        /// Its value, s.
        span: f64,
        /// The two nearest steps that divide it, s.
        nearest: [f64; 2],
    },
    /// A matrix of `rows x cols` finite floats (`None`: any number).
    Matrix {
        /// Rows.
        rows: Option<usize>,
        /// Columns.
        cols: Option<usize>,
    },
}

impl Allowed {
    /// `before`, the number `bound`, `after`.
    pub fn bound(before: &'static str, bound: f64, after: &'static str) -> Self {
        Allowed::Bound {
            before,
            bound: Value::Number(bound),
            after,
        }
    }

    /// `before`, the count `n`, `after` (`3 entries, one per state of x1`).
    pub fn count(before: &'static str, n: u64, after: &'static str) -> Self {
        Allowed::Bound {
            before,
            bound: Value::Count(n),
            after,
        }
    }
}

impl fmt::Display for Allowed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let unit = |u: &str| {
            if u.is_empty() {
                String::new()
            } else {
                format!(" {u}")
            }
        };
        match self {
            Allowed::Text(s) => f.write_str(s),
            Allowed::Within { lo, hi, unit: u } => write!(f, "in [{lo:?}, {hi:?}]{}", unit(u)),
            Allowed::PositiveTo { hi, unit: u } => write!(f, "in (0, {hi:?}]{}", unit(u)),
            Allowed::Bound { before, bound, after } => write!(f, "{before}{bound}{after}"),
            Allowed::WholeFraction { of, span, nearest } => write!(
                f,
                "a whole fraction of {of} = {span:?} s (the nearest are {:?} and {:?} s)",
                nearest[0], nearest[1]
            ),
            Allowed::Matrix { rows, cols } => {
                let n = |v: &Option<usize>| v.map_or("n".to_string(), |k| k.to_string());
                write!(f, "a {} x {} array of finite floats", n(rows), n(cols))
            }
        }
    }
}

impl From<&'static str> for Allowed {
    fn from(s: &'static str) -> Self {
        Allowed::Text(s)
    }
}

impl From<&'static str> for Name {
    /// A scenario field by its path.
    fn from(path: &'static str) -> Self {
        Name::Key(Cow::Borrowed(path))
    }
}

impl From<String> for Name {
    /// A scenario field by its path.
    fn from(path: String) -> Self {
        Name::Key(Cow::Owned(path))
    }
}
