//! The file system under the tool's promises: inputs read as bounded regular
//! files, outputs written atomically, directories of outputs written as sets
//! under a lock that the kernel releases when its holder dies, and the debris
//! of killed runs removed by the next run.
//!
//! # What holds, and why
//! - **Inputs** ([`read_input`], [`open_input`]) are opened without blocking
//!   (`O_NONBLOCK`, so a FIFO cannot hang the tool) and must be regular files:
//!   a device such as `/dev/zero`, a FIFO, a socket or a directory is refused
//!   by name. A read is bounded: a file larger than its limit is refused, not
//!   read whole.
//! - **A file** is written to a temporary sibling that its writer holds an
//!   advisory lock on (`flock`), then renamed into place ([`write_atomic`]).
//!   A temporary that nobody holds is the debris of a killed writer; the next
//!   write to the same target removes it. Holding, not a process id, decides:
//!   a PID is reused, and means nothing across PID namespaces (containers).
//! - **A directory** is written as a [`DirectorySet`]: under the lock
//!   `.NAME.lock` beside it (`flock` again; the file holds the writer's PID as
//!   information for the message only), into a temporary sibling, then
//!   exchanged with the old directory in one step (`renameat2` with
//!   `RENAME_EXCHANGE` on Linux). Whoever holds the lock owns every temporary
//!   of `NAME`, so it removes the ones it finds, and restores a directory
//!   moved aside by a run killed in the fallback's two-step commit.
//! - **Names**: temporaries keep within 255 bytes (the name is shortened in
//!   them), so every name the file system takes can be an output.

//!
//! The module is cut by what it does: the study library reads inputs
//! (`alv_pitch::output::read_input`, re-exported here), `lock`
//! holds the advisory locks and removes dead temporaries, [`write`] writes
//! one file atomically, `dir` writes a directory as a set; the names of
//! temporaries and the resolution of paths are here.

mod dir;
mod lock;
mod write;

pub use alv_pitch::output::{kind_of, open_input, read_input};
pub use dir::DirectorySet;
pub use write::{check_replace, write_atomic, write_files, FileOut};

use lock::{remove_dead_temporaries, Held, NotHeld};

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use alv_pitch::error::{Error, InputError, Name, Refusal};

/// The most bytes of a name that a temporary sibling keeps, so that
/// `.{name}.tmp-{pid}-{n}-{nanos}` stays within 255 bytes.
const NAME_IN_TEMPORARY: usize = 190;

/// `name` cut to [`NAME_IN_TEMPORARY`] bytes at a character boundary.
fn stem(name: &str) -> &str {
    if name.len() <= NAME_IN_TEMPORARY {
        return name;
    }
    let mut end = NAME_IN_TEMPORARY;
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    &name[..end]
}

/// A name for a temporary sibling of `name` that no other process or thread
/// uses: `.{stem}.{tag}-{pid}-{n}-{nanos}`.
fn unique(tag: &str, name: &str) -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    format!(".{}.{tag}-{}-{n}-{nanos}", stem(name), std::process::id())
}

/// Whether `entry` is a name [`unique`] made for `name` with `tag`.
fn is_temporary(entry: &str, tag: &str, name: &str) -> bool {
    let prefix = format!(".{}.{tag}-", stem(name));
    entry.strip_prefix(&prefix).is_some_and(|rest| {
        let parts: Vec<&str> = rest.split('-').collect();
        parts.len() == 3
            && parts
                .iter()
                .all(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()))
    })
}

/// The directory of `path` (`.` for a bare name).
pub(crate) fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// The file name of `path` as text (`out` when it has none).
fn name_of(path: &Path) -> String {
    path.file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned())
}

/// Refuses an output path that no file name of an output should have: one
/// holding a control character (a line break, a tab, an escape sequence),
/// which breaks every line-based tool and every message that names it.
///
/// # Errors
/// [`InputError::Option`] naming the path.
pub(crate) fn plain_name(path: &Path) -> Result<(), Error> {
    if path.to_string_lossy().chars().any(alv_pitch::error::is_hidden) {
        return Err(InputError::option(Name::Path(path.to_path_buf()), Refusal::ControlInName).into());
    }
    Ok(())
}

