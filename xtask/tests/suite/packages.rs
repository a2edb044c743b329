//! The library crates package for crates.io: each package holds its license
//! files, its manifest and sources, and nothing generated (no figures, no
//! build output, no pending snapshots), and no manifest names a placeholder.
//! `cargo package -p vsc-core -p vsc-plants -p vsc-laws -p alv-pitch` builds
//! each from its package (docs/outputs.md, "Packages"); this test lists them,
//! which takes no build.

use std::path::Path;
use std::process::Command;

/// The crates published as libraries, in dependency order.
const LIBRARIES: [&str; 4] = ["vsc-core", "vsc-plants", "vsc-laws", "alv-pitch"];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap()
}

/// The files `cargo package` puts into the package of `krate`.
fn listed(krate: &str) -> Vec<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let o = Command::new(cargo)
        .current_dir(root())
        .args([
            "package",
            "--list",
            "--no-verify",
            "--offline",
            "--allow-dirty",
            "-p",
            krate,
        ])
        .output()
        .expect("cargo package --list");
    assert!(
        o.status.success(),
        "cargo package --list -p {krate}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(String::from)
        .collect()
}

#[test]
fn the_library_crates_package_with_their_licenses_and_nothing_generated() {
    for krate in LIBRARIES {
        let files = listed(krate);
        for f in ["Cargo.toml", "LICENSE-MIT", "LICENSE-APACHE", "src/lib.rs"] {
            assert!(
                files.iter().any(|x| x == f),
                "{krate}'s package lacks {f}: {files:?}"
            );
        }
        for f in &files {
            assert!(
                !(f.starts_with("target/")
                    || f.starts_with("figures/")
                    || f.ends_with(".png")
                    || f.ends_with(".svg")
                    || f.ends_with(".snap.new")
                    || f.ends_with(".pending-snap")),
                "{krate}'s package holds {f}"
            );
        }
        // Each license is the text, not a dangling link.
        for l in ["LICENSE-MIT", "LICENSE-APACHE"] {
            let text = std::fs::read_to_string(root().join(krate).join(l)).unwrap();
            assert!(text.contains(if l == "LICENSE-MIT" {
                "MIT License"
            } else {
                "Apache License"
            }));
        }
    }
}

#[test]
fn no_manifest_names_a_placeholder_and_every_path_dependency_has_a_version() {
    let ws = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    assert!(!ws.contains("example.invalid"), "a placeholder URL in Cargo.toml");
    // The workspace's own version ([workspace.package], the first `version`).
    let version = ws
        .lines()
        .find_map(|l| l.strip_prefix("version = "))
        .expect("[workspace.package] version");
    for krate in LIBRARIES {
        let line = ws
            .lines()
            .find(|l| l.starts_with(&format!("{krate} = ")))
            .unwrap_or_else(|| panic!("{krate} in [workspace.dependencies]"));
        assert!(
            line.contains(&format!("version = {version}")),
            "{line} (the workspace is {version})"
        );
    }
}
