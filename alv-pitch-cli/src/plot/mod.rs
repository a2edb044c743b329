//! Figures with plotters, in SVG and PNG, with fonts shipped by the
//! `dejavu` crate (no system font library needed).
//!
//! The figure types and the files they are written to are here; `axis`
//! holds the ranges and tick labels, `lines` draws a [`Figure`] of
//! curves, `scatter` a [`Scatter`] coloured by a value.

mod axis;
mod lines;
mod scatter;
mod text;

pub use axis::Ticks;
pub use scatter::{colour, Scatter, ScatterPanel};
pub use text::Glyphs;

use lines::draw;
use scatter::draw_scatter;

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use alv_pitch::error::{DrawError, Error, Fault};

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
    /// The least span of a linear y axis, in its unit (0: only the default
    /// floor of 2 % of the largest magnitude), so that a nearly constant
    /// curve is not magnified into noise.
    pub min_span: f64,
}

impl<'a> Panel<'a> {
    /// A panel on a linear y axis.
    pub fn new(ylabel: &'a str, lines: Vec<Line<'a>>) -> Self {
        Self {
            ylabel,
            lines,
            log: false,
            min_span: 0.0,
        }
    }

    /// The same panel on a logarithmic y axis.
    pub fn log(mut self) -> Self {
        self.log = true;
        self
    }

    /// The same panel with a least span of its linear y axis.
    pub fn with_min_span(mut self, span: f64) -> Self {
        self.min_span = span;
        self
    }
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
    /// Named abscissa intervals `(name, start, end)`, each shaded in its
    /// colour on every panel and named at its top on the first (the
    /// disturbance windows of a time plot).
    pub shade: &'a [(&'a str, f64, f64)],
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
            shade: &[],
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

/// A figure's bold title font: `max` px, or less for a title whose bold
/// width would pass 95 % of `width`, measured in the bold face itself
/// (`FontDesc::new` with the style; `into_font().style(Bold)` would keep
/// the regular face's metrics, see [`Glyphs`]). Never below 12 px.
fn title_font(title: &str, width: u32, max: u32) -> FontDesc<'static> {
    let fits = |size: u32| {
        FontDesc::new(FontFamily::SansSerif, f64::from(size), FontStyle::Bold)
            .box_size(title)
            .is_ok_and(|(w, _)| f64::from(w) <= 0.95 * f64::from(width))
    };
    let size = (12..=max.max(12)).rev().find(|&s| fits(s)).unwrap_or(12);
    FontDesc::new(FontFamily::SansSerif, f64::from(size), FontStyle::Bold)
}

/// Registers the fonts once; plotters needs every family it draws with.
///
/// # Errors
/// [`Error::Internal`] if the shipped font cannot be read.
pub fn register_fonts() -> Result<(), Error> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| Error::Internal(Fault::Font { bold: false }))?;
    plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold())
        .map_err(|_| Error::Internal(Fault::Font { bold: true }))
}

/// A drawing error as a sentence (plotters prints some of its errors as
/// debug dumps). Figures are drawn in memory, so what is left is the
/// library's own faults: fonts and layout.
fn sentence<E: std::error::Error + Send + Sync + 'static>(e: DrawingAreaErrorKind<E>) -> DrawError {
    match e {
        DrawingAreaErrorKind::BackendError(inner) => DrawError::Backend(Box::new(inner)),
        DrawingAreaErrorKind::SharingError => DrawError::Shared,
        DrawingAreaErrorKind::LayoutError => DrawError::Layout,
    }
}

/// A figure that can be drawn on the SVG and bitmap backends.
pub trait Drawable {
    /// Draws it as SVG.
    ///
    /// # Errors
    /// [`DrawError`] if plotters cannot draw it.
    fn draw_svg(&self, root: DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), DrawError>;
    /// Draws it on a bitmap (its text placed by [`Glyphs`]).
    ///
    /// # Errors
    /// [`DrawError`] if plotters cannot draw it.
    fn draw_bitmap(&self, root: DrawingArea<Glyphs<BitMapBackend<'_>>, Shift>) -> Result<(), DrawError>;
}

impl Drawable for Figure<'_> {
    fn draw_svg(&self, root: DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), DrawError> {
        draw(root, self)
    }
    fn draw_bitmap(&self, root: DrawingArea<Glyphs<BitMapBackend<'_>>, Shift>) -> Result<(), DrawError> {
        draw(root, self)
    }
}

impl Drawable for Scatter<'_> {
    fn draw_svg(&self, root: DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), DrawError> {
        draw_scatter(root, self)
    }
    fn draw_bitmap(&self, root: DrawingArea<Glyphs<BitMapBackend<'_>>, Shift>) -> Result<(), DrawError> {
        draw_scatter(root, self)
    }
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
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    f.draw_bitmap(Glyphs::new(BitMapBackend::with_buffer(&mut rgb, (w, h))).into_drawing_area())?;
    let mut out = Vec::new();
    let mut e = png::Encoder::new(&mut out, w, h);
    e.set_color(png::ColorType::Rgb);
    e.set_depth(png::BitDepth::Eight);
    e.set_compression(png::Compression::Fast);
    e.set_filter(png::FilterType::Sub);
    e.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    e.write_header()
        .and_then(|mut w| w.write_image_data(&rgb))
        .map_err(|e| DrawError::Encode(Box::new(e)))?;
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
