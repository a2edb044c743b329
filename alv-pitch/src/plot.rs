//! Figures with plotters, in SVG and PNG, with fonts shipped by the
//! `dejavu` crate (no system font library needed).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{DrawError, Error};

/// How a curve is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style<'a> {
    /// A line (broken where a value is not finite).
    Line,
    /// A line with a marker at each point.
    LineMarkers,
    /// Markers only (crosses), for marked points such as lost runs.
    Crosses,
    /// A band filled between this curve and `lower` (same abscissae).
    BandTo(&'a [f64]),
    /// Bars from 0 to each value, centred on the abscissae, as wide as
    /// their spacing (a histogram).
    Bars,
}

/// One curve.
#[derive(Clone, Copy, Debug)]
pub struct Line<'a> {
    /// Legend text.
    pub label: &'a str,
    /// Values against the abscissa.
    pub y: &'a [f64],
    /// Its own abscissa (the figure's when `None`).
    pub x: Option<&'a [f64]>,
    /// How it is drawn.
    pub style: Style<'a>,
}

impl<'a> Line<'a> {
    /// A line of `y` against the figure's abscissa.
    pub fn new(label: &'a str, y: &'a [f64]) -> Self {
        Self {
            label,
            y,
            x: None,
            style: Style::Line,
        }
    }

    /// The same curve against its own abscissa `x`.
    pub fn against(mut self, x: &'a [f64]) -> Self {
        self.x = Some(x);
        self
    }

    /// The same curve drawn with `style`.
    pub fn styled(mut self, style: Style<'a>) -> Self {
        self.style = style;
        self
    }
}

/// One panel: a y-axis label and its curves.
pub struct Panel<'a> {
    /// Y-axis label with unit.
    pub ylabel: &'a str,
    /// The curves (a value that is not finite breaks a curve).
    pub lines: Vec<Line<'a>>,
    /// A logarithmic y axis (values that are not positive are left out).
    pub log: bool,
}

/// A figure: a title, the abscissa and its label, and panels on a grid.
pub struct Figure<'a> {
    /// Title (its font shrinks to fit the width).
    pub title: &'a str,
    /// X-axis label with unit.
    pub xlabel: &'a str,
    /// Abscissa.
    pub x: &'a [f64],
    /// Panels, filled row by row.
    pub panels: Vec<Panel<'a>>,
    /// Grid `(rows, cols)`.
    pub grid: (usize, usize),
    /// Abscissa intervals shaded on every panel (the disturbance windows of
    /// a time plot), with the legend text of the shading.
    pub shade: (&'a [(f64, f64)], &'a str),
    /// A logarithmic x axis.
    pub log_x: bool,
}

impl<'a> Figure<'a> {
    /// A figure with no shading and a linear x axis.
    pub fn new(
        title: &'a str,
        xlabel: &'a str,
        x: &'a [f64],
        panels: Vec<Panel<'a>>,
        grid: (usize, usize),
    ) -> Self {
        Self {
            title,
            xlabel,
            x,
            panels,
            grid,
            shade: (&[], ""),
            log_x: false,
        }
    }
}

const COLORS: [RGBColor; 5] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
];

/// Registers the fonts once; plotters needs every family it draws with.
///
/// # Errors
/// [`Error::Internal`] if the shipped font cannot be read.
pub fn register_fonts() -> Result<(), Error> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| Error::Internal("cannot register the DejaVu Sans font".into()))?;
    plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold())
        .map_err(|_| Error::Internal("cannot register the DejaVu Sans Bold font".into()))
}

/// A drawing error as a sentence (plotters prints some of its errors as
/// debug dumps). Figures are drawn in memory, so what is left is the
/// library's own faults: fonts and layout.
fn sentence<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> DrawError {
    match e {
        DrawingAreaErrorKind::BackendError(inner) => {
            DrawError(format!("the drawing backend failed: {inner}"))
        }
        DrawingAreaErrorKind::SharingError => DrawError("the drawing area is shared".into()),
        DrawingAreaErrorKind::LayoutError => DrawError("the figure's layout does not fit".into()),
    }
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-9 * hi.abs().max(lo.abs())).max(1e-12);
    (lo - pad, hi + pad)
}

/// The range of an axis over `v`: linear with 8 % padding (and `top` more
/// headroom above, for the legend), or logarithmic over the positive values.
fn axis(v: impl Iterator<Item = f64>, log: bool, top: f64) -> (f64, f64) {
    if log {
        let (lo, hi) = v
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if lo.is_finite() {
            (lo / 1.5, hi * 1.5 * (1.0 + 10.0 * top))
        } else {
            (0.1, 10.0)
        }
    } else {
        let (lo, hi) = range(v.filter(|v| v.is_finite()));
        (lo, hi + top * (hi - lo))
    }
}

