//! `cargo xtask test`: every test of the workspace, then the Python module's.
//!
//! 1. `cargo test --workspace` (the Rust tests, snapshots and examples).
//! 2. A virtual environment under `target/py-venv` with maturin, numpy,
//!    pytest, python-control and Dask (distributed), made once from the machine's `python3`
//!    (>= 3.9) and kept (a stamp file records what was installed).
//! 3. `maturin develop` of `vsc-py` into it, in the dev profile that the
//!    Rust tests built (the module reuses their artifacts).
//! 4. `pytest vsc-py/tests`, with the command-line tool the tests compare
//!    against (`ALV_PITCH_BIN`, the dev build of step 1).
//!
//! 5. The packages: `maturin build --release` writes one abi3 wheel (the
//!    one a team shares) and `maturin sdist` the source distribution under
//!    `target/wheels`. Each is installed into a fresh environment
//!    (`target/wheel-venv`; `target/sdist-venv`, where pip builds the sdist
//!    from source as it would for a user), which imports `vsc` and runs the
//!    pytest of the README's Python snippet from outside the source tree. It
//!    costs two release builds (a few CPU-minutes each), so it runs under CI
//!    (`CI=true`) or with `--wheel`, and says that it is skipped otherwise.
//!
//! `--rust` runs step 1 only, `--python` steps 2 to 4 only, `--wheel` step
//! 5 only. Arguments after `--` go to pytest. `--deploy` runs the Slurm
//! recipe on a one-node Slurm ([`crate::deploy`]; `.ci/run` runs it after
//! the README's command).

use std::path::{Path, PathBuf};
use std::process::Command;

/// What the environment holds: changing this list remakes it.
const REQUIREMENTS: &[&str] = &[
    "maturin>=1.7,<2",
    "numpy>=1.21",
    "pytest>=7",
    "control>=0.10",
    "dask[distributed]>=2023.1",
];

/// `python -m pip install`, quiet, without writing the bytecode of every
/// module it installs (scipy's and matplotlib's alone were about 10 of its 17
/// CPU-seconds): Python compiles a module when it is first imported, and
/// pytest imports a few of them.
const PIP_INSTALL: &[&str] = &[
    "-m",
    "pip",
    "install",
    "--quiet",
    "--disable-pip-version-check",
    "--no-compile",
];

/// The usage line of the command.
pub const USAGE: &str =
    "usage: cargo xtask test [--rust | --python | --wheel | --deploy] [-- PYTEST-ARGS...]";

/// Which steps to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Part {
    All,
    Rust,
    Python,
    Wheel,
    Deploy,
}

/// A failed step: its message and exit code.
pub struct Failed {
    /// What went wrong.
    pub message: String,
    /// The exit code (a failed child's own, 2 for bad arguments).
    pub code: u8,
}

pub(crate) fn failed(message: impl Into<String>, code: u8) -> Failed {
    Failed {
        message: message.into(),
        code,
    }
}

/// Runs `cmd`, failing with `what` and the child's exit code.
pub(crate) fn run(what: &str, cmd: &mut Command) -> Result<(), Failed> {
    eprintln!("xtask test: {what}");
    let status = cmd
        .status()
        .map_err(|e| failed(format!("{what}: cannot start {:?}: {e}", cmd.get_program()), 1))?;
    if status.success() {
        Ok(())
    } else {
        let code = status.code().map_or(1, |c| c.clamp(1, 255) as u8);
        Err(failed(format!("{what} failed ({status})"), code))
    }
}

/// The `python3` to make the environment with: `PYTHON`, or `python3` on
/// the path.
fn python() -> String {
    std::env::var("PYTHON").unwrap_or_else(|_| "python3".into())
}

/// Builds the command-line tool (the dev build the tests run) and returns
/// its path.
fn tool(cargo: &str, root: &Path, target: &Path) -> Result<PathBuf, Failed> {
    run(
        "cargo build --bin alv-pitch",
        Command::new(cargo).current_dir(root).args([
            "build",
            "--quiet",
            "-p",
            "alv-pitch-cli",
            "--bin",
            "alv-pitch",
        ]),
    )?;
    Ok(target.join("debug").join("alv-pitch"))
}

