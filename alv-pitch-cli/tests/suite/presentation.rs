//! What the figures and the outputs promise: one tick format per axis,
//! glyphs at their bearings on bitmaps, no negative zero in any output.

use ab_glyph::{Font, FontRef, ScaleFont};
use alv_pitch_cli::output::{json_text, number, push_row};
use alv_pitch_cli::plot::{register_fonts, Drawable, Figure, Glyphs, Line, Panel, Ticks};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

fn labels(t: Ticks, v: &[f64]) -> Vec<String> {
    v.iter().map(|&x| t.label(x)).collect()
}

#[test]
fn a_log_axis_has_one_format_and_labels_that_cannot_run_together() {
    // Nine decades (Fig 9's |theta_e|): decades only, all scientific.
    let ticks: Vec<f64> = (-7..=2)
        .flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(e)))
        .collect();
    let t = Ticks::log(&ticks);
    let l = labels(t, &[1e-7, 2e-7, 1e-4, 1e-3, 0.01, 100.0]);
    assert_eq!(l, ["1e-7", "", "1e-4", "1e-3", "1e-2", "1e2"]);
    // Within [1e-3, 1e5): plain, 1-2-5 on a short axis.
    let ticks: Vec<f64> = (1..=9).map(f64::from).chain([10.0, 20.0, 30.0]).collect();
    let t = Ticks::log(&ticks);
    assert_eq!(
        labels(t, &[1.0, 2.0, 5.0, 9.0, 10.0, 20.0, 30.0]),
        ["1", "2", "5", "", "10", "20", ""]
    );
    // Fig 8's frequencies: 1, 10, 100, 1000, never "1.0".
    let t = Ticks::log(&[1.0, 10.0, 100.0, 1000.0]);
    assert_eq!(labels(t, &[1.0, 10.0, 100.0, 1000.0]), ["1", "10", "100", "1000"]);
}

#[test]
fn a_linear_axis_writes_every_tick_with_the_same_decimals_and_no_minus_zero() {
    let t = Ticks::linear(&[-0.5, 0.0, 0.5, 1.0]);
    assert_eq!(labels(t, &[-0.5, -0.0, 0.5, 1.0]), ["-0.5", "0.0", "0.5", "1.0"]);
    assert_eq!(labels(t, &[-1e-9]), ["0.0"]);
    let t = Ticks::linear(&[0.0, 10.0, 20.0]);
    assert_eq!(labels(t, &[0.0, 10.0, -1e-17]), ["0", "10", "0"]);
}

