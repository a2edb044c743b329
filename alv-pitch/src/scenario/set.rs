//! Changing a scenario by its TOML paths: `--set dsm.wn=8`, the sweep's
//! `--param`, and the unit of a path as the commented default states it.

use super::{Scenario, DEFAULT_TOML};
use crate::error::{InputError, Param, Refusal};

/// What [`Scenario::assign`] accepts at a path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Accept {
    /// Any value of the field's type (`--set`).
    AnyValue,
    /// Only a number, and only where the field is a number (the sweep's
    /// `--param`).
    NumberOnly,
}

/// The unit of the scenario parameter at the TOML path `param` (`dsm.wn`:
/// `rad/s`), as the commented default states it, or `None` where it states
/// none.
pub fn unit_of(param: &str) -> Option<String> {
    let (table, key) = param.rsplit_once('.')?;
    let mut current = String::new();
    for line in DEFAULT_TOML.lines() {
        let code = line.split('#').next().unwrap_or("").trim();
        if let Some(name) = code.strip_prefix('[').and_then(|c| c.strip_suffix(']')) {
            current = name.trim().to_string();
        } else if current == table && code.split('=').next().map(str::trim) == Some(key) {
            // `what, unit; range LO to HI`: the unit ends the text before
            // the range.
            let comment = line.split_once('#')?.1.trim();
            let comment = comment.split(';').next().unwrap_or(comment);
            let unit = comment.rsplit_once(", ").map(|(_, u)| u)?;
            let unit = unit.split(" (").next().unwrap_or(unit).trim();
            return (!unit.is_empty()).then(|| unit.to_string());
        }
    }
    None
}

impl Scenario {
    /// The scenario with one parameter changed by `assignment`, `PATH=VALUE`
    /// (the option `--set`): `PATH` is the TOML path of the field
    /// (`dsm.wn`, `servo.tau`, `dsm.variant`), `VALUE` a TOML value (`8`,
    /// `1e-3`, `"b"`; a bare word is read as text). Not validated: the
    /// caller validates once every assignment is applied, and the message of
    /// a bad value names the field (`dsm.wn`).
    ///
    /// # Errors
    /// [`InputError::Option`] for an assignment without `=`, an unknown
    /// path (with the keys that exist there) or a table given a value;
    /// [`InputError::Parse`] for a value of the wrong type.
    pub fn with_set(&self, assignment: &str) -> Result<Self, InputError> {
        let (path, value) = assignment.split_once('=').ok_or_else(|| {
            InputError::option(
                Param::Set,
                Refusal::NotAssignment {
                    given: assignment.to_string(),
                },
            )
        })?;
        let (path, value) = (path.trim(), value.trim());
        // One value, on one line: a line break would let the TOML parser
        // read a second assignment, which would then be dropped.
        if assignment.chars().any(char::is_control) {
            return Err(InputError::option(
                Param::Set,
                Refusal::ControlCharacter {
                    given: assignment.to_string(),
                },
            ));
        }
        let parsed = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
            Ok(mut t) if t.len() == 1 => t.remove("v"),
            Ok(_) => {
                return Err(InputError::option(
                    Param::Set,
                    Refusal::NotOneValue {
                        given: assignment.to_string(),
                    },
                ))
            }
            // A number past f64's range (`1e309`) is no TOML float; it is a
            // number the user meant, not a bare word.
            Err(_) if value.parse::<f64>().is_ok_and(|v| v.is_infinite()) => {
                return Err(InputError::text_field(
                    crate::error::Name::key(path.to_string()),
                    value,
                    "a finite number (f64 reaches about 1.8e308 in magnitude)",
                ))
            }
            Err(_) => None,
        }
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
        self.assign(Param::Set, path, parsed, Accept::AnyValue)
    }

    /// The scenario with the field at the TOML path `path` replaced by
    /// `value` (an integer for a float field is taken as the float), not
    /// validated; `option` is the command-line option named in messages,
    /// and `accept` says whether only a number may be replaced.
    ///
    /// # Errors
    /// [`InputError::Option`] for an unknown path (with the keys that exist
    /// there), a table given a value, or a field that is not a number under
    /// [`Accept::NumberOnly`]; [`InputError::Parse`] for a value of the wrong type.
    pub fn assign(
        &self,
        option: Param,
        path: &str,
        value: toml::Value,
        accept: Accept,
    ) -> Result<Self, InputError> {
        let bad = |why: Refusal| InputError::option(option, why);
        let mut root = toml::Value::try_from(self).map_err(|e| {
            InputError::parse(
                &format!("serialised for {}", option.name()),
                None,
                serde::de::Error::custom(e),
            )
        })?;
        let mut cur = &mut root;
        let mut walked = String::new();
        for key in path.split('.') {
            let here = if walked.is_empty() {
                "the scenario".to_string()
            } else {
                walked.clone()
            };
            let table = cur.as_table_mut().ok_or_else(|| {
                bad(Refusal::NotATable {
                    path: path.to_string(),
                    here: here.clone(),
                })
            })?;
            let keys: Vec<String> = table.keys().cloned().collect();
            cur = table.get_mut(key).ok_or_else(|| {
                bad(Refusal::NoKey {
                    path: path.to_string(),
                    here: here.clone(),
                    key: key.to_string(),
                    keys: keys.clone(),
                })
            })?;
            if !walked.is_empty() {
                walked.push('.');
            }
            walked.push_str(key);
        }
        if let Some(t) = cur.as_table() {
            return Err(bad(Refusal::IsATable {
                path: path.to_string(),
                keys: t.keys().cloned().collect(),
            }));
        }
        let is_number = matches!(cur, toml::Value::Float(_) | toml::Value::Integer(_));
        if accept == Accept::NumberOnly && !is_number {
            return Err(bad(Refusal::NotANumber {
                path: path.to_string(),
                holds: cur.to_string(),
            }));
        }
        let shown = value.to_string();
        *cur = match (&*cur, value) {
            (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
            (_, v) => v,
        };
        root.try_into().map_err(|e: toml::de::Error| {
            InputError::parse(&format!("{path}={shown} (the {} given)", option.name()), None, e)
        })
    }
}
