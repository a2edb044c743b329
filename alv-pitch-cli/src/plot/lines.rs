//! A figure of curves on panels, on linear or log axes, with shading and
//! legends.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use alv_pitch::error::DrawError;

use super::axis::{axis, range, runs, Ticks};
use super::{sentence, Figure, Panel, Style, COLORS};

/// The shading colours of [`Figure::shade`], one a window in turn, drawn
/// translucent so that overlapping windows show both.
const SHADES: [RGBColor; 4] = [
    RGBColor(255, 187, 120),
    RGBColor(174, 199, 232),
    RGBColor(152, 223, 138),
    RGBColor(197, 176, 213),
];

/// An interval `(from, to)` of a plot's width or height, as fractions.
type Span = (f64, f64);

/// The legend positions tried, best first, and the fraction of the plot
/// (x from the left, y from the bottom) each covers with a legend of
/// `w x h` (fractions).
fn legend_corners(w: f64, h: f64) -> [(SeriesLabelPosition, Span, Span); 9] {
    let m = 0.02;
    let (l, r) = ((m, m + w), (1.0 - m - w, 1.0 - m));
    let c = (0.5 - w / 2.0, 0.5 + w / 2.0);
    let (b, t) = ((m, m + h), (1.0 - m - h, 1.0 - m));
    let mid = (0.5 - h / 2.0, 0.5 + h / 2.0);
    [
        (SeriesLabelPosition::UpperRight, r, t),
        (SeriesLabelPosition::UpperLeft, l, t),
        (SeriesLabelPosition::UpperMiddle, c, t),
        (SeriesLabelPosition::MiddleRight, r, mid),
        (SeriesLabelPosition::MiddleLeft, l, mid),
        (SeriesLabelPosition::LowerRight, r, b),
        (SeriesLabelPosition::LowerLeft, l, b),
        (SeriesLabelPosition::LowerMiddle, c, b),
        (SeriesLabelPosition::MiddleMiddle, c, mid),
    ]
}

