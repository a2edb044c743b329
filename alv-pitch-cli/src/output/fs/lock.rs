//! Advisory locks (`flock`) that the kernel releases when their holder dies,
//! and the removal of temporaries that no live writer holds.

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};

use std::io::{Read, Write as _};

use super::is_temporary;

/// An exclusive advisory lock (`flock`) held on the file at a path for as
/// long as this value lives. The kernel releases it when the process dies,
/// however it dies, so a lock can never outlive its holder.
#[derive(Debug)]
pub(super) struct Held {
    pub(super) file: File,
    /// The path unlinked when the lock is dropped (`None` once released).
    path: Option<PathBuf>,
}

/// Why a lock was not taken.
pub(super) enum NotHeld {
    /// Another live process holds it; the file's text (its holder's note).
    Busy(String),
    /// A fault of the system.
    Io(std::io::Error),
}

/// Whether `f` is the file at `path` now (not one unlinked or replaced after
/// it was opened).
fn same_file(f: &File, path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (f.metadata(), std::fs::symlink_metadata(path)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (f, path);
        path.exists()
    }
}

impl Held {
    /// Takes the lock on `path`, creating the file if needed (`create_new`:
    /// only a new file). The lock is on the file that `path` names once it
    /// is held: one unlinked by its previous holder meanwhile is retried.
    pub(super) fn take(path: &Path, create_new: bool) -> Result<Self, NotHeld> {
        for _ in 0..100 {
            let mut o = OpenOptions::new();
            o.read(true).write(true);
            if create_new {
                o.create_new(true);
            } else {
                o.create(true);
            }
            let file = o.open(path).map_err(NotHeld::Io)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let mut note = String::new();
                    let _ = (&file).take(200).read_to_string(&mut note);
                    return Err(NotHeld::Busy(note.trim().to_string()));
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(NotHeld::Io(e)),
            }
            if same_file(&file, path) {
                return Ok(Self {
                    file,
                    path: Some(path.to_path_buf()),
                });
            }
            if create_new {
                // Our own new file was removed under us: another name.
                return Err(NotHeld::Io(std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "the temporary file was removed while it was being created",
                )));
            }
        }
        Err(NotHeld::Io(std::io::Error::other(
            "the lock file was replaced 100 times while it was being taken",
        )))
    }

    /// Releases the lock and keeps the file (renamed to a name of its own).
    pub(super) fn release(mut self) {
        self.path = None;
    }

    /// Writes `note` (what the holder is) into the lock file.
    pub(super) fn note(&mut self, note: &str) {
        let _ = self.file.set_len(0);
        let _ = (&self.file).write_all(note.as_bytes());
    }
}

impl Drop for Held {
    fn drop(&mut self) {
        // Unlinked while still held: a process that opened the old file
        // meanwhile sees that it is no longer the file at the path.
        if let Some(p) = &self.path {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// Removes the temporary files of target `name` in `dir` that no live
/// writer holds (the debris of writers that were killed).
pub(super) fn remove_dead_temporaries(dir: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let entry = e.file_name().to_string_lossy().into_owned();
        if !is_temporary(&entry, "tmp", name) || !e.file_type().is_ok_and(|t| t.is_file()) {
            continue;
        }
        let p = e.path();
        let Ok(f) = OpenOptions::new().read(true).open(&p) else {
            continue;
        };
        if f.try_lock().is_ok() && same_file(&f, &p) {
            let _ = std::fs::remove_file(&p);
        }
    }
}