/// The final target of `path`, its symbolic links followed, and whether it
/// exists; a link whose target does not exist and a loop of links are
/// refused. The one rule of every output path (docs/outputs.md, "Output
/// paths"): nothing is created at a place that only a link names.
fn follow(path: &Path) -> Result<(PathBuf, Option<std::fs::Metadata>), Error> {
    plain_name(path)?;
    let mut p = path.to_path_buf();
    let mut linked = false;
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let t = std::fs::read_link(&p).map_err(|e| Error::io("read the link", &p, e))?;
                p = if t.is_absolute() { t } else { parent_of(&p).join(t) };
                plain_name(&p)?;
                linked = true;
            }
            Ok(m) => return Ok((p, Some(m))),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound && linked => {
                return Err(InputError::option(
                    Name::Path(path.to_path_buf()),
                    Refusal::DanglingLink { target: p },
                )
                .into())
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((p, None)),
            Err(e) => return Err(Error::io("inspect", &p, e)),
        }
    }
    Err(InputError::option(Name::Path(path.to_path_buf()), "is a loop of symbolic links").into())
}

/// The path a write to `path` lands on: symbolic links are followed to
/// their final target (a link's target is replaced, not the link).
///
/// # Errors
/// [`InputError`] when the path (or its target) is a directory or a special
/// file (device, FIFO, socket), a link whose target does not exist, a loop
/// of links, or a name with a control character.
pub(crate) fn resolve(path: &Path) -> Result<PathBuf, Error> {
    match follow(path)? {
        (p, None) => Ok(p),
        (p, Some(m)) if m.is_file() => Ok(p),
        (_, Some(m)) => Err(InputError::option(
            Name::Path(path.to_path_buf()),
            Refusal::NotRegular { kind: kind_of(&m) },
        )
        .into()),
    }
}

/// The directory a directory output `path` lands on, by the same rule as
/// [`resolve`]'s for a file: links followed to an existing target, `-`
/// refused (it is standard output, which cannot hold a directory).
///
/// # Errors
/// [`InputError`] for `-`, a link whose target does not exist, a loop of
/// links, or a name with a control character.
pub(crate) fn resolve_dir(path: &Path) -> Result<PathBuf, Error> {
    if path.as_os_str() == "-" {
        return Err(InputError::option(Name::Path(path.to_path_buf()), Refusal::StdoutDirectory).into());
    }
    Ok(follow(path)?.0)
}

/// `path` made absolute with its links resolved, also when it does not
/// exist yet: the longest existing prefix is canonicalized and the rest
/// appended. Two paths that name one file give the same result.
pub fn absolute(path: &Path) -> PathBuf {
    let mut rest = Vec::new();
    let mut p = path.to_path_buf();
    loop {
        if let Ok(c) = std::fs::canonicalize(&p) {
            return rest.iter().rev().fold(c, |acc, part| acc.join(part));
        }
        match (p.parent(), p.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                p = if parent.as_os_str().is_empty() {
                    PathBuf::from(".")
                } else {
                    parent.to_path_buf()
                };
            }
            _ => return path.to_path_buf(),
        }
    }
}

/// Whether every entry of directory `dir` is a regular file named in
/// `names` (what a command's finished output holds, and nothing of the
/// user's).
pub fn holds_only(dir: &Path, names: &[&str]) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries.into_iter().all(|e| {
            e.is_ok_and(|e| {
                e.file_type().is_ok_and(|t| t.is_file())
                    && names.iter().any(|n| e.file_name() == std::ffi::OsStr::new(n))
            })
        })
    })
}

/// Checks, before any work, that `path` can take an output file: a regular
/// file (or a link to one) or a new file in an existing directory.
///
/// # Errors
/// As [`write_atomic`].
pub(crate) fn check_file(path: &Path) -> Result<PathBuf, Error> {
    let target = resolve(path)?;
    if parent_of(&target).is_dir() {
        Ok(target)
    } else {
        Err(Error::io(
            "write",
            path,
            std::io::Error::new(std::io::ErrorKind::NotFound, "its directory does not exist"),
        ))
    }
}
