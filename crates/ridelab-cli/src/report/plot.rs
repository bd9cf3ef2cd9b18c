//! Line plots rendered to SVG (for files and for inline use in the HTML report) and PNG.
//!
//! A [`PlotSpec`] is one chart: a title, axis labels (put the units in them, e.g.
//! `"time [s]"`), a linear or log10 x axis, and any number of [`Series`]. A [`Figure`] stacks
//! several `PlotSpec` panels vertically on one shared x range; use it for Bode plots
//! (magnitude over phase) and multi-channel pages.
//!
//! # What the renderer does
//!
//! * **Colours** come from a fixed 20-colour palette (Tableau 10, then ten related hues)
//!   in series order, or by the index a series asks for ([`Series::with_color`]: a
//!   comparison's runs keep one colour across every plot), cycling after twenty, so the same
//!   spec always gets the same colours.
//! * **Legend**: drawn only when a panel has more than one series. It goes in whichever plot
//!   corner hides the fewest drawn line pixels (ties: upper right, upper left, lower right,
//!   lower left) on a translucent white box.
//! * **Ranges** are computed from the data. The x axis is tight (the data's own extent, which
//!   keeps time axes and decade boundaries clean); the y axis gets a 5 % margin on each side.
//!   A constant series (min == max) gets a range symmetric around its value (±10 % of it, or
//!   ±1 around zero; half a decade each side on a log axis).
//! * **Grid**: labelled major ticks at 1-2-5 steps with a stronger grid line, faint minor lines
//!   between them; a log10 axis labels the decades and draws faint lines at 2..9 × 10^k.
//! * **Large series** with more than [`DECIMATE_ABOVE`] points are decimated for drawing with
//!   the min/max-per-pixel-column method: consecutive points that land in the same pixel column
//!   are reduced to the first, lowest, highest and last of them, in their original order. The
//!   envelope, every peak and every trough stay exactly visible at the output resolution while a
//!   10 000-point series is drawn as at most ~4 points per pixel column. The data you pass is
//!   never modified.
//! * **Validation** happens before anything is drawn or written: a panel with no series, an
//!   empty series, x/y of different length, a NaN or infinite value, or an x ≤ 0 on a log axis
//!   is a [`PlotError`], never a panic and never a NaN in the output. A failed PNG or SVG
//!   write never leaves a half-drawn file behind.
//! * **Determinism**: the same spec gives byte-identical SVG (no timestamps, no random ids, no
//!   hash-map iteration order).
//!
//! # Fonts
//!
//! Text is laid out (both backends) and rasterised (PNG) with DejaVu Sans, embedded in the
//! binary from `assets/DejaVuSans.ttf` (licence: `assets/LICENSE-DejaVu.txt`) and registered
//! with plotters once per process as the `sans-serif` family. The SVG output names the generic
//! `sans-serif` family, so viewers use their own sans-serif font for it.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle, RGBColor};

use super::scale::{self, Corner, Span, Ticks};

/// Default size of a single plot, in pixels (SVG user units for SVG output).
pub const DEFAULT_SIZE: (u32, u32) = (1000, 600);

/// Series longer than this many points are decimated for drawing (see the module docs).
pub const DECIMATE_ABOVE: usize = 4000;

/// Height given to each panel of a [`Figure`] by [`Figure::default_size`], in pixels.
pub const FIGURE_PANEL_HEIGHT: u32 = 380;

/// Smallest and largest accepted image edge, in pixels.
const MIN_EDGE: u32 = 200;
const MAX_EDGE: u32 = 16_000;

/// One line on a plot: `y[i]` against `x[i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (shown when the plot has more than one series).
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Drawn as separate markers (a scatter plot: evaluations of an optimiser) rather
    /// than as a line.
    pub markers: bool,
    /// Palette index (default: the series' position in its panel). Comparisons give each
    /// run its own index, so a run has the same colour in every panel and plot.
    pub color: Option<usize>,
}

impl Series {
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            markers: false,
            color: None,
        }
    }

    /// The same series drawn in palette colour `index` (cycling past the palette).
    pub fn with_color(mut self, index: usize) -> Self {
        self.color = Some(index);
        self
    }

    /// A series of unconnected points.
    pub fn points(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            markers: true,
            ..Series::new(label, x, y)
        }
    }
}

/// Scale of the x axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Axis {
    #[default]
    Linear,
    /// Logarithmic, base 10 (frequency axes of Bode plots). Every x must be > 0.
    Log10,
}

/// One chart.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    pub title: String,
    /// X axis label, including the unit, e.g. `"frequency [Hz]"`.
    pub x_label: String,
    /// Y axis label, including the unit, e.g. `"body acceleration [m/s²]"`.
    pub y_label: String,
    pub x_axis: Axis,
    pub series: Vec<Series>,
}

impl PlotSpec {
    /// A linear-axis plot with no series yet.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        PlotSpec {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_axis: Axis::Linear,
            series: Vec::new(),
        }
    }

    /// Builder: set the x axis scale.
    pub fn with_x_axis(mut self, axis: Axis) -> Self {
        self.x_axis = axis;
        self
    }

    /// Builder: append a series.
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }
}

/// Panels stacked vertically, top to bottom, sharing one x range (the union of all panels'
/// data). Every panel must use the same [`Axis`] kind. Each panel's `title` is drawn as a small
/// caption above it (leave it empty for none); the figure `title` goes on top of the page.
/// The x-axis label is drawn under the bottom panel, and under an upper panel only when that
/// panel's `x_label` differs from the bottom one's.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    pub panels: Vec<PlotSpec>,
}

