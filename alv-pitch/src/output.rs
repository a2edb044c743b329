//! Outputs: CSV tables, JSON, atomic writes of files and of directories.
//!
//! Floats are printed in Rust's shortest round-trip form (`{:?}`). A file is
//! written to a temporary sibling and renamed into place, so a failed or
//! interrupted write never leaves a truncated file where a good one was; a
//! symbolic link is followed to its target, special files are refused, and
//! `-` is standard output ([`Destination`]). A directory of outputs (a
//! campaign, a sweep) is written as a set ([`DirectorySet`]): into a
//! temporary sibling under a lock, moved into place when complete.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use vsc_core::sim::Recorder;
use vsc_plants::launch::Nominal;

use crate::error::{Error, InputError};

/// The header of `alv-pitch coefficients`.
pub const COEFFICIENT_COLUMNS: [&str; 16] = [
    "t", "V", "h", "mach", "qbar", "theta_c", "q_c", "qdot_c", "Zv", "Zq", "Ztheta", "Zdelta", "Mvz", "Mq",
    "Mdelta", "c",
];

/// Appends one CSV row of floats.
pub fn push_row(out: &mut String, row: &[f64]) {
    for (i, v) in row.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        let _ = write!(out, "{v:?}");
    }
    out.push('\n');
}

/// A recorder as CSV text.
pub fn recorder_csv(r: &Recorder) -> String {
    let mut s = r.names().join(",");
    s.push('\n');
    for row in r.rows() {
        push_row(&mut s, row);
    }
    s
}

/// The coefficient schedule sampled every `dt` seconds (on the nominal grid
/// points nearest to multiples of `dt`), as CSV.
pub fn coefficients_csv(nominal: &Nominal, dt: f64) -> String {
    let mut s = COEFFICIENT_COLUMNS.join(",");
    s.push('\n');
    let stride = ((dt / nominal.dt()).round() as usize).max(1);
    for p in nominal.points().iter().step_by(stride) {
        let c = p.coeffs;
        push_row(
            &mut s,
            &[
                p.t, p.v, p.h, p.mach, p.qbar, p.theta_c, p.q_c, p.qdot_c, c.zv, c.zq, c.ztheta, c.zdelta,
                c.mvz, c.mq, c.mdelta, c.c,
            ],
        );
    }
    s
}

/// Where a single output goes: a file, or standard output for `-`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Destination {
    /// Standard output.
    Stdout,
    /// A file (written atomically).
    File(PathBuf),
}

impl Destination {
    /// `-` is standard output, anything else a file.
    pub fn of(path: &Path) -> Self {
        if path.as_os_str() == "-" {
            Destination::Stdout
        } else {
            Destination::File(path.to_path_buf())
        }
    }

    /// Checks, before any work, that the destination can take an output:
    /// a regular file (or a link to one) or a new file in an existing
    /// directory. [`Destination::write`] checks again when it writes.
    ///
    /// # Errors
    /// As [`write_atomic`].
    pub fn check(&self) -> Result<(), Error> {
        match self {
            Destination::Stdout => Ok(()),
            Destination::File(p) => {
                let target = resolve(p)?;
                if parent_of(&target).is_dir() {
                    Ok(())
                } else {
                    Err(Error::io(
                        "write",
                        p,
                        std::io::Error::new(std::io::ErrorKind::NotFound, "its directory does not exist"),
                    ))
                }
            }
        }
    }

    /// Writes `contents` there.
    ///
    /// # Errors
    /// As [`write_atomic`]; a failed write to standard output.
    pub fn write(&self, contents: &[u8]) -> Result<(), Error> {
        match self {
            Destination::Stdout => {
                let mut out = std::io::stdout().lock();
                out.write_all(contents)
                    .and_then(|()| out.flush())
                    .map_err(|e| Error::io("write", "standard output", e))
            }
            Destination::File(p) => write_atomic(p, contents),
        }
    }
}

/// A name for a temporary sibling that no other process or thread uses.
fn unique(tag: &str, name: &str) -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    format!(".{name}.{tag}-{}-{n}-{nanos}", std::process::id())
}

