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
