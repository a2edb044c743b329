//! One file written atomically: to a held temporary sibling, renamed into
//! place.

use std::path::Path;

use crate::error::Error;

use std::io::Write as _;

use super::{check_file, name_of, parent_of, remove_dead_temporaries, unique, Held, NotHeld};

/// Writes `contents` to `path` atomically: to a temporary sibling held
/// under a lock while it is written, then renamed into place, so that a
/// failed or interrupted write never leaves a truncated file where a good
/// one was. A temporary left by a killed writer of the same target is
/// removed. A symbolic link is followed and its target replaced (keeping
/// its permissions); directories and special files are refused.
///
/// # Errors
/// [`Error::Io`] with the path for a fault of the system, [`Error::Input`]
/// for a path that cannot hold an output.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let target = check_file(path)?;
    let dir = parent_of(&target);
    let name = name_of(&target);
    remove_dead_temporaries(dir, &name);
    // A temporary is ours once held; another writer's sweep may remove it
    // in the instant between creating and locking it, so take a new name
    // then (a name is never reused).
    let mut attempt = 0;
    let (tmp, held) = loop {
        let tmp = dir.join(unique("tmp", &name));
        match Held::take(&tmp, true) {
            Ok(h) => break (tmp, h),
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
    };
    let res = (|| {
        let mut f = &held.file;
        if let Ok(m) = std::fs::metadata(&target) {
            f.set_permissions(m.permissions())?;
        }
        f.write_all(contents)?;
        f.sync_all()?;
        std::fs::rename(&tmp, &target)
    })();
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