/// Makes (once) the environment at `venv` and returns its interpreter.
fn environment(venv: &Path) -> Result<PathBuf, Failed> {
    let py = venv.join("bin").join("python");
    let stamp = venv.join("vsc-requirements.txt");
    let want = REQUIREMENTS.join("\n");
    if py.is_file() && std::fs::read_to_string(&stamp).is_ok_and(|s| s == want) {
        return Ok(py);
    }
    let base = python();
    let version = Command::new(&base)
        .args(["-c", "import sys, venv; print(sys.version_info >= (3, 9))"])
        .output()
        .map_err(|e| {
            failed(
                format!("the Python module's tests need CPython >= 3.9 with venv: cannot start {base}: {e} (set PYTHON to an interpreter)"),
                1,
            )
        })?;
    if String::from_utf8_lossy(&version.stdout).trim() != "True" {
        return Err(failed(
            format!(
                "the Python module's tests need CPython >= 3.9 with venv; {base} says: {}{}",
                String::from_utf8_lossy(&version.stdout).trim(),
                String::from_utf8_lossy(&version.stderr).trim()
            ),
            1,
        ));
    }
    run(
        &format!("a virtual environment at {}", venv.display()),
        Command::new(&base).args(["-m", "venv", "--clear"]).arg(venv),
    )?;
    run(
        &format!("pip install {}", REQUIREMENTS.join(" ")),
        Command::new(&py).args(PIP_INSTALL).args(REQUIREMENTS),
    )?;
    std::fs::write(&stamp, want).map_err(|e| failed(format!("cannot write {}: {e}", stamp.display()), 1))?;
    Ok(py)
}

/// The features `cargo tree` resolves for each package (`name version`),
/// with the edges `edges`, for the package `package` or the whole workspace.
fn features(
    cargo: &str,
    root: &Path,
    package: Option<&str>,
    edges: &str,
) -> Option<std::collections::BTreeMap<String, Vec<String>>> {
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root).args([
        "tree", "--quiet", "--prefix", "none", "-f", "{p} {f}", "-e", edges,
    ]);
    match package {
        Some(p) => cmd.args(["-p", p]),
        None => cmd.arg("--workspace"),
    };
    let out = cmd.output().ok().filter(|o| o.status.success())?;
    let mut map = std::collections::BTreeMap::<String, Vec<String>>::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let parts: Vec<&str> = line.split_whitespace().collect();
        if parts.len() < 2 {
            continue;
        }
        let entry = map.entry(format!("{} {}", parts[0], parts[1])).or_default();
        if let Some(f) = parts.last().filter(|f| parts.len() > 2 && !f.starts_with('(')) {
            for x in f.split(',') {
                if !entry.iter().any(|e| e == x) {
                    entry.push(x.to_string());
                }
            }
        }
        entry.sort();
    }
    Some(map)
}

/// The crates that package `package` alone (with the edges `edges`)
/// resolves with other features than the test build, each with both sets
/// (`None` when cargo tree cannot run).
fn differing_features(cargo: &str, root: &Path, package: &str, edges: &str) -> Option<Vec<String>> {
    let alone = features(cargo, root, Some(package), edges)?;
    let all = features(cargo, root, None, "normal,build,dev")?;
    Some(
        alone
            .iter()
            .filter(|(k, v)| all.get(*k).is_some_and(|w| w != *v))
            .map(|(k, v)| {
                format!(
                    "{k} ({} alone, {} in the test build)",
                    v.join(","),
                    all[k].join(",")
                )
            })
            .collect(),
    )
}

