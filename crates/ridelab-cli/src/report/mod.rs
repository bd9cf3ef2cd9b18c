//! Report writing: plots (SVG, PNG) and the self-contained HTML report.
//!
//! * [`plot`]: line plots ([`PlotSpec`], [`Series`]) and stacked-panel figures ([`Figure`],
//!   e.g. Bode magnitude + phase) rendered to SVG strings/files and PNG files. Deterministic
//!   output, robust range handling, min/max decimation of long series; errors are
//!   [`PlotError`].
//! * [`html`]: a single-page HTML report built from [`Block`]s with [`render_html`]: inline
//!   CSS, inline SVG, no JavaScript, no external resources, all text escaped.
//!
//! Typical use in a command:
//!
//! ```no_run
//! use ridelab_cli::report::{render_html, svg_string, write_png, Block, PlotSpec, Series};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let t: Vec<f64> = (0..1000).map(|i| i as f64 * 1e-3).collect();
//! let z: Vec<f64> = t.iter().map(|t| (40.0 * t).sin() * 0.02).collect();
//! let spec = PlotSpec::new("Body travel", "time [s]", "z [m]")
//!     .with_series(Series::new("body", t, z));
//! write_png(&spec, std::path::Path::new("out/body.png"))?;
//! let html = render_html(
//!     "Run report",
//!     &[Block::Heading("Response".into()), Block::Svg(svg_string(&spec)?)],
//! );
//! std::fs::write("out/report.html", html)?;
//! # Ok(())
//! # }
//! ```

pub mod glyphs;
pub mod heatmap;
pub mod html;
pub mod plot;
mod scale;

pub use heatmap::HeatMap;
pub use html::{escape_html, render_html, strip_xml_prolog, Block};
pub use plot::{
    figure_svg_string, figure_svg_string_sized, svg_string, svg_string_sized, write_figure_png,
    write_figure_png_sized, write_figure_svg, write_png, write_png_sized, write_svg, Axis, Figure,
    PlotError, PlotSpec, Series, DECIMATE_ABOVE, DEFAULT_SIZE,
};
