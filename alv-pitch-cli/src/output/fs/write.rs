//! Files written atomically: each to a held temporary sibling, renamed into
//! place; the files of one command as a set, under their locks.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::output::FileKind;
use alv_pitch::error::{Error, InputError, Name, Param, Refusal};

use std::io::Write as _;

use super::{check_file, name_of, parent_of, remove_dead_temporaries, stem, unique, Held, NotHeld};

/// How long a writer waits for another writer of the same file to finish
/// (a single file is written in milliseconds; a holder still there after
/// this is reported as busy).
const LOCK_WAIT: Duration = Duration::from_secs(30);

/// One file of a set written by [`write_files`].
#[derive(Clone, Copy, Debug)]
pub struct FileOut<'a> {
    /// Where it goes (a link is followed to its target).
    pub path: &'a Path,
    /// What it holds.
    pub contents: &'a [u8],
    /// What it is: an existing file at the target is replaced without
    /// `force` only when it is one of this kind (a rerun's).
    pub kind: FileKind,
}

/// Checks, before any work, that `path` can take an output file of `kind`
/// under the rule of [`write_files`]: a new file in an existing directory,
/// or an existing regular file (or a link to one) of that kind, or any
/// regular file with `force`. Returns the target.
///
/// # Errors
/// As [`write_files`].
pub fn check_replace(path: &Path, kind: FileKind, force: bool) -> Result<PathBuf, Error> {
    let target = check_file(path)?;
    if !force && target.exists() && !kind.recognises(&target) {
        return Err(InputError::option(
            Name::Path(path.to_path_buf()),
            Refusal::NotThisFile {
                kind: kind.describe(),
                force: Param::Force.into(),
            },
        )
        .into());
    }
    Ok(target)
}

/// Writes `contents` into the held temporary `held` of `target`, with the
/// target's permissions when it exists, and syncs it to the disk.
fn fill(held: &Held, target: &Path, contents: &[u8]) -> std::io::Result<()> {
    let mut file = &held.file;
    if let Ok(m) = std::fs::metadata(target) {
        file.set_permissions(m.permissions())?;
    }
    file.write_all(contents)?;
    file.sync_all()
}

/// Takes the lock `.NAME.lock` beside `target`, waiting up to [`LOCK_WAIT`]
/// for another writer of the same file.
fn lock(path: &Path, target: &Path) -> Result<Held, Error> {
    let lock_path = parent_of(target).join(format!(".{}.lock", stem(&name_of(target))));
    let start = Instant::now();
    loop {
        match Held::take(&lock_path, false) {
            Ok(mut h) => {
                h.note(&format!(
                    "held by pid {} (as seen in its own PID namespace)\n",
                    std::process::id()
                ));
                return Ok(h);
            }
            Err(NotHeld::Busy(note)) if start.elapsed() >= LOCK_WAIT => {
                return Err(InputError::option(
                    Name::Path(path.to_path_buf()),
                    Refusal::Busy {
                        lock: lock_path,
                        holder: note,
                    },
                )
                .into())
            }
            Err(NotHeld::Busy(_)) => std::thread::sleep(Duration::from_millis(5)),
            Err(NotHeld::Io(e)) => return Err(Error::io("create the lock", &lock_path, e)),
        }
    }
}

/// A temporary sibling of `target`, created and held.
fn temporary(path: &Path, target: &Path) -> Result<(PathBuf, Held), Error> {
    let dir = parent_of(target);
    let name = name_of(target);
    remove_dead_temporaries(dir, &name);
    // A temporary is ours once held; another writer's sweep may remove it
    // in the instant between creating and locking it, so take a new name
    // then (a name is never reused).
    let mut attempt = 0;
    loop {
        let tmp = dir.join(unique("tmp", &name));
        match Held::take(&tmp, true) {
            Ok(h) => return Ok((tmp, h)),
            Err(NotHeld::Io(e)) if e.kind() != std::io::ErrorKind::AlreadyExists || attempt >= 8 => {
                return Err(Error::io("write", path, e))
            }
            Err(NotHeld::Busy(_)) if attempt >= 8 => {
                return Err(Error::io(
                    "write",
                    path,
                    std::io::Error::new(std::io::ErrorKind::AlreadyExists, "its temporary file is in use"),
                ))
            }
            Err(_) => attempt += 1,
        }
    }
}

/// Writes the files of one command as a set. Under the lock `.NAME.lock`
/// of each target (taken in the order of the targets, so that two writers
/// of the same files cannot wait for each other; a writer waits for
/// another one of the same file to finish), each existing target is checked
/// as [`check_replace`] does, each file is written to a held temporary
/// sibling and synced, then all are renamed into place. Concurrent writers
/// of the same files therefore leave the whole set of one of them, never
/// one's trace beside another's metrics; a failed or interrupted write
/// never leaves a truncated file where a good one was, and a temporary left
/// by a killed writer is removed by the next. A symbolic link is followed
/// and its target replaced (keeping its permissions).
///
/// # Errors
/// [`Error::Input`] for a path that cannot hold an output (a directory, a
/// special file, a link to nothing, a name with a control character, an
/// existing file that is not this output without `force`, a lock held for
/// 30 s); [`Error::Io`] with the path for a fault of the system.
pub fn write_files(files: &[FileOut<'_>], force: bool) -> Result<(), Error> {
    let mut order: Vec<(PathBuf, &FileOut<'_>)> = files
        .iter()
        .map(|f| check_file(f.path).map(|t| (super::absolute(&t), f)))
        .collect::<Result<_, _>>()?;
    order.sort_by(|a, b| a.0.cmp(&b.0));
    let mut locks = Vec::with_capacity(order.len());
    for (target, f) in &order {
        locks.push(lock(f.path, target)?);
    }
    // Under the locks: the checks again (a file may have appeared), then
    // every temporary written before any is renamed.
    let mut written = Vec::with_capacity(order.len());
    for (_, f) in &order {
        let target = check_replace(f.path, f.kind, force)?;
        let (tmp, held) = temporary(f.path, &target)?;
        fill(&held, &target, f.contents).map_err(|e| Error::io("write", f.path, e))?;
        written.push((tmp, held, target, f.path));
    }
    for (tmp, held, target, path) in written {
        if let Err(e) = std::fs::rename(&tmp, &target) {
            return Err(Error::io("write", path, e));
        }
        // The name is the target's now: the lock must not unlink it.
        held.release();
    }
    drop(locks);
    Ok(())
}

/// Writes `contents` to `path` atomically: to a temporary sibling held
/// under a lock while it is written, then renamed into place, so that a
/// failed or interrupted write never leaves a truncated file where a good
/// one was. A temporary left by a killed writer of the same target is
/// removed. A symbolic link is followed and its target replaced (keeping
/// its permissions); directories, special files and links to nothing are
/// refused. An existing file is replaced whatever it holds: for a file of a
/// directory the tool writes as a set (a campaign, the figures); a file
/// the user names is written by [`write_files`].
///
/// # Errors
/// [`Error::Io`] with the path for a fault of the system, [`Error::Input`]
/// for a path that cannot hold an output.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let target = check_file(path)?;
    let (tmp, held) = temporary(path, &target)?;
    let res = fill(&held, &target, contents).and_then(|()| std::fs::rename(&tmp, &target));
    match res {
        Ok(()) => {
            // The name is the target's now: the lock must not unlink it.
            held.release();
            Ok(())
        }
        Err(e) => {
            drop(held);
            Err(Error::io("write", path, e))
        }
    }
}