impl Figure {
    /// `DEFAULT_SIZE` wide, [`FIGURE_PANEL_HEIGHT`] per panel plus room for the title, and at
    /// least `DEFAULT_SIZE` high (a two-panel Bode figure is 1000 × 840).
    pub fn default_size(&self) -> (u32, u32) {
        let n = u32::try_from(self.panels.len()).unwrap_or(u32::MAX).max(1);
        let title = if self.title.is_empty() { 0 } else { 80 };
        let h = n
            .saturating_mul(FIGURE_PANEL_HEIGHT)
            .saturating_add(title)
            .clamp(DEFAULT_SIZE.1, MAX_EDGE);
        (DEFAULT_SIZE.0, h)
    }
}

/// Why a plot could not be produced. Messages name the plot (its title) and the series.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("plot {plot:?}: there is no data series to draw")]
    NoSeries { plot: String },
    #[error("plot {plot:?}, series {series:?}: the series has no points")]
    EmptySeries { plot: String, series: String },
    #[error("plot {plot:?}, series {series:?}: x has {x_len} values but y has {y_len}")]
    LengthMismatch {
        plot: String,
        series: String,
        x_len: usize,
        y_len: usize,
    },
    #[error("plot {plot:?}, series {series:?}: {axis} value at index {index} is {value}, not a finite number")]
    NonFinite {
        plot: String,
        series: String,
        axis: &'static str,
        index: usize,
        value: f64,
    },
    #[error("plot {plot:?}, series {series:?}: the x axis is logarithmic but x at index {index} is {value} (must be > 0)")]
    NonPositiveLogX {
        plot: String,
        series: String,
        index: usize,
        value: f64,
    },
    #[error("plot {plot:?}: the {axis} data range ({lo:e} to {hi:e}) is too large to draw")]
    RangeTooLarge {
        plot: String,
        axis: &'static str,
        lo: f64,
        hi: f64,
    },
    #[error("figure {figure:?} has no panels")]
    NoPanels { figure: String },
    #[error(
        "figure {figure:?}: panels mix linear and logarithmic x axes, but they share one x axis"
    )]
    MixedXAxes { figure: String },
    #[error("image size {width}×{height} px is outside the supported {MIN_EDGE}..={MAX_EDGE} px per edge")]
    BadSize { width: u32, height: u32 },
    #[error("PNG output path {} must end in .png", path.display())]
    NotPng { path: PathBuf },
    #[error("the embedded plot font (DejaVu Sans) could not be loaded")]
    Font,
    #[error("drawing the plot failed: {0}")]
    Render(String),
    #[error("cannot write {}: {message}", path.display())]
    Write { path: PathBuf, message: String },
}

// ---------------------------------------------------------------------------------------------
// Public entry points

/// Render one plot as an SVG document of [`DEFAULT_SIZE`], without an XML declaration, so the
/// string can be placed inline in HTML as it is (see [`super::html::Block::Svg`]).
pub fn svg_string(spec: &PlotSpec) -> Result<String, PlotError> {
    svg_string_sized(spec, DEFAULT_SIZE)
}

/// [`svg_string`] with an explicit `(width, height)` in pixels.
pub fn svg_string_sized(spec: &PlotSpec, size: (u32, u32)) -> Result<String, PlotError> {
    let job = prepare_single(spec, size)?;
    render_svg(&job)
}

/// Write one plot as a standalone `.svg` file (with an XML declaration), [`DEFAULT_SIZE`].
pub fn write_svg(spec: &PlotSpec, path: &Path) -> Result<(), PlotError> {
    write_svg_file(&svg_string(spec)?, path)
}

/// Write one plot as a PNG file of [`DEFAULT_SIZE`] (1000 × 600 px). `path` must end in `.png`.
pub fn write_png(spec: &PlotSpec, path: &Path) -> Result<(), PlotError> {
    write_png_sized(spec, path, DEFAULT_SIZE)
}

/// [`write_png`] with an explicit `(width, height)` in pixels.
pub fn write_png_sized(spec: &PlotSpec, path: &Path, size: (u32, u32)) -> Result<(), PlotError> {
    let job = prepare_single(spec, size)?;
    render_png(&job, path)
}

/// Render a stacked-panel figure as inline-ready SVG (no XML declaration), sized by
/// [`Figure::default_size`].
pub fn figure_svg_string(figure: &Figure) -> Result<String, PlotError> {
    figure_svg_string_sized(figure, figure.default_size())
}

/// [`figure_svg_string`] with an explicit `(width, height)` in pixels.
pub fn figure_svg_string_sized(figure: &Figure, size: (u32, u32)) -> Result<String, PlotError> {
    let job = prepare_figure(figure, size)?;
    render_svg(&job)
}

/// Write a figure as a standalone `.svg` file, sized by [`Figure::default_size`].
pub fn write_figure_svg(figure: &Figure, path: &Path) -> Result<(), PlotError> {
    write_svg_file(&figure_svg_string(figure)?, path)
}

/// Write a figure as a PNG file, sized by [`Figure::default_size`]. `path` must end in `.png`.
pub fn write_figure_png(figure: &Figure, path: &Path) -> Result<(), PlotError> {
    write_figure_png_sized(figure, path, figure.default_size())
}

