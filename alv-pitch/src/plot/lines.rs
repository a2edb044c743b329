//! A figure of curves on panels, on linear or log axes, with shading and
//! legends.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::DrawError;

use super::axis::{axis, decimals, range, runs, tick};
use super::{sentence, Figure, Panel, Style, COLORS};

/// The shading colour of [`Figure::shade`].
const SHADE: RGBColor = RGBColor(253, 236, 206);

/// The mesh, shading, curves and legend of one panel, on linear or log axes.
fn panel<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    f: &Figure<'_>,
    p: &Panel<'_>,
    ranges: ((f64, f64), (f64, f64)),
    first: bool,
) -> Result<(), DrawError>
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let err = sentence::<DB::ErrorType>;
    let ((x0, x1), (y0, y1)) = ranges;
    // The ticks the mesh will label (10 a panel, plotters' default).
    let spec = chart.as_coord_spec();
    let (tx, ty) = (
        spec.x_spec().key_points(10usize),
        spec.y_spec().key_points(10usize),
    );
    let (dx, dy) = ((!f.log_x).then(|| decimals(&tx)), (!p.log).then(|| decimals(&ty)));
    let (fx, fy) = (move |v: &f64| tick(*v, dx), move |v: &f64| tick(*v, dy));
    chart
        .configure_mesh()
        .x_desc(f.xlabel)
        .y_desc(p.ylabel)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(err)?;
    let (shade, shade_label) = f.shade;
    if !shade.is_empty() {
        let s = chart
            .draw_series(
                shade
                    .iter()
                    .map(|&(a, b)| Rectangle::new([(a.max(x0), y0), (b.min(x1), y1)], SHADE.filled())),
            )
            .map_err(err)?;
        if first && !shade_label.is_empty() {
            s.label(shade_label)
                .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 22, y + 6)], SHADE.filled()));
        }
    }
    for (i, l) in p.lines.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        let x = l.x.unwrap_or(f.x);
        match l.style {
            Style::Line | Style::LineMarkers => {
                for (k, run) in runs(x, l.y, f.log_x, p.log).into_iter().enumerate() {
                    if l.style == Style::LineMarkers {
                        chart
                            .draw_series(run.iter().map(|&pt| Circle::new(pt, 4, c.filled())))
                            .map_err(err)?;
                    }
                    let series = chart
                        .draw_series(LineSeries::new(run, c.stroke_width(2)))
                        .map_err(err)?;
                    if k == 0 {
                        series.label(l.label).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(2))
                        });
                    }
                }
            }
            Style::Crosses => {
                let pts: Vec<(f64, f64)> = runs(x, l.y, f.log_x, p.log).into_iter().flatten().collect();
                if !pts.is_empty() {
                    chart
                        .draw_series(pts.into_iter().map(|pt| Cross::new(pt, 7, c.stroke_width(3))))
                        .map_err(err)?
                        .label(l.label)
                        .legend(move |(x, y)| Cross::new((x + 11, y), 6, c.stroke_width(3)));
                }
            }
            Style::BandTo(lower) => {
                let pts: Vec<(f64, f64, f64)> = x
                    .iter()
                    .zip(l.y)
                    .zip(lower)
                    .filter(|((a, b), c)| a.is_finite() && b.is_finite() && c.is_finite())
                    .map(|((&a, &b), &c)| (a, b, c))
                    .collect();
                if pts.len() >= 2 {
                    let mut poly: Vec<(f64, f64)> = pts.iter().map(|&(a, b, _)| (a, b)).collect();
                    poly.extend(pts.iter().rev().map(|&(a, _, c)| (a, c)));
                    chart
                        .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.25).filled())))
                        .map_err(err)?
                        .label(l.label)
                        .legend(move |(x, y)| {
                            Rectangle::new([(x, y - 6), (x + 22, y + 6)], c.mix(0.25).filled())
                        });
                }
            }
            Style::Bars => {
                let w = if x.len() >= 2 { (x[1] - x[0]).abs() } else { 1.0 };
                let bars: Vec<(f64, f64)> = x
                    .iter()
                    .zip(l.y)
                    .filter(|(a, b)| a.is_finite() && b.is_finite())
                    .map(|(&a, &b)| (a, b))
                    .collect();
                chart
                    .draw_series(bars.into_iter().map(|(a, b)| {
                        Rectangle::new(
                            [(a - 0.45 * w, 0.0f64.max(y0)), (a + 0.45 * w, b)],
                            c.mix(0.8).filled(),
                        )
                    }))
                    .map_err(err)?
                    .label(l.label)
                    .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 22, y + 6)], c.mix(0.8).filled()));
            }
        }
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(160, 160, 160))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)
}

