//! Inputs: opened without blocking, regular files only, read bounded.

use std::fs::{File, OpenOptions};
use std::path::Path;

use crate::error::{Error, InputError};

use std::io::Read;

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

/// What kind of file a non-regular file is, for messages ("a directory",
/// "a special file (a FIFO)", ...).
pub fn kind_of(m: &std::fs::Metadata) -> &'static str {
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