/// [`write_figure_png`] with an explicit `(width, height)` in pixels.
pub fn write_figure_png_sized(
    figure: &Figure,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    let job = prepare_figure(figure, size)?;
    render_png(&job, path)
}

/// The XML declaration put in front of standalone SVG files.
const XML_DECLARATION: &str = "<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"no\"?>\n";

fn write_svg_file(svg: &str, path: &Path) -> Result<(), PlotError> {
    let mut doc = String::with_capacity(XML_DECLARATION.len() + svg.len());
    doc.push_str(XML_DECLARATION);
    doc.push_str(svg);
    std::fs::write(path, doc).map_err(|e| PlotError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

// ---------------------------------------------------------------------------------------------
// Font

/// DejaVu Sans, see `assets/LICENSE-DejaVu.txt`.
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// The embedded font, parsed once.
pub(super) fn font_ref() -> Result<&'static ab_glyph::FontRef<'static>, PlotError> {
    static FONT: OnceLock<Option<ab_glyph::FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| ab_glyph::FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
        .ok_or(PlotError::Font)
}

/// The family name the font is registered under (and that the SVG output names).
const FAMILY: &str = "sans-serif";

/// Register the embedded font with plotters exactly once per process.
pub(super) fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok =
        *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, FONT_BYTES).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

// ---------------------------------------------------------------------------------------------
// Style

/// Tableau 10 (distinct, colour-blind-friendlier than the primaries, fixed), then ten
/// further colours of related hues, each dark enough to read on white, so that up to
/// twenty series stay distinct.
const PALETTE: [RGBColor; 20] = [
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
    RGBColor(107, 174, 214),
    RGBColor(204, 102, 0),
    RGBColor(116, 196, 118),
    RGBColor(140, 20, 30),
    RGBColor(84, 39, 143),
    RGBColor(196, 156, 148),
    RGBColor(158, 1, 112),
    RGBColor(60, 60, 60),
    RGBColor(122, 122, 20),
    RGBColor(16, 110, 120),
];

pub(super) const INK: RGBColor = RGBColor(33, 37, 41);
const TITLE_PT: f64 = 24.0;
const CAPTION_PT: f64 = 18.0;
const AXIS_LABEL_PT: f64 = 17.0;
const TICK_PT: f64 = 14.0;
const LEGEND_PT: f64 = 14.0;
const LINE_WIDTH: u32 = 2;
const TICK_MARK: i32 = 5;
const MARGIN_LEFT: u32 = 12;
const MARGIN_RIGHT: u32 = 30;
const MARGIN_TOP: u32 = 10;
const MARGIN_BOTTOM: u32 = 6;
/// plotters' legend box: marker area width and inner margin.
const LEGEND_MARKER_W: u32 = 30;
const LEGEND_MARGIN: u32 = 10;

pub(super) fn font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FAMILY), size, FontStyle::Normal)
}

fn text_size(size: f64, text: &str) -> Result<(u32, u32), PlotError> {
    font(size)
        .box_size(text)
        .map_err(|e| PlotError::Render(format!("measuring text {text:?}: {e}")))
}

// ---------------------------------------------------------------------------------------------
// Preparation: validation, ranges, ticks, layout and decimation, all before any drawing.

struct Job<'a> {
    size: (u32, u32),
    title: &'a str,
    x_span: Span,
    x_ticks: Ticks,
    /// Width of the y tick-label area (shared so stacked panels line up).
    y_area: u32,
    /// Height of the x tick-label area, with and without the axis label.
    x_area_with_label: u32,
    x_area_without_label: u32,
    panels: Vec<PanelJob<'a>>,
}

struct PanelJob<'a> {
    caption: Option<&'a str>,
    x_label: Option<&'a str>,
    y_label: &'a str,
    y_span: Span,
    y_ticks: Ticks,
    /// (label, drawn points in axis space, markers rather than a line) per series.
    lines: Vec<DrawnSeries<'a>>,
    legend: Option<Corner>,
}

/// A series as drawn: its label, its points in axis space, whether they are markers, and
/// its palette index.
type DrawnSeries<'a> = (&'a str, Vec<(f64, f64)>, bool, usize);

fn prepare_single(spec: &PlotSpec, size: (u32, u32)) -> Result<Job<'_>, PlotError> {
    prepare(
        spec.title.as_str(),
        std::slice::from_ref(spec),
        false,
        size,
        |_| spec.title.clone(),
    )
}

fn prepare_figure(figure: &Figure, size: (u32, u32)) -> Result<Job<'_>, PlotError> {
    let first = figure.panels.first().ok_or_else(|| PlotError::NoPanels {
        figure: figure.title.clone(),
    })?;
    if figure.panels.iter().any(|p| p.x_axis != first.x_axis) {
        return Err(PlotError::MixedXAxes {
            figure: figure.title.clone(),
        });
    }
    prepare(figure.title.as_str(), &figure.panels, true, size, |i| {
        let panel = &figure.panels[i];
        match (figure.title.is_empty(), panel.title.is_empty()) {
            (_, false) => panel.title.clone(),
            (false, true) => format!("{} (panel {})", figure.title, i + 1),
            (true, true) => format!("panel {}", i + 1),
        }
    })
}

