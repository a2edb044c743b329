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

use std::fs::{File, OpenOptions};
use std::io::{Read, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use crate::error::{Error, InputError};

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

/// What kind of file a non-regular file is, for messages.
fn kind_of(m: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = m.file_type();
        if t.is_fifo() {
            return "a special file (a FIFO)";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a special file (a device)";
        }
        if t.is_socket() {
            return "a special file (a socket)";
        }
    }
    if m.is_dir() {
        "a directory"
    } else {
        "a special file"
    }
}

/// Opens `path` for reading without blocking on a FIFO, and checks that what
/// was opened is a regular file. `Ok(Err(kind))` names what it is instead.
fn open_regular(path: &Path) -> std::io::Result<Result<File, &'static str>> {
    let mut o = OpenOptions::new();
    o.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.custom_flags(libc::O_NONBLOCK);
    }
    let f = o.open(path)?;
    let m = f.metadata()?;
    if m.is_file() {
        Ok(Ok(f))
    } else {
        Ok(Err(kind_of(&m)))
    }
}

/// Opens the input file `path` (described as `what`, e.g. `scenario`) for
/// reading: a regular file, opened without blocking.
///
/// # Errors
/// [`InputError::Unreadable`] or [`InputError::NotRegular`] (exit code 2)
/// for a missing, unreadable or special file; [`Error::Io`] otherwise.
pub fn open_input(what: &'static str, path: &Path) -> Result<File, Error> {
    match open_regular(path) {
        Ok(Ok(f)) => Ok(f),
        Ok(Err(kind)) => Err(InputError::NotRegular {
            what,
            path: path.to_path_buf(),
            kind,
        }
        .into()),
        Err(e) => Err(Error::read(what, path, e)),
    }
}

/// Reads the input file `path` (described as `what`) as UTF-8 text of at
/// most `max` bytes.
///
/// # Errors
/// As [`open_input`]; [`InputError::TooLarge`] for a file over `max` bytes,
/// [`InputError::Unreadable`] for one that is not UTF-8.
pub fn read_input(what: &'static str, path: &Path, max: u64) -> Result<String, Error> {
    let f = open_input(what, path)?;
    let mut bytes = Vec::new();
    f.take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::read(what, path, e))?;
    if bytes.len() as u64 > max {
        return Err(InputError::TooLarge {
            what,
            path: path.to_path_buf(),
            max,
        }
        .into());
    }
    String::from_utf8(bytes).map_err(|_| {
        Error::read(
            what,
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidData, "it is not UTF-8 text"),
        )
    })
}

/// An exclusive advisory lock (`flock`) held on the file at a path for as
/// long as this value lives. The kernel releases it when the process dies,
/// however it dies, so a lock can never outlive its holder.
#[derive(Debug)]
struct Held {
    file: File,
    /// The path unlinked when the lock is dropped (`None` once released).
    path: Option<PathBuf>,
}

/// Why a lock was not taken.
enum NotHeld {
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
    fn take(path: &Path, create_new: bool) -> Result<Self, NotHeld> {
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
    fn release(mut self) {
        self.path = None;
    }

    /// Writes `note` (what the holder is) into the lock file.
    fn note(&mut self, note: &str) {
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
fn remove_dead_temporaries(dir: &Path, name: &str) {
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

/// The path a write to `path` lands on: symbolic links are followed to
/// their final target (a link's target is replaced, not the link).
///
/// # Errors
/// [`InputError`] when the path (or its target) is a directory or a special
/// file (device, FIFO, socket), or a loop of links.
pub(crate) fn resolve(path: &Path) -> Result<PathBuf, Error> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let t = std::fs::read_link(&p).map_err(|e| Error::io("read the link", &p, e))?;
                p = if t.is_absolute() { t } else { parent_of(&p).join(t) };
            }
            Ok(m) if m.is_file() => return Ok(p),
            Ok(m) => {
                return Err(InputError::option(
                    &path.display().to_string(),
                    &format!(
                        "is {}; outputs are written to regular files (or - for standard output)",
                        kind_of(&m)
                    ),
                )
                .into());
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(p),
            Err(e) => return Err(Error::io("inspect", &p, e)),
        }
    }
    Err(InputError::option(&path.display().to_string(), "is a loop of symbolic links").into())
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
        let mut target = out.to_path_buf();
        if let Ok(m) = std::fs::symlink_metadata(out) {
            if m.file_type().is_symlink() {
                target = std::fs::canonicalize(out).map_err(|e| Error::io("follow the link", out, e))?;
            }
        }
        let shown = out.display().to_string();
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| InputError::option(&shown, "names no directory"))?;
        let parent = parent_of(&target).to_path_buf();
        match std::fs::metadata(&parent) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => {
                return Err(InputError::option(&shown, "is inside something that is not a directory").into())
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                std::fs::create_dir_all(&parent).map_err(|e| Error::io("create", &parent, e))?
            }
            Err(e) => return Err(Error::io("inspect", &parent, e)),
        }
        let lock_path = parent.join(format!(".{}.lock", stem(&name)));
        let mut lock = Held::take(&lock_path, false).map_err(|e| match e {
            NotHeld::Busy(note) => InputError::option(
                &shown,
                &format!(
                    "another run is writing it (lock {}{})",
                    lock_path.display(),
                    if note.is_empty() {
                        String::new()
                    } else {
                        format!(", {}", crate::error::clip(&note, 100))
                    }
                ),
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
                return Err(InputError::option(&shown, "is not a directory").into());
            }
            Ok(_) => {
                let empty = std::fs::read_dir(&target)
                    .map_err(|e| Error::io("read", &target, e))?
                    .next()
                    .is_none();
                if !empty && !replaceable(&target) {
                    if !force {
                        return Err(InputError::option(
                            &shown,
                            "holds files that are not this output (another run, another kind, or files of yours); \
                             give another directory, or --force to replace it",
                        )
                        .into());
                    }
                    // --force replaces files, never a tree of directories.
                    let flat = std::fs::read_dir(&target)
                        .map_err(|e| Error::io("read", &target, e))?
                        .all(|e| e.is_ok_and(|e| e.file_type().is_ok_and(|t| !t.is_dir())));
                    if !flat {
                        return Err(InputError::option(
                            &shown,
                            "holds directories; --force replaces a directory of files only (remove it yourself if you mean it)",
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
            Error::Input(InputError::Campaign { dir, file, reason }) => {
                let dir = map(PathBuf::from(dir)).display().to_string();
                Error::Input(InputError::Campaign { dir, file, reason })
            }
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