/// The path a write to `path` lands on: symbolic links are followed to
/// their final target (a link's target is replaced, not the link).
///
/// # Errors
/// [`InputError`] when the path (or its target) is a directory or a special
/// file (device, FIFO, socket), or a loop of links.
fn resolve(path: &Path) -> Result<PathBuf, Error> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let t = std::fs::read_link(&p).map_err(|e| Error::io("read the link", &p, e))?;
                p = if t.is_absolute() {
                    t
                } else {
                    p.parent().unwrap_or(Path::new(".")).join(t)
                };
            }
            Ok(m) if m.is_file() => return Ok(p),
            Ok(m) => {
                let what = if m.is_dir() {
                    "a directory"
                } else {
                    "a special file (device, FIFO or socket)"
                };
                return Err(InputError::option(
                    &path.display().to_string(),
                    &format!("is {what}; outputs are written to regular files (or - for standard output)"),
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

/// The directory of `path` (`.` for a bare name).
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Writes `contents` to `path` atomically: to a temporary sibling, then
/// renamed into place, so that a failed or interrupted write never leaves a
/// truncated file where a good one was and no temporary file survives. A
/// symbolic link is followed and its target replaced (keeping its
/// permissions); directories and special files are refused.
///
/// # Errors
/// [`Error::Io`] with the path for a fault of the system, [`Error::Input`]
/// for a path that cannot hold an output.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let target = resolve(path)?;
    Destination::File(path.to_path_buf()).check()?;
    let dir = parent_of(&target);
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(unique("tmp", &name));
    let res = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        if let Ok(m) = std::fs::metadata(&target) {
            f.set_permissions(m.permissions())?;
        }
        f.write_all(contents)?;
        f.sync_all()?;
        std::fs::rename(&tmp, &target)
    })();
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res.map_err(|e| Error::io("write", path, e))
}

/// Removes `lock` and the temporary directories of its process if that
/// process is gone (known on Linux only, through `/proc`); whether it did.
fn remove_stale(lock: &Path, parent: &Path, name: &str) -> bool {
    let Some(pid) = std::fs::read_to_string(lock)
        .ok()
        .and_then(|s| s.trim().parse::<u32>().ok())
    else {
        return false;
    };
    if !cfg!(target_os = "linux") || pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists()
    {
        return false;
    }
    let prefix = format!(".{name}.tmp-{pid}-");
    if let Ok(entries) = std::fs::read_dir(parent) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(&prefix) {
                let _ = std::fs::remove_dir_all(e.path());
            }
        }
    }
    std::fs::remove_file(lock).is_ok()
}

/// A directory of outputs written as a set: into a fresh temporary sibling,
/// renamed into place by [`DirectorySet::commit`]. While it is open a lock
/// file beside the directory keeps other writers out; if it is dropped
/// without a commit, the temporary directory is removed and the previous
/// contents of the directory are untouched.
#[derive(Debug)]
pub struct DirectorySet {
    out: PathBuf,
    tmp: PathBuf,
    lock: PathBuf,
    committed: bool,
}

impl DirectorySet {
    /// Opens a set for directory `out`. An existing `out` must be a
    /// directory that is empty, or that `replaceable` accepts (a finished
    /// output of the same kind), or `force` must be given and `out` hold
    /// files only (never a tree of directories). A symbolic link to a
    /// directory is followed.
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
                            "holds files that are not a finished output of this command; give another directory, or --force to replace it",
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
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| InputError::option(&shown, "names no directory"))?;
        let parent = parent_of(&target).to_path_buf();
        std::fs::create_dir_all(&parent).map_err(|e| Error::io("create", &parent, e))?;
        let lock = parent.join(format!(".{name}.lock"));
        let mut tries = 0;
        loop {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&lock)
            {
                Ok(mut f) => {
                    let _ = writeln!(f, "{}", std::process::id());
                    break;
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    // A lock left by a process that was killed is removed,
                    // with that process's temporary directories.
                    if tries == 0 && remove_stale(&lock, &parent, &name) {
                        tries += 1;
                        continue;
                    }
                    return Err(InputError::option(
                        &shown,
                        &format!(
                            "another run is writing it (lock {}; remove it if no run is)",
                            lock.display()
                        ),
                    )
                    .into());
                }
                Err(e) => return Err(Error::io("create the lock", &lock, e)),
            }
        }
        let tmp = parent.join(unique("tmp", &name));
        if let Err(e) = std::fs::create_dir(&tmp) {
            let _ = std::fs::remove_file(&lock);
            return Err(Error::io("create", &tmp, e));
        }
        Ok(Self {
            out: target,
            tmp,
            lock,
            committed: false,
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

    /// Moves the set into place, replacing a previous `out`.
    ///
    /// # Errors
    /// [`Error::Io`] when a rename fails (the previous `out` is then kept).
    pub fn commit(mut self) -> Result<(), Error> {
        let old = if self.out.exists() {
            let name = self
                .out
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "out".into());
            let old = parent_of(&self.out).join(unique("old", &name));
            std::fs::rename(&self.out, &old).map_err(|e| Error::io("move aside", &self.out, e))?;
            Some(old)
        } else {
            None
        };
        if let Err(e) = std::fs::rename(&self.tmp, &self.out) {
            if let Some(o) = &old {
                let _ = std::fs::rename(o, &self.out);
            }
            return Err(Error::io("move into place", &self.out, e));
        }
        self.committed = true;
        if let Some(o) = old {
            let _ = std::fs::remove_dir_all(o);
        }
        Ok(())
    }
}

impl Drop for DirectorySet {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
        let _ = std::fs::remove_file(&self.lock);
    }
}
