//! Figures with plotters, in SVG and PNG, with fonts shipped by the
//! `dejavu` crate (no system font library needed).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{DrawError, Error};

/// One curve.
pub struct Line<'a> {
    /// Legend text.
    pub label: &'a str,
    /// Values against the figure's abscissa.
    pub y: &'a [f64],
}

/// One panel: a y-axis label and its curves.
pub struct Panel<'a> {
    /// Y-axis label with unit.
    pub ylabel: &'a str,
    /// The curves.
    pub lines: Vec<Line<'a>>,
}

/// A figure: a title, the abscissa and its label, and panels on a grid.
pub struct Figure<'a> {
    /// Title.
    pub title: &'a str,
    /// X-axis label with unit.
    pub xlabel: &'a str,
    /// Abscissa.
    pub x: &'a [f64],
    /// Panels, filled row by row.
    pub panels: Vec<Panel<'a>>,
    /// Grid `(rows, cols)`.
    pub grid: (usize, usize),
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

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure<'_>) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let err = sentence::<DB::ErrorType>;
    root.fill(&WHITE).map_err(err)?;
    let root = root
        .titled(f.title, ("sans-serif", 26).into_font().style(FontStyle::Bold))
        .map_err(err)?;
    let areas = root.split_evenly(f.grid);
    let (x0, x1) = range(f.x.iter().copied());
    for (area, p) in areas.iter().zip(&f.panels) {
        let (y0, y1) = range(p.lines.iter().flat_map(|l| l.y.iter().copied()));
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(78)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(f.xlabel)
            .y_desc(p.ylabel)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        for (i, l) in p.lines.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(
                    f.x.iter().copied().zip(l.y.iter().copied()),
                    c.stroke_width(2),
                ))
                .map_err(err)?
                .label(l.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)
}

/// The figure as an SVG document.
///
/// # Errors
/// [`DrawError`] if plotters cannot draw it.
pub fn svg(f: &Figure<'_>, size: (u32, u32)) -> Result<String, DrawError> {
    let mut text = String::new();
    draw(SVGBackend::with_string(&mut text, size).into_drawing_area(), f)?;
    Ok(text)
}

/// The figure as a PNG image.
///
/// # Errors
/// [`DrawError`] if plotters cannot draw it or the image cannot be encoded.
pub fn png(f: &Figure<'_>, (w, h): (u32, u32)) -> Result<Vec<u8>, DrawError> {
    use image::ImageEncoder;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    draw(
        BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area(),
        f,
    )?;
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
pub fn write(base: &Path, f: &Figure<'_>, size: (u32, u32)) -> Result<(), Error> {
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