/// The columns of `rgb` (width `w`) that hold ink, as runs `[start, end)`.
fn ink_runs(rgb: &[u8], w: usize) -> Vec<(usize, usize)> {
    let h = rgb.len() / (3 * w);
    let inked = |x: usize| (0..h).any(|y| rgb[3 * (y * w + x)] < 128);
    let mut runs = Vec::new();
    let mut start = None;
    for x in 0..w {
        match (inked(x), start) {
            (true, None) => start = Some(x),
            (false, Some(s)) => {
                runs.push((s, x));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        runs.push((s, w));
    }
    runs
}

#[test]
fn each_glyph_sits_at_its_pen_position_plus_its_bearing() {
    register_fonts().unwrap();
    let (w, h) = (200u32, 60u32);
    let size = 40.0;
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = Glyphs::new(BitMapBackend::with_buffer(&mut rgb, (w, h))).into_drawing_area();
        let style = ("sans-serif", size).into_font().color(&BLACK);
        root.draw_text("lll", &style, (10, 5)).unwrap();
        root.present().unwrap();
    }
    // Where DejaVu Sans puts the stems of "lll" at 40 px.
    let font = FontRef::try_from_slice(dejavu::sans::regular()).unwrap();
    let scaled = font.as_scaled(size as f32);
    let id = scaled.glyph_id('l');
    let advance = f64::from(scaled.h_advance(id));
    let bearing = f64::from(scaled.h_side_bearing(id));
    let runs = ink_runs(&rgb, w as usize);
    assert_eq!(runs.len(), 3, "three stems: {runs:?}");
    for (k, &(start, _)) in runs.iter().enumerate() {
        let want = 10.0 + bearing + k as f64 * advance;
        // Antialiased edges: within a pixel of the exact position (the
        // bug it replaces put the first stem at 10, without the bearing,
        // and drifted by the truncated advances).
        assert!(
            (start as f64 - want).abs() <= 1.0,
            "stem {k} at {start}, want {want:.2} ({runs:?})"
        );
    }
}

/// The ink's first and last columns, or `None` for a blank image.
fn ink_extent(rgb: &[u8], w: usize) -> Option<(usize, usize)> {
    let runs = ink_runs(rgb, w);
    Some((runs.first()?.0, runs.last()?.1))
}

#[test]
fn bold_text_is_placed_by_the_width_of_the_bold_face() {
    // plotters keeps the regular face's metrics for a font made bold with
    // `.style(Bold)`; the bold face is about 13 % wider, so a centred bold
    // title sat right of the centre, a right-anchored one past its anchor.
    register_fonts().unwrap();
    let (w, h) = (900u32, 60u32);
    let text = "Figure 9: a long bold title, centred (and kerned) at 26 px";
    for (name, anchor, x) in [
        ("centre", HPos::Center, 450),
        ("right", HPos::Right, 880),
        ("left", HPos::Left, 20),
    ] {
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        {
            let root = Glyphs::new(BitMapBackend::with_buffer(&mut rgb, (w, h))).into_drawing_area();
            let style = ("sans-serif", 26.0)
                .into_font()
                .style(FontStyle::Bold)
                .color(&BLACK)
                .pos(Pos::new(anchor, VPos::Top));
            root.draw_text(text, &style, (x, 10)).unwrap();
            root.present().unwrap();
        }
        let (lo, hi) = ink_extent(&rgb, w as usize).expect("the text is drawn");
        let (lo, hi) = (lo as f64, hi as f64);
        // Within two pixels: a glyph's bearing and antialiasing at each end.
        let off = match anchor {
            HPos::Center => 0.5 * (lo + hi) - f64::from(x),
            HPos::Right => hi - f64::from(x),
            HPos::Left => lo - f64::from(x),
        };
        assert!(
            off.abs() <= 2.0,
            "{name}: ink {lo}..{hi}, anchor {x}, off by {off}"
        );
    }
}

#[test]
fn a_figure_keeps_its_title_centred_and_its_last_tick_label_inside_the_image() {
    register_fonts().unwrap();
    // A sweep's values: its axis is ticked every 0.05, labels "0.40" at the end.
    let x = [0.0, 0.05, 0.1, 0.2, 0.4];
    let y: Vec<f64> = x.iter().map(|v| 1.0 + v * v).collect();
    let panel = || Panel::new("y (deg)", vec![Line::new("y", &y)]);
    let title = "Metrics against disturbances.f12_step, a title as wide as a sweep's";
    let fig = Figure::new(
        title,
        "disturbances.f12_step (rad/s^2)",
        &x,
        vec![panel(), panel()],
        (1, 2),
    );
    let (w, h) = (1400u32, 500u32);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    fig.draw_bitmap(Glyphs::new(BitMapBackend::with_buffer(&mut rgb, (w, h))).into_drawing_area())
        .unwrap();
    let band = |y0: u32, y1: u32| rgb[(3 * w * y0) as usize..(3 * w * y1) as usize].to_vec();
    let (lo, hi) = ink_extent(&band(0, 30), w as usize).expect("a title");
    let centre = 0.5 * (lo + hi) as f64;
    assert!((centre - 700.0).abs() <= 2.0, "title ink {lo}..{hi}");
    // The right panel's last tick label ("0.40") is centred on the end of
    // its axis: the image's last columns hold no ink.
    let (_, hi) = ink_extent(&rgb, w as usize).expect("ink");
    assert!(hi <= w as usize - 4, "ink reaches column {hi} of {w}");
}

#[test]
fn no_output_writes_a_negative_zero() {
    assert_eq!(number(-0.0), "0.0");
    assert_eq!(number(-0.05), "-0.05");
    assert_eq!(number(f64::NEG_INFINITY), "-inf");
    let mut row = String::new();
    push_row(&mut row, &[-0.0, 1.5, -2.0]);
    assert_eq!(row, "0.0,1.5,-2.0\n");
    let v = serde_json::json!({"a": [-0.0, -1.0, {"b": -0.0}], "n": 3});
    assert_eq!(
        json_text(&v, false, "test").unwrap(),
        r#"{"a":[0.0,-1.0,{"b":0.0}],"n":3}"#
    );
}

#[test]
fn a_drawing_error_is_typed_and_reads_as_a_sentence() {
    use alv_pitch::error::{DrawError, Error};
    let backend = DrawError::Backend(Box::new(std::io::Error::other("no glyph for U+1F600")));
    for (e, text) in [
        (backend, "the drawing backend failed: no glyph for U+1F600"),
        (DrawError::Shared, "the drawing area is shared"),
        (DrawError::Layout, "the figure's layout does not fit"),
    ] {
        assert_eq!(e.to_string(), text);
        // Inside the CLI's error, the chain says which figure, then why.
        let err = Error::Draw {
            path: "figures/fig7.png".into(),
            source: e,
        };
        assert_eq!(err.to_string(), "cannot draw figures/fig7.png");
        assert_eq!(std::error::Error::source(&err).unwrap().to_string(), text);
        assert_eq!(err.exit_code(), 1);
    }
}

#[test]
fn a_fault_of_the_tool_is_typed_and_says_what_it_was_about() {
    use alv_pitch::error::{Error, Fault};
    let json = serde_json::from_str::<f64>("x").unwrap_err();
    let cases: Vec<(Fault, String)> = vec![
        (
            Fault::Font { bold: false },
            "cannot register the DejaVu Sans font".into(),
        ),
        (
            Fault::Font { bold: true },
            "cannot register the DejaVu Sans Bold font".into(),
        ),
        (
            Fault::Rows {
                runs_rows: 3,
                trace_rows: 2,
                runs: 2,
                laws: 1,
            },
            "wrote 3 runs rows and 2 trace rows for 2 runs of 1 laws".into(),
        ),
        (
            Fault::Column("theta_e_max_deg"),
            "runs.csv has no column theta_e_max_deg".into(),
        ),
        (
            Fault::Percentiles,
            "the percentile selection did not converge".into(),
        ),
        (
            Fault::Grid,
            "the two laws were analysed at different instants".into(),
        ),
        (
            Fault::Json {
                what: "summary.json",
                error: serde_json::from_str::<f64>("x").unwrap_err(),
            },
            format!("summary.json: {json}"),
        ),
    ];
    for (fault, text) in cases {
        let e = Error::Internal(fault);
        assert_eq!(e.to_string(), text);
        assert_eq!(e.exit_code(), 1);
    }
}