/// The title's font size: 26 px, less for a title that would not fit
/// `width` (DejaVu Sans is about 0.55 em a character).
fn title_size(title: &str, width: u32) -> u32 {
    let chars = title.chars().count().max(1) as f64;
    ((0.95 * width as f64 / (0.55 * chars)).floor() as u32).clamp(12, 26)
}

pub(super) fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure<'_>) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let err = sentence::<DB::ErrorType>;
    root.fill(&WHITE).map_err(err)?;
    let width = root.dim_in_pixel().0;
    let root = root
        .titled(
            f.title,
            ("sans-serif", title_size(f.title, width))
                .into_font()
                .style(FontStyle::Bold),
        )
        .map_err(err)?;
    let areas = root.split_evenly(f.grid);
    for (k, (area, p)) in areas.iter().zip(&f.panels).enumerate() {
        let builder = || {
            let mut b = ChartBuilder::on(area);
            b.margin(12).x_label_area_size(42).y_label_area_size(78);
            b
        };
        let xs = p.lines.iter().flat_map(|l| l.x.unwrap_or(f.x).iter().copied());
        let xr = if f.log_x {
            axis(xs, true, 0.0)
        } else {
            let (lo, hi) = xs
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
            if lo.is_finite() && hi > lo {
                // Bars need half a bin on each side.
                let half = p
                    .lines
                    .iter()
                    .filter(|l| l.style == Style::Bars)
                    .map(|l| {
                        let x = l.x.unwrap_or(f.x);
                        if x.len() >= 2 {
                            0.5 * (x[1] - x[0]).abs()
                        } else {
                            0.0
                        }
                    })
                    .fold(0.0, f64::max);
                (lo - half, hi + half)
            } else {
                range(
                    std::iter::once(lo)
                        .chain(std::iter::once(hi))
                        .filter(|v| v.is_finite()),
                )
            }
        };
        let mut ys: Vec<f64> = p.lines.iter().flat_map(|l| l.y.iter().copied()).collect();
        for l in &p.lines {
            match l.style {
                Style::BandTo(lower) => ys.extend_from_slice(lower),
                Style::Bars => ys.push(0.0),
                _ => {}
            }
        }
        // Headroom above the data for the legend.
        let yr = axis(ys.into_iter(), p.log, 0.3);
        let ranges = (xr, yr);
        let first = k == 0;
        match (f.log_x, p.log) {
            (false, false) => {
                let mut c = builder()
                    .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                    .map_err(err)?;
                panel(&mut c, f, p, ranges, first)?;
            }
            (false, true) => {
                let mut c = builder()
                    .build_cartesian_2d(xr.0..xr.1, (yr.0..yr.1).log_scale())
                    .map_err(err)?;
                panel(&mut c, f, p, ranges, first)?;
            }
            (true, false) => {
                let mut c = builder()
                    .build_cartesian_2d((xr.0..xr.1).log_scale(), yr.0..yr.1)
                    .map_err(err)?;
                panel(&mut c, f, p, ranges, first)?;
            }
            (true, true) => {
                let mut c = builder()
                    .build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale())
                    .map_err(err)?;
                panel(&mut c, f, p, ranges, first)?;
            }
        }
    }
    root.present().map_err(err)
}
