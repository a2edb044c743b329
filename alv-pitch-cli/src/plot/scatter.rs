//! A scatter figure, each point coloured by a value.

use plotters::coord::Shift;
use plotters::prelude::*;

use alv_pitch::error::DrawError;

use super::axis::Ticks;
use super::sentence;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Points of one scatter panel, each with a colour value in `[0, 1]`.
pub struct ScatterPanel<'a> {
    /// Panel caption.
    pub caption: &'a str,
    /// X-axis label with unit.
    pub xlabel: &'a str,
    /// Y-axis label with unit.
    pub ylabel: &'a str,
    /// Abscissae (drawn on a log axis; values that are not positive are left out).
    pub x: &'a [f64],
    /// Ordinates.
    pub y: &'a [f64],
    /// Colour values in `[0, 1]` (dark blue to yellow).
    pub c: &'a [f64],
    /// The y range.
    pub y_range: (f64, f64),
}

/// A scatter figure: a title and panels on a grid, x on a log axis, each
/// point coloured by a value (time, say).
pub struct Scatter<'a> {
    /// Title.
    pub title: &'a str,
    /// Panels, filled row by row.
    pub panels: Vec<ScatterPanel<'a>>,
    /// Grid `(rows, cols)`.
    pub grid: (usize, usize),
    /// The colour bar: what the colour encodes, with its unit, and the
    /// values at the two ends of the map (colour value 0 and 1).
    pub colour_bar: (&'a str, f64, f64),
}

/// The width of the colour bar's strip at the right of the figure, px.
const BAR_STRIP: u32 = 120;

/// A perceptually ordered colour map (viridis, by its anchors) at `v` in `[0, 1]`.
pub fn colour(v: f64) -> RGBColor {
    const ANCHORS: [(u8, u8, u8); 5] = [
        (68, 1, 84),
        (59, 82, 139),
        (33, 145, 140),
        (94, 201, 98),
        (253, 231, 37),
    ];
    let v = if v.is_finite() { v.clamp(0.0, 1.0) } else { 0.0 };
    let x = v * (ANCHORS.len() - 1) as f64;
    let i = (x.floor() as usize).min(ANCHORS.len() - 2);
    let f = x - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    let (a, b) = (ANCHORS[i], ANCHORS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The colour bar in `area`: the map from bottom (0) to top (1), labelled
/// with `label` and the values of [`Scatter::colour_bar`] at six ticks.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (label, lo, hi): (&str, f64, f64),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (_, h) = area.dim_in_pixel();
    let (top, bottom) = (70i32, h as i32 - 70);
    let (x0, x1) = (20i32, 44i32);
    let span = (bottom - top).max(1);
    for y in top..bottom {
        let v = f64::from(bottom - y) / f64::from(span);
        area.draw(&Rectangle::new([(x0, y), (x1, y + 1)], colour(v).filled()))?;
    }
    area.draw(&Rectangle::new([(x0, top), (x1, bottom)], BLACK.stroke_width(1)))?;
    let ticks: Vec<f64> = (0..=5).map(|k| lo + (hi - lo) * f64::from(k) / 5.0).collect();
    let fmt = Ticks::linear(&ticks);
    let style = ("sans-serif", 14)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (k, v) in ticks.iter().enumerate() {
        let y = bottom - (f64::from(span) * k as f64 / 5.0).round() as i32;
        area.draw(&PathElement::new(
            vec![(x1, y), (x1 + 5, y)],
            BLACK.stroke_width(1),
        ))?;
        area.draw(&Text::new(fmt.label(*v), (x1 + 8, y), style.clone()))?;
    }
    let title = ("sans-serif", 15)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Bottom));
    area.draw(&Text::new(label.to_string(), (x0 - 8, top - 10), title))
}

pub(super) fn draw_scatter<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    f: &Scatter<'_>,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let err = sentence::<DB::ErrorType>;
    root.fill(&WHITE).map_err(err)?;
    let width = root.dim_in_pixel().0;
    let root = root
        .titled(f.title, super::title_font(f.title, width, 24))
        .map_err(err)?;
    let (plots, strip) = root.split_horizontally(width.saturating_sub(BAR_STRIP));
    colour_bar(&strip, f.colour_bar).map_err(err)?;
    for (area, p) in plots.split_evenly(f.grid).iter().zip(&f.panels) {
        let xs = p.x.iter().copied().filter(|v| v.is_finite() && *v > 0.0);
        let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let (lo, hi) = if lo.is_finite() {
            (lo / 2.0, hi * 2.0)
        } else {
            (0.1, 10.0)
        };
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .caption(p.caption, ("sans-serif", 18))
            .x_label_area_size(42)
            .y_label_area_size(70)
            .build_cartesian_2d((lo..hi).log_scale(), p.y_range.0..p.y_range.1)
            .map_err(err)?;
        let spec = chart.as_coord_spec();
        let (lx, ly) = (
            Ticks::log(&spec.x_spec().key_points(10usize)),
            Ticks::linear(&spec.y_spec().key_points(10usize)),
        );
        let (fx, fy) = (move |v: &f64| lx.label(*v), move |v: &f64| ly.label(*v));
        chart
            .configure_mesh()
            .x_desc(p.xlabel)
            .y_desc(p.ylabel)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        let pts =
            p.x.iter()
                .zip(p.y)
                .zip(p.c)
                .filter(|((x, y), _)| x.is_finite() && **x > 0.0 && y.is_finite());
        chart
            .draw_series(pts.map(|((&x, &y), &c)| Circle::new((x, y), 3, colour(c).filled())))
            .map_err(err)?;
    }
    root.present().map_err(err)
}