/// Validate every series of a panel and convert it to axis space.
fn validate_panel(
    spec: &PlotSpec,
    name: &str,
    x_axis: Axis,
) -> Result<Vec<Vec<(f64, f64)>>, PlotError> {
    if spec.series.is_empty() {
        return Err(PlotError::NoSeries {
            plot: name.to_string(),
        });
    }
    spec.series
        .iter()
        .map(|s| {
            let ctx = || (name.to_string(), s.label.clone());
            if s.x.len() != s.y.len() {
                let (plot, series) = ctx();
                return Err(PlotError::LengthMismatch {
                    plot,
                    series,
                    x_len: s.x.len(),
                    y_len: s.y.len(),
                });
            }
            if s.x.is_empty() {
                let (plot, series) = ctx();
                return Err(PlotError::EmptySeries { plot, series });
            }
            s.x.iter()
                .zip(&s.y)
                .enumerate()
                .map(|(index, (&x, &y))| {
                    for (axis, value) in [("x", x), ("y", y)] {
                        if !value.is_finite() {
                            let (plot, series) = ctx();
                            return Err(PlotError::NonFinite {
                                plot,
                                series,
                                axis,
                                index,
                                value,
                            });
                        }
                    }
                    match x_axis {
                        Axis::Linear => Ok((x, y)),
                        Axis::Log10 if x > 0.0 => Ok((x.log10(), y)),
                        Axis::Log10 => {
                            let (plot, series) = ctx();
                            Err(PlotError::NonPositiveLogX {
                                plot,
                                series,
                                index,
                                value: x,
                            })
                        }
                    }
                })
                .collect()
        })
        .collect()
}

fn prepare<'a>(
    title: &'a str,
    specs: &'a [PlotSpec],
    captions: bool,
    size: (u32, u32),
    name_of: impl Fn(usize) -> String,
) -> Result<Job<'a>, PlotError> {
    let (width, height) = size;
    if !(MIN_EDGE..=MAX_EDGE).contains(&width) || !(MIN_EDGE..=MAX_EDGE).contains(&height) {
        return Err(PlotError::BadSize { width, height });
    }
    ensure_font()?;
    let x_axis = specs.first().map(|s| s.x_axis).unwrap_or_default();

    // 1. Validate and transform.
    let mut data = Vec::with_capacity(specs.len());
    for (i, spec) in specs.iter().enumerate() {
        data.push(validate_panel(spec, &name_of(i), x_axis)?);
    }

    // 2. Shared x range and ticks.
    let x_extent = data
        .iter()
        .flatten()
        .filter_map(|line| Span::of(line.iter().map(|p| p.0)))
        .reduce(Span::union)
        .ok_or_else(|| PlotError::NoSeries { plot: name_of(0) })?;
    let x_span = match x_axis {
        Axis::Linear => x_extent.to_axis_range(0.0, scale::linear_half_width),
        Axis::Log10 => x_extent.to_axis_range(0.0, scale::log_half_width),
    }
    .ok_or_else(|| PlotError::RangeTooLarge {
        plot: name_of(0),
        axis: "x",
        lo: x_extent.lo,
        hi: x_extent.hi,
    })?;
    // About one labelled x tick per 90 px of plot width (the y label area is ~100 px).
    let x_target = (width.saturating_sub(150) / 90).clamp(3, 10) as usize;
    let x_ticks = match x_axis {
        Axis::Linear => scale::linear_ticks(x_span, x_target),
        Axis::Log10 => scale::log_ticks(x_span),
    };

    // 3. Per-panel y range and ticks.
    let mut y_spans = Vec::with_capacity(data.len());
    for (i, lines) in data.iter().enumerate() {
        let extent = lines
            .iter()
            .filter_map(|line| Span::of(line.iter().map(|p| p.1)))
            .reduce(Span::union)
            .ok_or_else(|| PlotError::NoSeries { plot: name_of(i) })?;
        let span = extent
            .to_axis_range(0.05, scale::linear_half_width)
            .ok_or_else(|| PlotError::RangeTooLarge {
                plot: name_of(i),
                axis: "y",
                lo: extent.lo,
                hi: extent.hi,
            })?;
        y_spans.push(span);
    }
    let panel_height = height / u32::try_from(specs.len()).unwrap_or(u32::MAX).max(1);
    // About one labelled y tick per 55 px of panel height (minus title and x labels).
    let y_target = (panel_height.saturating_sub(100) / 55).clamp(3, 8) as usize;
    let y_ticks: Vec<Ticks> = y_spans
        .iter()
        .map(|s| scale::linear_ticks(*s, y_target))
        .collect();

    // 4. Layout: label areas sized from the real text extents.
    let (_, tick_h) = text_size(TICK_PT, "0123456789")?;
    let (_, label_h) = text_size(AXIS_LABEL_PT, "Xg")?;
    let mut widest_y_tick = 0;
    for t in &y_ticks {
        for u in &t.major {
            widest_y_tick = widest_y_tick.max(text_size(TICK_PT, &t.format.label(*u))?.0);
        }
    }
    let any_y_label = specs.iter().any(|s| !s.y_label.is_empty());
    let y_area = widest_y_tick
        + 2 * TICK_MARK.unsigned_abs()
        + 6
        + if any_y_label { label_h + 10 } else { 0 };
    let x_area_without_label = 2 * TICK_MARK.unsigned_abs() + tick_h + 6;
    let x_area_with_label = x_area_without_label + label_h + 8;
    let plot_width = width
        .saturating_sub(MARGIN_LEFT + MARGIN_RIGHT + y_area)
        .max(50);

    // 5. Decimate, then place legends.
    let bottom_x_label = specs.last().map(|s| s.x_label.as_str()).unwrap_or("");
    let last = specs.len().saturating_sub(1);
    let mut panels = Vec::with_capacity(specs.len());
    for (i, ((spec, lines), (y_span, y_ticks))) in specs
        .iter()
        .zip(data)
        .zip(y_spans.into_iter().zip(y_ticks))
        .enumerate()
    {
        let lines: Vec<DrawnSeries> = spec
            .series
            .iter()
            .zip(lines)
            .enumerate()
            .map(|(i, (s, pts))| {
                let pts = if pts.len() > DECIMATE_ABOVE && !s.markers {
                    scale::decimate(&pts, x_span, plot_width)
                } else {
                    pts
                };
                (s.label.as_str(), pts, s.markers, s.color.unwrap_or(i))
            })
            .collect();

        let legend = if lines.len() > 1 {
            let mut text_w = 0;
            for (label, _, _, _) in &lines {
                text_w = text_w.max(text_size(LEGEND_PT, label)?.0);
            }
            let (_, line_h) = text_size(LEGEND_PT, "Xg")?;
            let legend_w = text_w + LEGEND_MARKER_W + 2 * LEGEND_MARGIN + 5;
            let n = lines.len() as f64;
            let legend_h = (f64::from(line_h) * (1.25 * (n - 1.0) + 1.0)).ceil()
                + f64::from(2 * LEGEND_MARGIN + 5);
            let approx_plot_h = f64::from(panel_height.saturating_sub(80).max(50));
            let polylines: Vec<&[(f64, f64)]> =
                lines.iter().map(|(_, p, _, _)| p.as_slice()).collect();
            Some(scale::pick_legend_corner(
                &polylines,
                x_span,
                y_span,
                (
                    f64::from(legend_w) / f64::from(plot_width),
                    legend_h / approx_plot_h,
                ),
            ))
        } else {
            None
        };

        let x_label = if i == last || (!spec.x_label.is_empty() && spec.x_label != bottom_x_label) {
            Some(spec.x_label.as_str()).filter(|s| !s.is_empty())
        } else {
            None
        };
        panels.push(PanelJob {
            caption: Some(spec.title.as_str()).filter(|t| captions && !t.is_empty()),
            x_label,
            y_label: spec.y_label.as_str(),
            y_span,
            y_ticks,
            lines,
            legend,
        });
    }

    Ok(Job {
        size,
        title,
        x_span,
        x_ticks,
        y_area,
        x_area_with_label,
        x_area_without_label,
        panels,
    })
}

