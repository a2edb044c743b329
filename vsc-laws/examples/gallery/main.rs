//! The catalogue's gallery: every manifold of vsc-laws on one benchmark
//! plant (the double integrator with a matched and an unmatched
//! disturbance), with a comparable reaching law; a table (reaching time,
//! steady error, chattering as the total variation of `u`, peak `|u|`,
//! frozen-time phase and delay margins where the loop can be linearised)
//! and a figure.
//!
//! ```text
//! cargo run --release -p vsc-laws --example gallery [-- --out DIR]
//! ```
//!
//! prints the table and writes `DIR/gallery.md` and `DIR/gallery.svg`
//! (`DIR` = `target/gallery` unless given; `cargo xtask reproduce-figures`
//! writes the copy the docs show into `figures/`). It uses only the public API:
//! nothing here is an item a user crate could not write.

mod table;

use std::path::PathBuf;
use std::process::ExitCode;

use plotters::prelude::*;

use table::{fly_all, render, Row, F1_START, T_END};

/// tab10: ten colours told apart in print.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let mut out = PathBuf::from("target/gallery");
    while let Some(a) = args.next() {
        match (a.as_str(), args.next()) {
            ("--out", Some(dir)) => out = PathBuf::from(dir),
            ("--out", None) => {
                eprintln!("gallery: --out needs a directory");
                return ExitCode::from(2);
            }
            (other, _) => {
                eprintln!("gallery: unknown argument {other:?} (usage: gallery [--out DIR])");
                return ExitCode::from(2);
            }
        }
    }
    match run(&out) {
        Ok(text) => {
            print!("{text}");
            eprintln!("gallery: wrote {0}/gallery.md and {0}/gallery.svg", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("gallery: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Flies the gallery, writes `dir/gallery.md` and `dir/gallery.svg`, and
/// returns the table (`cargo xtask reproduce-figures` calls this, compiled
/// into its own build, so that the figures build nothing twice).
///
/// # Errors
/// A sentence naming the file that could not be written or drawn.
pub fn run(dir: &std::path::Path) -> Result<String, String> {
    let rows = fly_all();
    let text = render(&rows);
    write(dir, &rows, &text)?;
    Ok(text)
}

/// Writes the table and the figure into `dir`, each through a temporary
/// file renamed into place (a failure leaves the old file whole).
fn write(dir: &std::path::Path, rows: &[Row], text: &str) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let svg = figure(rows).map_err(|e| format!("cannot draw the figure: {e}"))?;
    for (name, body) in [("gallery.md", text), ("gallery.svg", svg.as_str())] {
        let path = dir.join(name);
        let tmp = dir.join(format!(".{name}.tmp"));
        std::fs::write(&tmp, body).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
        std::fs::rename(&tmp, &path).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    Ok(())
}

/// Two panels: `x1(t)` and `|sigma(t)|` (log), one curve per row.
fn figure(rows: &[Row]) -> Result<String, Box<dyn std::error::Error>> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| "cannot register the DejaVu Sans font")?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 900)).into_drawing_area();
        root.fill(&WHITE)?;
        let (top, bottom) = root.split_vertically(430);
        let title = format!(
            "The catalogue on the double integrator: matched f2 = 0.3 + 0.5 sin 3t, unmatched f1 = 0.2 from {F1_START} s"
        );
        let (lo, hi) = rows
            .iter()
            .flat_map(|r| r.curve.iter().map(|p| p.1))
            .fold((0.0f64, 1.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let pad = 0.05 * (hi - lo);
        let mut x1 = ChartBuilder::on(&top)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..T_END, (lo - pad)..(hi + pad))?;
        x1.configure_mesh()
            .x_desc("t (s)")
            .y_desc("x1")
            .x_label_formatter(&|v| format!("{v:.0}"))
            // (a tick at 0 computed as -1e-17 is "0.0", not "-0.0")
            .y_label_formatter(&|v| format!("{:.1}", if v.abs() < 1e-9 { 0.0 } else { *v }))
            .label_style(("sans-serif", 13))
            .draw()?;
        for (i, r) in rows.iter().enumerate() {
            let c = COLOURS[i % COLOURS.len()];
            x1.draw_series(LineSeries::new(
                r.curve.iter().map(|p| (p.0, p.1)),
                c.stroke_width(2),
            ))?
            .label(r.name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(2)));
        }
        // When the unmatched f1 starts.
        let onset = RGBColor(90, 90, 90);
        x1.draw_series(DashedLineSeries::new(
            [(F1_START, lo - pad), (F1_START, hi + pad)],
            6,
            4,
            onset.stroke_width(1),
        ))?;
        x1.draw_series(std::iter::once(Text::new(
            "f1 on",
            (F1_START + 0.1, hi),
            ("sans-serif", 13).into_font().color(&onset),
        )))?;
        x1.configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 12))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()?;
        let floor = 1e-8;
        let mut s = ChartBuilder::on(&bottom)
            .caption(
                "|sigma| (each manifold in its own unit), floored at 1e-8",
                ("sans-serif", 16),
            )
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..T_END, (floor..10f64).log_scale())?;
        s.configure_mesh()
            .x_desc("t (s)")
            .y_desc("|sigma|")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(("sans-serif", 13))
            .draw()?;
        s.draw_series(DashedLineSeries::new(
            [(F1_START, floor), (F1_START, 10.0)],
            6,
            4,
            onset.stroke_width(1),
        ))?;
        for (i, r) in rows.iter().enumerate() {
            let c = COLOURS[i % COLOURS.len()];
            s.draw_series(LineSeries::new(
                r.curve.iter().map(|p| (p.0, p.2.max(floor))),
                c.stroke_width(1),
            ))?;
        }
        root.present()?;
    }
    Ok(svg)
}

