//! What the tests of the tool share: the binary under test and fresh
//! scratch directories.
// Each test file uses what it needs of this module.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

/// The `alv-pitch` binary of this build.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_alv-pitch"))
}

/// An empty directory of its own for `tag` under the system's temporary
/// directory (named by the test process, so that test binaries running at
/// once never share one; within a binary each test gives its own tag).
pub fn fresh(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("alv-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
