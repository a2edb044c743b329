//! The committed reproduction outputs are what the code produces: the
//! metrics table (rounded to 4 significant digits, so one-ulp noise cannot
//! move it) is recomputed and compared with `figures/metrics.md`, and the
//! reproduction notes (docs/reproduction.md) embed that very table. Regenerate with
//! `cargo xtask reproduce-figures` and paste the table into docs/reproduction.md.

use std::path::Path;

use alv_pitch::cases::{cases, metrics_markdown, run_case, sig};
use alv_pitch::Scenario;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap()
}

#[test]
fn committed_metrics_table_is_what_the_code_produces() {
    let rows: Vec<_> = cases(&Scenario::default())
        .into_iter()
        .map(|c| {
            let m = run_case(&c, 0).unwrap().metrics;
            (c, m)
        })
        .collect();
    let fresh = metrics_markdown(&rows);
    let committed = std::fs::read_to_string(root().join("figures/metrics.md")).unwrap();
    assert_eq!(
        committed, fresh,
        "figures/metrics.md is stale: run cargo xtask reproduce-figures"
    );
    let notes = std::fs::read_to_string(root().join("docs/reproduction.md")).unwrap();
    assert!(
        notes.contains(&fresh),
        "docs/reproduction.md does not embed figures/metrics.md"
    );
}

#[test]
fn every_figure_is_committed_in_both_formats() {
    for f in [
        "fig1_coefficients",
        "fig2_pitch_program",
        "fig3_disturbances",
        "fig4_csm",
        "fig5_dsm",
        "fig6_w_indices",
        "fig7_margins",
        "fig8_poles",
        "fig9_csm_vs_dsm",
    ] {
        let png = std::fs::read(root().join(format!("figures/{f}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{f}.png is not a PNG");
        assert!(png.len() > 20_000, "{f}.png looks empty");
        let svg = std::fs::read_to_string(root().join(format!("figures/{f}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("Figure"),
            "{f}.svg has no title text"
        );
    }
}

#[test]
fn significant_digits() {
    assert_eq!(sig(68.744125, 4), "68.74");
    assert_eq!(sig(0.00011066, 4), "1.107e-4");
    assert_eq!(sig(4056.4, 4), "4056");
    assert_eq!(sig(0.0, 4), "0");
}

#[test]
fn reproduce_figures_writes_every_file_and_reproduces_the_committed_ones() {
    let out = std::env::temp_dir().join(format!("xtask-repro-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["reproduce-figures", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let mut names: Vec<String> = ["metrics.md", "metrics.json"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for f in [
        "fig1_coefficients",
        "fig2_pitch_program",
        "fig3_disturbances",
        "fig4_csm",
        "fig5_dsm",
        "fig6_w_indices",
        "fig7_margins",
        "fig8_poles",
        "fig9_csm_vs_dsm",
    ] {
        names.push(format!("{f}.svg"));
        names.push(format!("{f}.png"));
    }
    for n in &names {
        let fresh = std::fs::read(out.join(n)).unwrap_or_else(|_| panic!("{n} not written"));
        let committed = std::fs::read(root().join("figures").join(n)).unwrap();
        assert!(
            fresh == committed,
            "figures/{n} is not what the code draws: run cargo xtask reproduce-figures"
        );
    }
    // The margins along the flight: one row a second, the columns of
    // docs/analysis.md, every law stable in its boundary layer.
    for law in ["csm", "dsm"] {
        let text = std::fs::read_to_string(out.join(format!("margins_{law}.csv"))).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 102, "margins_{law}.csv");
        let head: Vec<&str> = lines[0].split(',').collect();
        let stable = head.iter().position(|h| *h == "stable").unwrap();
        assert!(
            lines[1..].iter().all(|l| l.split(',').nth(stable) == Some("1")),
            "margins_{law}.csv"
        );
        assert!(root().join(format!("figures/margins_{law}.csv")).exists());
    }
    // Bad arguments are bad input.
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["reproduce-figures", "--bogus"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn the_docs_show_every_figure_and_the_first_command_shows_progress() {
    let notes = std::fs::read_to_string(root().join("docs/reproduction.md")).unwrap();
    for k in 1..=9 {
        let shown = notes
            .lines()
            .any(|l| l.contains(&format!("](../figures/fig{k}_")) && l.contains(".png)"));
        assert!(shown, "docs/reproduction.md does not show Figure {k}");
    }
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    assert!(
        readme.contains("](figures/fig9_csm_vs_dsm.png)"),
        "README.md does not show Figure 9"
    );
    // The alias of the first command does not hide cargo's build progress.
    let config = std::fs::read_to_string(root().join(".cargo/config.toml")).unwrap();
    let alias = config.lines().find(|l| l.starts_with("xtask")).unwrap();
    assert!(!alias.contains("--quiet") && !alias.contains(" -q"), "{alias}");
}
