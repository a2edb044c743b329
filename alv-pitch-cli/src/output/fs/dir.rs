//! A directory of outputs written as a set, under a lock, exchanged with
//! the old one in one step.

use std::path::{Path, PathBuf};

use alv_pitch::error::{Error, InputError, Name, Param, Refusal};

use super::{is_temporary, name_of, parent_of, stem, unique, Held, NotHeld};

/// Swaps the two existing directories `a` and `b` in one step.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let a = CString::new(a.as_os_str().as_bytes())?;
    let b = CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: two valid NUL-terminated paths; renameat2 reads them only.
    let r = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            a.as_ptr(),
            libc::AT_FDCWD,
            b.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Not available here: the two-step commit is used.
#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<()> {
    Err(std::io::ErrorKind::Unsupported.into())
}

/// A directory of outputs written as a set: into a fresh temporary sibling,
/// put in place by [`DirectorySet::commit`]. While it is open, the lock
/// `.NAME.lock` beside the directory keeps other writers out; if it is
/// dropped without a commit, the temporary directory is removed and the
/// previous contents of the directory are untouched. A run killed at any
/// point leaves either the old set or the new one at `NAME`, and the next
/// run removes what it left beside it.
#[derive(Debug)]
pub struct DirectorySet {
    out: PathBuf,
    tmp: PathBuf,
    committed: bool,
    // Dropped last: the temporary is removed while the lock is held.
    _lock: Held,
}

impl DirectorySet {
    /// Opens a set for directory `out`. An existing `out` must be a
    /// directory that is empty, or that `replaceable` accepts (a finished
    /// output of the same kind and identity), or `force` must be given and
    /// `out` hold files only (never a tree of directories). A symbolic link
    /// to a directory is followed.
    ///
    /// # Errors
    /// [`Error::Input`] for an `out` that may not be replaced or that
    /// another process is writing; [`Error::Io`] for a fault of the system.
    pub fn open(out: &Path, replaceable: impl Fn(&Path) -> bool, force: bool) -> Result<Self, Error> {
        let target = super::resolve_dir(out)?;
        let shown = || Name::Path(out.to_path_buf());
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| InputError::option(shown(), "names no directory"))?;
        let parent = parent_of(&target).to_path_buf();
        match std::fs::metadata(&parent) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => {
                return Err(InputError::option(shown(), "is inside something that is not a directory").into())
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                std::fs::create_dir_all(&parent).map_err(|e| Error::io("create", &parent, e))?
            }
            Err(e) => return Err(Error::io("inspect", &parent, e)),
        }
        let lock_path = parent.join(format!(".{}.lock", stem(&name)));
        let mut lock = Held::take(&lock_path, false).map_err(|e| match e {
            NotHeld::Busy(note) => InputError::option(
                shown(),
                Refusal::Busy {
                    lock: lock_path.clone(),
                    holder: note,
                },
            )
            .into(),
            NotHeld::Io(e) => Error::io("create the lock", &lock_path, e),
        })?;
        lock.note(&format!(
            "held by pid {} (as seen in its own PID namespace)\n",
            std::process::id()
        ));
        recover(&parent, &name, &target);
        match std::fs::metadata(&target) {
            Ok(m) if !m.is_dir() => {
                return Err(InputError::option(shown(), "is not a directory").into());
            }
            Ok(_) => {
                let empty = std::fs::read_dir(&target)
                    .map_err(|e| Error::io("read", &target, e))?
                    .next()
                    .is_none();
                if !empty && !replaceable(&target) {
                    if !force {
                        return Err(InputError::option(
                            shown(),
                            Refusal::NotThisOutput {
                                force: Param::Force.into(),
                            },
                        )
                        .into());
                    }
                    // --force replaces files, never a tree of directories.
                    let flat = std::fs::read_dir(&target)
                        .map_err(|e| Error::io("read", &target, e))?
                        .all(|e| e.is_ok_and(|e| e.file_type().is_ok_and(|t| !t.is_dir())));
                    if !flat {
                        return Err(InputError::option(
                            shown(),
                            Refusal::HoldsDirectories {
                                force: Param::Force.into(),
                            },
                        )
                        .into());
                    }
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(Error::io("inspect", &target, e)),
        }
        let tmp = parent.join(unique("tmp", &name));
        std::fs::create_dir(&tmp).map_err(|e| Error::io("create", &tmp, e))?;
        Ok(Self {
            out: target,
            tmp,
            committed: false,
            _lock: lock,
        })
    }

    /// The directory to write the files into.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// `e` with the paths inside the temporary directory shown as the
    /// paths they will have in `out` (what the user asked for).
    pub fn shown(&self, e: Error) -> Error {
        let map = |p: PathBuf| match p.strip_prefix(&self.tmp) {
            Ok(rest) => self.out.join(rest),
            Err(_) => p,
        };
        match e {
            Error::Io { action, path, source } => Error::Io {
                action,
                path: map(path),
                source,
            },
            Error::Draw { path, source } => Error::Draw {
                path: map(path),
                source,
            },
            Error::Input(InputError::Campaign { dir, file, fault }) => Error::Input(InputError::Campaign {
                dir: map(dir),
                file,
                fault,
            }),
            other => other,
        }
    }

    /// Puts the set in place, replacing a previous `out`: in one exchange
    /// where the file system has it, else by moving the old aside first.
    ///
    /// # Errors
    /// [`Error::Io`] when a rename fails (the previous `out` is then kept).
    pub fn commit(mut self) -> Result<(), Error> {
        if std::fs::symlink_metadata(&self.out).is_err() {
            std::fs::rename(&self.tmp, &self.out).map_err(|e| Error::io("move into place", &self.out, e))?;
            self.committed = true;
            return Ok(());
        }
        if exchange(&self.tmp, &self.out).is_ok() {
            // The temporary name holds the old set now.
            self.committed = true;
            let _ = std::fs::remove_dir_all(&self.tmp);
            return Ok(());
        }
        // Two steps; a kill between them is recovered by the next run.
        let old = parent_of(&self.out).join(unique("old", &name_of(&self.out)));
        std::fs::rename(&self.out, &old).map_err(|e| Error::io("move aside", &self.out, e))?;
        if let Err(e) = std::fs::rename(&self.tmp, &self.out) {
            let _ = std::fs::rename(&old, &self.out);
            return Err(Error::io("move into place", &self.out, e));
        }
        self.committed = true;
        let _ = std::fs::remove_dir_all(old);
        Ok(())
    }
}

impl Drop for DirectorySet {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Under the lock of `name` in `parent`: restores a directory that a killed
/// two-step commit moved aside (when `target` is missing), and removes every
/// other temporary directory of `name`, which only killed runs can have left.
fn recover(parent: &Path, name: &str, target: &Path) {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    let mut debris: Vec<(bool, PathBuf)> = entries
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .filter_map(|e| {
            let entry = e.file_name().to_string_lossy().into_owned();
            if is_temporary(&entry, "old", name) {
                Some((true, e.path()))
            } else if is_temporary(&entry, "tmp", name) {
                Some((false, e.path()))
            } else {
                None
            }
        })
        .collect();
    debris.sort();
    for (old, p) in debris {
        if old && std::fs::symlink_metadata(target).is_err() && std::fs::rename(&p, target).is_ok() {
            continue;
        }
        let _ = std::fs::remove_dir_all(&p);
    }
}
