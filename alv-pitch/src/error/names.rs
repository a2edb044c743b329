//! What a bad-input error names, typed: the field or parameter
//! ([`Name`], [`Param`]); the value given ([`Value`]) and what is allowed
//! ([`Allowed`]) are the framework's ([`vsc_core::input`]).
//!
//! The library names its own parameters ([`Param`]: `runs`, `lanes`, the
//! analysis instant `at`); a front end says how its user spelt them: the
//! command-line tool as its options (`--runs`), the Python module as its
//! arguments, through [`InputError::named_by`](super::InputError::named_by).

use std::borrow::Cow;
use std::fmt;
use std::path::PathBuf;

pub use vsc_core::input::{Allowed, Value};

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
    /// The spacing of the instants of an analysis, s.
    Every,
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
            Param::Every => "every",
        }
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