// ---------------------------------------------------------------------------------------------
// Drawing

/// A plotters coordinate over an axis-space [`Span`] whose grid lines and labels are exactly
/// the precomputed [`Ticks`] (plotters' own tick choice is not used).
#[derive(Clone)]
struct TickedAxis {
    span: Span,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl TickedAxis {
    fn new(span: Span, ticks: &Ticks) -> Self {
        TickedAxis {
            span,
            major: ticks.major.clone(),
            minor: ticks.minor.clone(),
        }
    }
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = ((value - self.span.lo) / self.span.width()).clamp(-4.0, 5.0);
        let length = f64::from(limit.1 - limit.0);
        limit.0 + (length * t).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.span.lo..self.span.hi
    }
}

fn render_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> PlotError {
    PlotError::Render(e.to_string())
}

fn render_svg(job: &Job<'_>) -> Result<String, PlotError> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, job.size).into_drawing_area();
        draw(&root, job, false)?;
        root.present().map_err(render_err)?;
    }
    Ok(out)
}

/// Draw into memory first and only then create the file, so a failure never leaves a partial
/// PNG behind.
fn render_png(job: &Job<'_>, path: &Path) -> Result<(), PlotError> {
    let is_png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(PlotError::NotPng {
            path: path.to_path_buf(),
        });
    }
    let (w, h) = job.size;
    let mut pixels = vec![0u8; w as usize * h as usize * 3];
    {
        let root = super::glyphs::TextFix {
            inner: BitMapBackend::with_buffer(&mut pixels, job.size),
            font: font_ref()?,
        }
        .into_drawing_area();
        draw(&root, job, true)?;
        root.present().map_err(render_err)?;
    }
    let write_err = |message: String| PlotError::Write {
        path: path.to_path_buf(),
        message,
    };
    let mut file = BitMapBackend::new(path, job.size);
    file.blit_bitmap((0, 0), job.size, &pixels)
        .map_err(|e| write_err(e.to_string()))?;
    file.present().map_err(|e| write_err(e.to_string()))
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    job: &Job<'_>,
    segmented: bool,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(render_err)?;
    let body = if job.title.is_empty() {
        root.clone()
    } else {
        root.margin(8, 0, 0, 0)
            .titled(job.title, font(TITLE_PT).color(&INK))
            .map_err(render_err)?
    };
    let areas = body.split_evenly((job.panels.len(), 1));
    for (area, panel) in areas.iter().zip(&job.panels) {
        draw_panel(area, job, panel, segmented)?;
    }
    Ok(())
}