/// Checks that the packages the README's commands select alone (`cargo
/// xtask reproduce-figures`: xtask; `cargo run -p alv-pitch-cli`; `cargo run -p
/// vsc-laws --example ..`, with its dev-dependencies) resolve every
/// dependency with the test build's features, so that no crate is built
/// twice (xtask/workspace-hack/Cargo.toml); warns for vsc-py (then
/// `maturin develop` rebuilds its dependencies).
fn check_features(cargo: &str, root: &Path) -> Result<(), Failed> {
    for (package, edges) in [
        ("xtask", "normal,build"),
        ("alv-pitch-cli", "normal,build"),
        ("vsc-laws", "normal,build,dev"),
    ] {
        if let Some(d) = differing_features(cargo, root, package, edges).filter(|d| !d.is_empty()) {
            return Err(failed(
                format!(
                    "cargo build -p {package} resolves other features than the test build, so the README's \
                     commands build these crates twice; add them to xtask/workspace-hack/Cargo.toml: {}",
                    d.join("; ")
                ),
                1,
            ));
        }
    }
    if let Some(d) = differing_features(cargo, root, "vsc-py", "normal,build").filter(|d| !d.is_empty()) {
        eprintln!(
            "xtask test: warning: vsc-py alone resolves other features than the test build, so maturin \
             rebuilds its dependencies; add them to vsc-py/Cargo.toml: {}",
            d.join("; ")
        );
    }
    Ok(())
}

/// Runs the command with its arguments (after `test`).
pub fn main(root: &Path, args: &[String]) -> Result<(), Failed> {
    let (ours, pytest_args) = match args.iter().position(|a| a == "--") {
        Some(i) => (&args[..i], &args[i + 1..]),
        None => (args, &[][..]),
    };
    let mut part = Part::All;
    for a in ours {
        part = match (a.as_str(), part) {
            ("--rust", Part::All) => Part::Rust,
            ("--python", Part::All) => Part::Python,
            ("--wheel", Part::All) => Part::Wheel,
            ("--deploy", Part::All) => Part::Deploy,
            ("--rust" | "--python" | "--wheel" | "--deploy", _) => {
                return Err(failed(
                    format!("give one of --rust, --python, --wheel, --deploy\n{USAGE}"),
                    2,
                ))
            }
            (other, _) => return Err(failed(format!("unknown argument {other}\n{USAGE}"), 2)),
        };
    }
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from);
    if part == Part::Wheel {
        return wheel(root, &target);
    }
    if part == Part::Deploy {
        return crate::deploy::main(&cargo, root, &target);
    }
    if matches!(part, Part::All | Part::Rust) {
        check_features(&cargo, root)?;
        run(
            "cargo test --workspace",
            Command::new(&cargo)
                .current_dir(root)
                .args(["test", "--workspace"]),
        )?;
    }
    if part == Part::Rust {
        return Ok(());
    }
    let venv = target.join("py-venv");
    let py = environment(&venv)?;
    let bin = venv.join("bin");
    let path = std::env::join_paths(
        std::iter::once(bin.clone())
            .chain(std::env::var_os("PATH").map_or_else(Vec::new, |p| std::env::split_paths(&p).collect())),
    )
    .map_err(|e| failed(format!("PATH: {e}"), 1))?;
    // The binary the tests compare against: step 1 builds it (alv-pitch-cli's
    // integration tests run it); `--python` alone builds it if need be.
    let alv_pitch = target.join("debug").join("alv-pitch");
    if part == Part::Python || !alv_pitch.is_file() {
        tool(&cargo, root, &target)?;
    }
    run(
        "maturin develop (vsc-py)",
        Command::new(bin.join("maturin"))
            .current_dir(root.join("vsc-py"))
            .env("VIRTUAL_ENV", &venv)
            .env("PATH", &path)
            .args(["develop", "--quiet"]),
    )?;
    run(
        "pytest vsc-py/tests",
        Command::new(&py)
            .current_dir(root.join("vsc-py"))
            .env("ALV_PITCH_BIN", &alv_pitch)
            .env("PATH", &path)
            .args(["-m", "pytest", "-q", "tests"])
            .args(pytest_args),
    )?;
    if part == Part::Python {
        return Ok(());
    }
    if std::env::var_os("CI").is_some_and(|v| v == "true") {
        wheel(root, &target)
    } else {
        eprintln!(
            "xtask test: the release wheel's test skipped (a release build of vsc-py, a few CPU-minutes): \
             CI=true runs it, or `cargo xtask test --wheel` alone"
        );
        Ok(())
    }
}

/// The pytest of the README's Python snippet, which the wheel's test runs
/// against the installed wheel.
const SNIPPET_TEST: &str = "tests/test_study.py::test_the_readme_python_snippet_runs";