/// Decimals for the tick labels of a linear axis: the fewest that write
/// every tick exactly (to a millionth of their spacing), so that an axis
/// has one precision and integer steps have none.
fn decimals(ticks: &[f64]) -> usize {
    let step = ticks
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(f64::INFINITY, f64::min);
    if !(step.is_finite() && step > 0.0) {
        return 1;
    }
    (0..=12)
        .find(|&d| {
            let k = 10f64.powi(d as i32);
            ticks
                .iter()
                .all(|v| ((v * k).round() / k - v).abs() <= 1e-6 * step)
        })
        .unwrap_or(12)
}

/// A tick label: fixed decimals (linear axes) or the shortest form (log
/// axes), never `-0`.
fn tick(v: f64, decimals: Option<usize>) -> String {
    let text = match decimals {
        Some(d) => format!("{v:.d$}"),
        None if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) => format!("{v:.0e}"),
        None => {
            let t = format!("{v:.6}");
            let t = t.trim_end_matches('0');
            t.trim_end_matches('.').to_string()
        }
    };
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        "0".to_string()
    } else {
        text
    }
}

/// The runs of finite points of one curve (a value that is not finite, or
/// not positive on a log axis, breaks the curve).
fn runs(x: &[f64], y: &[f64], log_x: bool, log: bool) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for (&a, &b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() && (!log || b > 0.0) && (!log_x || a > 0.0) {
            out.last_mut().expect("one run at least").push((a, b));
        } else if !out.last().expect("one run at least").is_empty() {
            out.push(Vec::new());
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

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

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure<'_>) -> Result<(), DrawError>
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

/// A figure that can be drawn on the SVG and bitmap backends.
pub trait Drawable {
    /// Draws it as SVG.
    ///
    /// # Errors
    /// [`DrawError`] if plotters cannot draw it.
    fn draw_svg(&self, root: DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), DrawError>;
    /// Draws it on a bitmap.
    ///
    /// # Errors
    /// [`DrawError`] if plotters cannot draw it.
    fn draw_bitmap(&self, root: DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), DrawError>;
}

impl Drawable for Figure<'_> {
    fn draw_svg(&self, root: DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), DrawError> {
        draw(root, self)
    }
    fn draw_bitmap(&self, root: DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), DrawError> {
        draw(root, self)
    }
}

impl Drawable for Scatter<'_> {
    fn draw_svg(&self, root: DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), DrawError> {
        draw_scatter(root, self)
    }
    fn draw_bitmap(&self, root: DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), DrawError> {
        draw_scatter(root, self)
    }
}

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
}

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

fn draw_scatter<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Scatter<'_>) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let err = sentence::<DB::ErrorType>;
    root.fill(&WHITE).map_err(err)?;
    let root = root
        .titled(f.title, ("sans-serif", 24).into_font().style(FontStyle::Bold))
        .map_err(err)?;
    for (area, p) in root.split_evenly(f.grid).iter().zip(&f.panels) {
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
        chart
            .configure_mesh()
            .x_desc(p.xlabel)
            .y_desc(p.ylabel)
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

/// The figure as an SVG document.
///
/// # Errors
/// [`DrawError`] if plotters cannot draw it.
pub fn svg(f: &impl Drawable, size: (u32, u32)) -> Result<String, DrawError> {
    let mut text = String::new();
    f.draw_svg(SVGBackend::with_string(&mut text, size).into_drawing_area())?;
    Ok(text)
}

/// The figure as a PNG image.
///
/// # Errors
/// [`DrawError`] if plotters cannot draw it or the image cannot be encoded.
pub fn png(f: &impl Drawable, (w, h): (u32, u32)) -> Result<Vec<u8>, DrawError> {
    use image::ImageEncoder;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    f.draw_bitmap(BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area())?;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(&rgb, w, h, image::ColorType::Rgb8)
        .map_err(|e| DrawError(format!("cannot encode the PNG image: {e}")))?;
    Ok(out)
}

/// Writes `<base>.svg` and `<base>.png`. Both are drawn in memory first and
/// then written with [`write_atomic`](crate::output::write_atomic): a
/// failure leaves neither a partial file nor a temporary one, and an OS
/// fault is reported as a sentence with the path.
///
/// # Errors
/// [`Error::Draw`] naming the file if it cannot be drawn; [`Error::Io`] if
/// it cannot be written.
pub fn write(base: &Path, f: &impl Drawable, size: (u32, u32)) -> Result<(), Error> {
    let dir = match base.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let stem = base
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let path = |ext: &str| dir.join(format!("{stem}.{ext}"));
    let svg = svg(f, size).map_err(|source| Error::Draw {
        path: path("svg"),
        source,
    })?;
    let png = png(f, size).map_err(|source| Error::Draw {
        path: path("png"),
        source,
    })?;
    crate::output::write_atomic(&path("svg"), svg.as_bytes())?;
    crate::output::write_atomic(&path("png"), &png)
}