/// `cargo test` runs these (`test = true` in Cargo.toml): the table as a
/// snapshot and as the committed `figures/gallery.md`, and the facts each
/// row must show whatever its digits.
#[cfg(test)]
mod tests {
    use super::table::{fly_all, render, Row};

    fn row<'a>(rows: &'a [Row], prefix: &str) -> &'a Row {
        rows.iter()
            .find(|r| r.name.starts_with(prefix))
            .expect("a gallery row")
    }

    #[test]
    fn the_gallery_table_is_the_snapshot_and_each_row_shows_its_manifolds_property() {
        let rows = fly_all();
        // The unmatched f1 = 0.2: a static manifold keeps x1 = f1 / lambda = 0.1
        // (plus the layer's share), the dynamic one integrates it away, the
        // integral manifold keeps its nominal loop's f1 k2 / k1 = 0.2.
        let csm = row(&rows, "conventional, sigma");
        assert!((csm.steady - 0.1).abs() < 0.005, "{}", csm.steady);
        let dsm = row(&rows, "dynamic");
        assert!(dsm.steady < csm.steady / 100.0, "{}", dsm.steady);
        let integral = row(&rows, "integral");
        assert_eq!(integral.reaching, 0.0, "sigma(0) = 0: no reaching phase");
        assert!((integral.steady - 0.2).abs() < 0.01, "{}", integral.steady);
        // The terminal forms pull x1 closer than the linear manifold does:
        // on their manifold (f1 / beta)^(1/gamma) = 0.01, not 0.1.
        for prefix in ["terminal", "fast terminal"] {
            let t = row(&rows, prefix);
            assert!(t.steady < csm.steady / 3.0, "{prefix}: {}", t.steady);
        }
        // Gao's law switches at every step (its quasi-sliding mode): a
        // chattering command, where the boundary-layer rows are smooth.
        let gao = row(&rows, "sampled");
        assert!(gao.tv_u > 1000.0 * csm.tv_u, "{} vs {}", gao.tv_u, csm.tv_u);
        // Margins where the loop is linear at its end: the layer's crossover
        // rho / eps = 200 rad/s gives a delay margin near (pi/2) / 200 = 7.9 ms.
        for r in [csm, dsm, integral] {
            let dm = *r.delay_margin.as_ref().expect("a delay margin");
            assert!((dm - 7.85).abs() < 0.5, "{}: {dm} ms", r.name);
        }
        assert!(
            row(&rows, "terminal").delay_margin.is_err(),
            "saturated at its end"
        );
        let text = render(&rows);
        // The committed copy (figures/gallery.md, written by `cargo xtask
        // reproduce-figures`) is what the code produces.
        let committed =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../figures/gallery.md"))
                .expect("figures/gallery.md");
        assert_eq!(
            committed, text,
            "figures/gallery.md is stale: run cargo xtask reproduce-figures"
        );
        insta::assert_snapshot!("table", text);
    }
}
