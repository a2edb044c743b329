//! The vocabulary of bad input, for every front end of the framework: the
//! value given ([`Value`]), what a field allows ([`Allowed`]), a field
//! error naming all three ([`FieldError`]), and the text rules that keep a
//! message one bounded line whatever the user typed ([`clip`],
//! [`escaped`], [`chain`]).
//!
//! A message reads `field = value: must be allowed`, numbers in Rust's
//! shortest round-trip form (`0.5`, `1e-9`), so that the number shown is
//! the number read:
//!
//! ```
//! use vsc_core::input::{Allowed, FieldError};
//!
//! let e = FieldError::number("Servo.tau", -0.02, Allowed::PositiveTo { hi: 1.0, unit: "s" });
//! assert_eq!(e.to_string(), "Servo.tau = -0.02: must be in (0, 1.0] s");
//! let e = FieldError::count("x0", 3, Allowed::count("", 2, " entries, one per state"));
//! assert_eq!(e.to_string(), "x0 = 3: must be 2 entries, one per state");
//! ```

use alloc::borrow::Cow;
use alloc::format;
use alloc::string::{String, ToString};
use core::fmt;

/// The most characters of a value the user gave that a message shows.
pub const MAX_SHOWN: usize = 200;

/// The most characters of a whole message (the rest is cut, saying how much).
pub const MAX_MESSAGE: usize = 2000;

/// The value an input error shows.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A number, shown in shortest round-trip form (`0.5`, `1e-9`).
    Number(f64),
    /// A count, shown as an integer.
    Count(u64),
    /// Text the user gave, clipped to [`MAX_SHOWN`] characters.
    Text(String),
}

impl Value {
    /// Text the user gave, clipped ([`clip`]).
    pub fn text(s: &str) -> Self {
        Value::Text(clip(s, MAX_SHOWN))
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

/// A value out of its field's domain: `field = value: must be allowed`
/// (the field clipped to [`MAX_SHOWN`] characters and escaped).
#[derive(Clone, Debug, PartialEq)]
pub struct FieldError {
    /// The field: a path (`dsm.wn`), a block's field (`Servo.tau`) or an
    /// argument (`x0`).
    pub field: Cow<'static, str>,
    /// The value given.
    pub value: Value,
    /// What is allowed.
    pub allowed: Allowed,
}

impl FieldError {
    /// The field `field` given the number `value`.
    pub fn number(field: impl Into<Cow<'static, str>>, value: f64, allowed: impl Into<Allowed>) -> Self {
        FieldError {
            field: field.into(),
            value: Value::Number(value),
            allowed: allowed.into(),
        }
    }

    /// The field `field` given the count `value`.
    pub fn count(field: impl Into<Cow<'static, str>>, value: u64, allowed: impl Into<Allowed>) -> Self {
        FieldError {
            field: field.into(),
            value: Value::Count(value),
            allowed: allowed.into(),
        }
    }

    /// The field `field` given the text `value` (clipped).
    pub fn text(field: impl Into<Cow<'static, str>>, value: &str, allowed: impl Into<Allowed>) -> Self {
        FieldError {
            field: field.into(),
            value: Value::text(value),
            allowed: allowed.into(),
        }
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {}: must be {}",
            clip(&self.field, MAX_SHOWN),
            self.value,
            self.allowed
        )
    }
}

impl core::error::Error for FieldError {}

/// `s` cut to `max` characters, saying how many bytes were left out, with
/// its control characters escaped ([`escaped`]).
pub fn clip(s: &str, max: usize) -> String {
    match s.char_indices().nth(max) {
        None => escaped(s).into_owned(),
        Some((at, _)) => format!("{}... ({} more bytes)", escaped(&s[..at]), s.len() - at),
    }
}

/// Whether `c` is a character a message must not echo raw: a control
/// character (C0, DEL, C1: a line break, a tab, the escape that starts a
/// terminal's colour or screen-clear sequence) or a bidirectional override
/// or isolate, which reorders what a terminal shows.
pub fn is_hidden(c: char) -> bool {
    c.is_control() || matches!(c, '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// `s` with every [`is_hidden`] character written as its Rust escape (`\n`,
/// `\t`, `\u{1b}`): a value the user gave (a TOML string, a path, an
/// environment variable) can neither break a message's line nor drive the
/// terminal. Text without such characters is returned as it is.
pub fn escaped(s: &str) -> Cow<'_, str> {
    if !s.chars().any(is_hidden) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if is_hidden(c) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// `e` and its causes in one line: `first: second: third` (a cause whose
/// text ends the line already is not repeated), at most [`MAX_MESSAGE`]
/// characters, line breaks as spaces and other hidden characters escaped.
pub fn chain(e: &(dyn core::error::Error + 'static)) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        let msg = c.to_string();
        if !s.ends_with(&msg) {
            s.push_str(": ");
            s.push_str(&msg);
        }
        cur = c.source();
    }
    // One line, of a bounded length, whatever the causes quote. The values
    // a user gave are escaped where they enter a message ([`clip`]); a line
    // break of a library's own text is a space, and any other control
    // character left is escaped.
    clip(&s.replace(['\n', '\r'], " "), MAX_MESSAGE)
}