/// Step 5: `maturin build --release` (one abi3 wheel) and `maturin sdist`
/// (the source distribution), each installed into a fresh environment that runs
/// the README's Python snippet from outside the source tree: the wheel as a
/// team shares it, the sdist as pip builds it from source (a release build
/// in pip's own temporary directory).
fn wheel(root: &Path, target: &Path) -> Result<(), Failed> {
    // maturin from the test environment (made if need be).
    let py = environment(&target.join("py-venv"))?;
    let maturin = py.with_file_name("maturin");
    let out = target.join("wheels");
    if out.is_dir() {
        for e in std::fs::read_dir(&out)
            .map_err(|e| failed(format!("{}: {e}", out.display()), 1))?
            .flatten()
        {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.ends_with(".whl") || name.ends_with(".tar.gz") {
                std::fs::remove_file(e.path())
                    .map_err(|e| failed(format!("cannot clear an old package: {e}"), 1))?;
            }
        }
    }
    // The wheel from the tree, the sdist apart: `maturin build --sdist`
    // builds its wheel from the unpacked sdist, whose files maturin stamps
    // with one 2006 time (see `installed`).
    run(
        "maturin build --release (vsc-py)",
        Command::new(&maturin)
            .current_dir(root.join("vsc-py"))
            .args(["build", "--release", "--quiet", "--out"])
            .arg(&out),
    )?;
    run(
        "maturin sdist (vsc-py)",
        Command::new(&maturin)
            .current_dir(root.join("vsc-py"))
            .args(["sdist", "--out"])
            .arg(&out),
    )?;
    let packages: Vec<PathBuf> = std::fs::read_dir(&out)
        .map_err(|e| failed(format!("{}: {e}", out.display()), 1))?
        .flatten()
        .map(|e| e.path())
        .collect();
    let one = |ext: &str| -> Result<PathBuf, Failed> {
        let found: Vec<&PathBuf> = packages
            .iter()
            .filter(|p| p.to_string_lossy().ends_with(ext))
            .collect();
        match found[..] {
            [p] => Ok(p.clone()),
            _ => Err(failed(
                format!("maturin wrote {} {ext} files, not one: {found:?}", found.len()),
                1,
            )),
        }
    };
    let (whl, sdist) = (one(".whl")?, one(".tar.gz")?);
    let name = |p: &Path| {
        p.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    if !name(&whl).contains("-abi3-") {
        return Err(failed(
            format!(
                "the wheel {} is not abi3 (one wheel for every CPython >= 3.9)",
                name(&whl)
            ),
            1,
        ));
    }
    installed(root, &target.join("wheel-venv"), &whl, "the wheel")?;
    installed(root, &target.join("sdist-venv"), &sdist, "the sdist")
}

/// Installs `package` into a fresh environment at `venv` and runs, from
/// outside the source tree, `import vsc` (which must be the installed one)
/// and the README's Python snippet. An sdist is built by pip from source in
/// its own temporary directory: `CARGO_TARGET_DIR` is removed from its
/// environment, since maturin's sdist stamps every file with one old time
/// and cargo would take a shared target's stale artifacts for fresh.
fn installed(root: &Path, venv: &Path, package: &Path, what: &str) -> Result<(), Failed> {
    let name = package
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    run(
        &format!("a fresh environment at {}", venv.display()),
        Command::new(python()).args(["-m", "venv", "--clear"]).arg(venv),
    )?;
    let vpy = venv.join("bin").join("python");
    let outside = std::env::temp_dir();
    run(
        &format!("pip install {name} pytest"),
        Command::new(&vpy)
            .current_dir(&outside)
            .env_remove("CARGO_TARGET_DIR")
            .args(PIP_INSTALL)
            .arg(package)
            .arg("pytest>=7"),
    )?;
    run(
        &format!("import vsc from {what}"),
        Command::new(&vpy).current_dir(&outside).args([
            "-c",
            "import vsc; assert 'site-packages' in vsc.__file__, vsc.__file__; print('vsc from', vsc.__file__)",
        ]),
    )?;
    run(
        &format!("the README's Python snippet on {what}"),
        Command::new(&vpy)
            .current_dir(&outside)
            .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
            .arg(root.join("vsc-py").join(SNIPPET_TEST)),
    )
}
