//! What the tests of the tool share: the binary under test, fresh
//! scratch directories, and the default scenario with one value changed.
// Each test file uses what it needs of this module.
#![allow(dead_code)]

use std::path::PathBuf;

use alv_pitch::scenario::DEFAULT_TOML;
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

/// The default TOML (its comments kept) with `key = value` in `[section]`:
/// the first line of that key in that table replaced.
pub fn with(section: &str, key: &str, value: &str) -> String {
    let mut out = String::new();
    let mut here = false;
    let mut done = false;
    for line in DEFAULT_TOML.lines() {
        if line.starts_with('[') {
            here = line.split('#').next().unwrap().trim() == format!("[{section}]");
        }
        if here && !done && line.split('=').next().map(str::trim) == Some(key) {
            out.push_str(&format!("{key} = {value}\n"));
            done = true;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(done, "{section}.{key} not in the default scenario");
    out
}