/// `segmented`: draw each line as separate segments (raster output) instead of one polyline
/// (vector output, where the viewer joins the line properly).
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    job: &Job<'_>,
    panel: &PanelJob<'_>,
    segmented: bool,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let x_area = if panel.x_label.is_some() {
        job.x_area_with_label
    } else {
        job.x_area_without_label
    };
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(MARGIN_TOP)
        .margin_bottom(MARGIN_BOTTOM)
        .margin_left(MARGIN_LEFT)
        .margin_right(MARGIN_RIGHT)
        .x_label_area_size(x_area)
        .y_label_area_size(job.y_area);
    if let Some(caption) = panel.caption {
        builder.caption(caption, font(CAPTION_PT).color(&INK));
    }
    let mut chart = builder
        .build_cartesian_2d(
            TickedAxis::new(job.x_span, &job.x_ticks),
            TickedAxis::new(panel.y_span, &panel.y_ticks),
        )
        .map_err(render_err)?;

    let x_format = job.x_ticks.format;
    let y_format = panel.y_ticks.format;
    let fmt_x = move |u: &f64| x_format.label(*u);
    let fmt_y = move |u: &f64| y_format.label(*u);
    let tick_style = font(TICK_PT).color(&INK);
    let label_style = font(AXIS_LABEL_PT).color(&INK);
    let mut mesh = chart.configure_mesh();
    mesh.set_all_tick_mark_size(TICK_MARK)
        .x_label_formatter(&fmt_x)
        .y_label_formatter(&fmt_y)
        .label_style(tick_style)
        .axis_desc_style(label_style)
        .bold_line_style(RGBColor(0, 0, 0).mix(0.18))
        .light_line_style(RGBColor(0, 0, 0).mix(0.06))
        .axis_style(INK.mix(0.8));
    if let Some(x_label) = panel.x_label {
        mesh.x_desc(x_label);
    }
    if !panel.y_label.is_empty() {
        mesh.y_desc(panel.y_label);
    }
    mesh.draw().map_err(render_err)?;

    // A frame around the plot area (the mesh draws only the left and bottom axes).
    let (x0, x1) = (job.x_span.lo, job.x_span.hi);
    let (y0, y1) = (panel.y_span.lo, panel.y_span.hi);
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(x0, y1), (x1, y1), (x1, y0)],
            INK.mix(0.8),
        )))
        .map_err(render_err)?;

    let with_legend = panel.legend.is_some();
    for (label, points, markers, index) in &panel.lines {
        let color = PALETTE[index % PALETTE.len()];
        let style = color.stroke_width(LINE_WIDTH);
        if *markers {
            let anno = chart
                .draw_series(points.iter().map(|p| Circle::new(*p, 3, color.filled())))
                .map_err(render_err)?;
            if with_legend && !label.is_empty() {
                anno.label(*label)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
            }
            continue;
        }
        if points.len() == 1 {
            // A single point has no line; mark it so it is visible.
            chart
                .draw_series(points.iter().map(|p| Circle::new(*p, 4, color.filled())))
                .map_err(render_err)?;
        }
        let anno = if segmented {
            // plotters turns a wide polyline into one polygon, which self-intersects (holes,
            // spikes past the data) on long zig-zag data; separate segments render cleanly.
            chart.draw_series(
                points
                    .windows(2)
                    .map(|w| PathElement::new(vec![w[0], w[1]], style)),
            )
        } else {
            chart.draw_series(LineSeries::new(points.iter().copied(), style))
        }
        .map_err(render_err)?;
        if with_legend && !label.is_empty() {
            anno.label(*label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + LEGEND_MARKER_W as i32 - 8, y)], style)
            });
        }
    }

    if let Some(corner) = panel.legend {
        let position = match corner {
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
        };
        chart
            .configure_series_labels()
            .position(position)
            .legend_area_size(LEGEND_MARKER_W)
            .margin(LEGEND_MARGIN)
            .label_font(font(LEGEND_PT).color(&INK))
            .background_style(WHITE.mix(0.85))
            .border_style(INK.mix(0.4))
            .draw()
            .map_err(render_err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where test images go: `$RIDELAB_REPORT_TEST_OUT` if set (to look at them), else a
    /// per-process temporary directory.
    fn out_path(name: &str) -> PathBuf {
        let dir = match std::env::var_os("RIDELAB_REPORT_TEST_OUT") {
            Some(d) => PathBuf::from(d),
            None => {
                std::env::temp_dir().join(format!("ridelab-report-test-{}", std::process::id()))
            }
        };
        std::fs::create_dir_all(&dir).expect("create test output dir");
        dir.join(name)
    }

    /// (width, height) from a PNG's signature + IHDR chunk.
    fn png_dimensions(bytes: &[u8]) -> (u32, u32) {
        assert!(bytes.len() > 24, "file too short for a PNG");
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR", "first chunk must be IHDR");
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        (be(&bytes[16..20]), be(&bytes[20..24]))
    }

    /// True when `svg` has a `<text>` element whose whole content is `text`.
    fn has_text(svg: &str, text: &str) -> bool {
        svg.contains(&format!(">\n{text}\n</text>"))
    }

    fn two_series() -> PlotSpec {
        let t: Vec<f64> = (0..500).map(|i| f64::from(i) * 0.01).collect();
        let body: Vec<f64> = t
            .iter()
            .map(|t| 0.02 * (6.0 * t).sin() * (-0.3 * t).exp())
            .collect();
        let wheel: Vec<f64> = t.iter().map(|t| 0.01 * (40.0 * t).sin()).collect();
        PlotSpec::new(
            "Step response <quarter car>",
            "time [s]",
            "displacement [m]",
        )
        .with_series(Series::new("body z_s", t.clone(), body))
        .with_series(Series::new("wheel z_u & tyre", t, wheel))
    }

    fn bode() -> Figure {
        let f: Vec<f64> = (0..400)
            .map(|i| 10f64.powf(-1.0 + 3.0 * f64::from(i) / 399.0))
            .collect();
        let (fn_, zeta) = (1.2, 0.25);
        let h: Vec<(f64, f64)> = f
            .iter()
            .map(|f| {
                let r = f / fn_;
                let re = 1.0 - r * r;
                let im = 2.0 * zeta * r;
                let mag = 1.0 / (re * re + im * im).sqrt();
                (20.0 * mag.log10(), -im.atan2(re).to_degrees())
            })
            .collect();
        let panel = |title: &str, y_label: &str, y: Vec<f64>| PlotSpec {
            title: title.into(),
            x_label: "frequency [Hz]".into(),
            y_label: y_label.into(),
            x_axis: Axis::Log10,
            series: vec![Series::new("body / road", f.clone(), y)],
        };
        Figure {
            title: "Transmissibility".into(),
            panels: vec![
                panel("Magnitude", "|H| [dB]", h.iter().map(|p| p.0).collect()),
                panel("Phase", "phase [deg]", h.iter().map(|p| p.1).collect()),
            ],
        }
    }

    #[test]
    fn svg_has_title_labels_and_escapes() {
        let svg = svg_string(&two_series()).expect("svg");
        assert!(svg.starts_with("<svg "), "inline-ready, no XML declaration");
        assert!(svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("width=\"1000\" height=\"600\""));
        assert!(svg.contains("Step response &lt;quarter car&gt;"));
        assert!(svg.contains("body z_s"));
        assert!(svg.contains("wheel z_u &amp; tyre"));
        assert!(svg.contains("time [s]") && svg.contains("displacement [m]"));
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        // Distinct palette colours for the two lines.
        assert!(
            svg.contains("#1F77B4") && svg.contains("#FF7F0E"),
            "palette colours"
        );
    }

    #[test]
    fn svg_is_deterministic() {
        let spec = two_series();
        assert_eq!(svg_string(&spec).expect("a"), svg_string(&spec).expect("b"));
        let fig = bode();
        assert_eq!(
            figure_svg_string(&fig).expect("a"),
            figure_svg_string(&fig).expect("b")
        );
    }

    #[test]
    fn single_series_has_no_legend() {
        let spec = PlotSpec::new("One", "x [-]", "y [-]").with_series(Series::new(
            "lonely-label",
            vec![0.0, 1.0],
            vec![0.0, 2.0],
        ));
        let svg = svg_string(&spec).expect("svg");
        assert!(!svg.contains("lonely-label"));
    }

    #[test]
    fn svg_file_is_standalone() {
        let path = out_path("two_series.svg");
        write_svg(&two_series(), &path).expect("write");
        let text = std::fs::read_to_string(&path).expect("read");
        assert!(text.starts_with("<?xml version=\"1.0\""));
        assert!(text.contains("xmlns=\"http://www.w3.org/2000/svg\""));
        assert_eq!(
            text.strip_prefix(XML_DECLARATION),
            Some(svg_string(&two_series()).expect("svg").as_str())
        );
    }

    #[test]
    fn png_signature_and_size() {
        let path = out_path("two_series.png");
        write_png(&two_series(), &path).expect("png");
        let bytes = std::fs::read(&path).expect("read");
        assert_eq!(png_dimensions(&bytes), (1000, 600));

        let path = out_path("small.png");
        write_png_sized(&two_series(), &path, (640, 400)).expect("png");
        assert_eq!(
            png_dimensions(&std::fs::read(&path).expect("read")),
            (640, 400)
        );
    }

    #[test]
    fn png_write_errors_are_reported() {
        let err = write_png(&two_series(), &out_path("plot.jpeg")).expect_err("not png");
        assert!(matches!(err, PlotError::NotPng { .. }), "{err}");
        let missing = out_path("no-such-dir").join("x").join("plot.png");
        let err = write_png(&two_series(), &missing).expect_err("missing dir");
        assert!(matches!(err, PlotError::Write { .. }), "{err}");
        assert!(err.to_string().contains("plot.png"), "{err}");
        let err = write_svg(&two_series(), &missing.with_extension("svg")).expect_err("svg");
        assert!(matches!(err, PlotError::Write { .. }), "{err}");
    }

    #[test]
    fn bode_figure_renders() {
        let fig = bode();
        assert_eq!(fig.default_size(), (1000, 840));
        let svg = figure_svg_string(&fig).expect("svg");
        for text in [
            "Transmissibility",
            "Magnitude",
            "Phase",
            "|H| [dB]",
            "phase [deg]",
        ] {
            assert!(svg.contains(text), "missing {text}");
        }
        // Decade labels on the log axis.
        for decade in ["0.1", "1", "10", "100"] {
            assert!(has_text(&svg, decade), "missing decade label {decade}");
        }
        let path = out_path("bode.png");
        write_figure_png(&fig, &path).expect("png");
        assert_eq!(
            png_dimensions(&std::fs::read(&path).expect("read")),
            (1000, 840)
        );
        write_figure_svg(&fig, &out_path("bode.svg")).expect("svg file");
    }

    #[test]
    fn non_finite_values_are_errors() {
        for (x, y) in [
            (vec![0.0, 1.0, 2.0], vec![0.0, f64::NAN, 1.0]),
            (vec![0.0, f64::INFINITY], vec![0.0, 1.0]),
            (vec![0.0, 1.0], vec![f64::NEG_INFINITY, 1.0]),
        ] {
            let spec = PlotSpec::new("bad", "x", "y").with_series(Series::new("s", x, y));
            let err = svg_string(&spec).expect_err("non-finite");
            assert!(matches!(err, PlotError::NonFinite { .. }), "{err}");
            let path = out_path("never_written.png");
            assert!(write_png(&spec, &path).is_err());
            assert!(!path.exists(), "no file on error");
        }
    }

    #[test]
    fn empty_and_mismatched_series_are_errors() {
        let empty = PlotSpec::new("e", "x", "y").with_series(Series::new("s", vec![], vec![]));
        assert!(matches!(
            svg_string(&empty),
            Err(PlotError::EmptySeries { .. })
        ));
        let none = PlotSpec::new("n", "x", "y");
        assert!(matches!(svg_string(&none), Err(PlotError::NoSeries { .. })));
        let mismatch =
            PlotSpec::new("m", "x", "y").with_series(Series::new("s", vec![1.0, 2.0], vec![1.0]));
        let err = svg_string(&mismatch).expect_err("mismatch");
        assert!(
            err.to_string().contains("x has 2 values but y has 1"),
            "{err}"
        );
        let no_panels = Figure {
            title: "f".into(),
            panels: vec![],
        };
        assert!(matches!(
            figure_svg_string(&no_panels),
            Err(PlotError::NoPanels { .. })
        ));
        let mut mixed = bode();
        mixed.panels[1].x_axis = Axis::Linear;
        assert!(matches!(
            figure_svg_string(&mixed),
            Err(PlotError::MixedXAxes { .. })
        ));
        let huge = PlotSpec::new("h", "x", "y").with_series(Series::new(
            "s",
            vec![0.0, 1.0],
            vec![-f64::MAX, f64::MAX],
        ));
        assert!(matches!(
            svg_string(&huge),
            Err(PlotError::RangeTooLarge { .. })
        ));
        assert!(matches!(
            svg_string_sized(&two_series(), (0, 600)),
            Err(PlotError::BadSize { .. })
        ));
    }

    #[test]
    fn constant_and_single_point_series_render() {
        let constant = PlotSpec::new("Constant", "time [s]", "force [N]").with_series(Series::new(
            "f",
            vec![0.0, 1.0, 2.0],
            vec![3.5; 3],
        ));
        let svg = svg_string(&constant).expect("constant");
        assert!(has_text(&svg, "3.5"), "the constant value is a tick label");
        let zero = PlotSpec::new("Zero", "t", "y").with_series(Series::new(
            "z",
            vec![1.0, 2.0],
            vec![0.0, 0.0],
        ));
        svg_string(&zero).expect("zero");
        let point =
            PlotSpec::new("Point", "t", "y").with_series(Series::new("p", vec![2.0], vec![7.0]));
        let svg = svg_string(&point).expect("point");
        assert!(svg.contains("<circle"));
        write_png(&constant, &out_path("constant.png")).expect("png");
        let log_point = PlotSpec::new("Log point", "f [Hz]", "y")
            .with_x_axis(Axis::Log10)
            .with_series(Series::new("p", vec![5.0, 5.0], vec![1.0, 2.0]));
        svg_string(&log_point).expect("log point");
    }

    #[test]
    fn log_axis_needs_positive_x() {
        for bad in [0.0, -1.0] {
            let spec = PlotSpec::new("Bode", "f [Hz]", "|H| [dB]")
                .with_x_axis(Axis::Log10)
                .with_series(Series::new("h", vec![bad, 1.0, 10.0], vec![0.0, 1.0, 2.0]));
            let err = svg_string(&spec).expect_err("x <= 0");
            assert!(
                matches!(err, PlotError::NonPositiveLogX { index: 0, .. }),
                "{err}"
            );
        }
    }

    #[test]
    fn large_series_are_decimated_and_fast() {
        let n = 10_000;
        let x: Vec<f64> = (0..n).map(f64::from).collect();
        let mut y: Vec<f64> = x
            .iter()
            .map(|x| (x * 0.05).sin() + 0.3 * (x * 1.3).sin())
            .collect();
        y[7777] = 9.0; // a single-sample spike must survive decimation
        let spec = PlotSpec::new("Long", "sample [-]", "signal [-]")
            .with_series(Series::new("noisy", x.clone(), y.clone()))
            .with_series(Series::new("spiky", x, y.iter().map(|v| -v).collect()));
        let start = std::time::Instant::now();
        let svg = svg_string(&spec).expect("svg");
        write_png(&spec, &out_path("long.png")).expect("png");
        let elapsed = start.elapsed();
        // Generous bound for an unoptimised build on a busy machine.
        assert!(elapsed.as_secs_f64() < 20.0, "took {elapsed:?}");
        let job = prepare_single(&spec, DEFAULT_SIZE).expect("prepare");
        for (_, pts, _, _) in &job.panels[0].lines {
            assert!(
                pts.len() < 4 * 1000 && pts.len() < n as usize,
                "{}",
                pts.len()
            );
            assert!(pts.iter().any(|p| p.1.abs() == 9.0), "spike kept");
        }
        assert!(svg.contains("<polyline"));
    }
}