/// Where the legend of panel `p` covers the fewest of its points: each
/// corner's box, estimated from the legend's entries in the plot's pixels,
/// is tested against every point of every curve on the panel's axes.
fn legend_position(
    f: &Figure<'_>,
    p: &Panel<'_>,
    ranges: ((f64, f64), (f64, f64)),
    plot_px: (u32, u32),
    entries: usize,
    avoid: &[(Span, Span)],
) -> SeriesLabelPosition {
    let ((x0, x1), (y0, y1)) = ranges;
    let frac = |v: f64, lo: f64, hi: f64, log: bool| {
        if log {
            (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
        } else {
            (v - lo) / (hi - lo)
        }
    };
    let chars = p.lines.iter().map(|l| l.label.chars().count()).max().unwrap_or(0);
    // 15 px DejaVu Sans: about 8.3 px a character, 20 px a row, plus the
    // sample line and the margins.
    let w = (44.0 + 8.3 * chars as f64) / f64::from(plot_px.0.max(1));
    let h = (12.0 + 20.0 * entries as f64) / f64::from(plot_px.1.max(1));
    let points: Vec<(f64, f64)> = p
        .lines
        .iter()
        .flat_map(|l| l.x.unwrap_or(f.x).iter().zip(l.y))
        .filter(|(x, y)| x.is_finite() && y.is_finite() && (!f.log_x || **x > 0.0) && (!p.log || **y > 0.0))
        .map(|(&x, &y)| (frac(x, x0, x1, f.log_x), frac(y, y0, y1, p.log)))
        .collect();
    let covered = |(a, b): Span, (c, d): Span| {
        points
            .iter()
            .filter(|(u, v)| *u >= a && *u <= b && *v >= c && *v <= d)
            .count()
    };
    // A box to avoid (the name of a window) weighs as much as every point.
    let meets = |(a, b): Span, (c, d): Span| {
        avoid
            .iter()
            .filter(|((e, f), (g, h))| a < *f && *e < b && c < *h && *g < d)
            .count()
    };
    legend_corners(w, h)
        .into_iter()
        .map(|(pos, xs, ys)| (covered(xs, ys) + meets(xs, ys) * (points.len() + 1), pos))
        .enumerate()
        .min_by_key(|(k, (n, _))| (*n, *k))
        .map_or(SeriesLabelPosition::UpperRight, |(_, (_, pos))| pos)
}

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
    let of = |log: bool, t: &[f64]| if log { Ticks::log(t) } else { Ticks::linear(t) };
    let (lx, ly) = (of(f.log_x, &tx), of(p.log, &ty));
    let (fx, fy) = (move |v: &f64| lx.label(*v), move |v: &f64| ly.label(*v));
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
    // The shaded windows, each in its colour, named at its top on the first
    // panel (each name in the first row where it runs into no other).
    let top = |k: f64| {
        if p.log {
            y1 * (y0 / y1).powf(0.015 + 0.07 * k)
        } else {
            y1 - (0.015 + 0.07 * k) * (y1 - y0)
        }
    };
    let plot_px = chart.plotting_area().dim_in_pixel();
    let px_per_x = f64::from(plot_px.0.max(1)) / (x1 - x0);
    // The names in rows from the top, each in the first row where it does
    // not run into another (in order of their windows' starts); their boxes,
    // as fractions of the plot, for the legend to avoid.
    let mut order: Vec<usize> = (0..f.shade.len()).collect();
    order.sort_by(|&i, &j| f.shade[i].1.total_cmp(&f.shade[j].1));
    let mut row_ends: Vec<f64> = Vec::new();
    let mut rows = vec![0usize; f.shade.len()];
    let mut names: Vec<(Span, Span)> = Vec::new();
    for &i in &order {
        let (name, a, _) = f.shade[i];
        if !first || name.is_empty() {
            continue;
        }
        let at = a.max(x0) + 4.0 / px_per_x;
        let end = at + (8.0 + 7.2 * name.chars().count() as f64) / px_per_x;
        let r = row_ends.iter().position(|&e| e <= at).unwrap_or(row_ends.len());
        if r == row_ends.len() {
            row_ends.push(end);
        } else {
            row_ends[r] = end;
        }
        rows[i] = r;
        let (u0, u1) = ((at - x0) / (x1 - x0), (end - x0) / (x1 - x0));
        let v1 = 1.0 - (0.015 + 0.07 * r as f64);
        names.push(((u0, u1), (v1 - 18.0 / f64::from(plot_px.1.max(1)), v1)));
    }
    for (i, &(name, a, b)) in f.shade.iter().enumerate() {
        let c = SHADES[i % SHADES.len()];
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(a.max(x0), y0), (b.min(x1), y1)],
                c.mix(0.35).filled(),
            )))
            .map_err(err)?;
        if first && !name.is_empty() {
            let at = a.max(x0) + 4.0 / px_per_x;
            let row = rows[i] as f64;
            let style = ("sans-serif", 13)
                .into_font()
                .color(&RGBColor(90, 60, 20))
                .pos(Pos::new(HPos::Left, VPos::Top));
            chart
                .draw_series(std::iter::once(Text::new(
                    name.to_string(),
                    (at, top(row)),
                    style,
                )))
                .map_err(err)?;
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
    let entries = p.lines.len();
    let position = legend_position(f, p, ranges, plot_px, entries, &names);
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(160, 160, 160))
        .position(position)
        .draw()
        .map_err(err)
}

pub(super) fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure<'_>) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let err = sentence::<DB::ErrorType>;
    root.fill(&WHITE).map_err(err)?;
    let width = root.dim_in_pixel().0;
    let root = root
        .titled(f.title, super::title_font(f.title, width, 26))
        .map_err(err)?;
    let areas = root.split_evenly(f.grid);
    for (k, (area, p)) in areas.iter().zip(&f.panels).enumerate() {
        let builder = || {
            let mut b = ChartBuilder::on(area);
            // The last x tick label is centred on the right end of the axis:
            // half of "0.40" or "1000" must fit inside the image.
            b.margin(12)
                .margin_right(26)
                .x_label_area_size(42)
                .y_label_area_size(78);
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
        // Headroom above the data for the legend and the windows' names.
        let mut yr = axis(ys.into_iter(), p.log, 0.3);
        // A span that would magnify noise is widened about its middle: to
        // the panel's own minimum, and to 2 % of the largest magnitude.
        if !p.log {
            let least = p.min_span.max(0.02 * yr.0.abs().max(yr.1.abs()));
            if yr.1 - yr.0 < least {
                let mid = 0.5 * (yr.0 + yr.1);
                yr = (mid - 0.5 * least, mid + 0.5 * least);
            }
        }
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
