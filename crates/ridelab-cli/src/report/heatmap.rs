//! Heat maps: a function of two variables on a grid, one filled cell per grid point,
//! coloured by the viridis map (perceptually uniform, readable in grey and by most colour
//! vision deficiencies), with a colour bar that carries the value's label and unit. Used
//! for fuzzy control surfaces (`ridelab fis surface`).
//!
//! Cell (i, j) is centred on (x_i, y_j) and spans half way to its neighbours, so the
//! cells tile the grid's extent exactly; the grid need not be uniform. Like the line
//! plots: validated before drawing (no NaN drawn, a failed write leaves no file), the same
//! map gives the same SVG bytes, text in the embedded DejaVu Sans.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::RGBColor;

use super::plot::{ensure_font, font, PlotError, INK};

/// Default size in pixels.
pub const HEATMAP_SIZE: (u32, u32) = (900, 700);

/// A value z on the grid x × y: `z[i][j]` at (x[i], y[j]).
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Label of the colour bar, with its unit, e.g. `"force [N]"`.
    pub z_label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<Vec<f64>>,
}

/// viridis at 9 evenly spaced stops (matplotlib's `viridis`, S. van der Walt and
/// N. Smith, 2015), interpolated linearly between them.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour of u in [0, 1] (clamped).
pub fn viridis(u: f64) -> RGBColor {
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = u * (VIRIDIS.len() - 1) as f64;
    let k = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let t = x - k as f64;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    let mix = |p: u8, q: u8| (p as f64 + t * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Cell edges of a strictly increasing grid: half way between points, the ends mirrored.
fn edges(v: &[f64]) -> Vec<f64> {
    let n = v.len();
    let mut e = Vec::with_capacity(n + 1);
    e.push(v[0] - 0.5 * (v[1] - v[0]));
    for k in 0..n - 1 {
        e.push(0.5 * (v[k] + v[k + 1]));
    }
    e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
    e
}

impl HeatMap {
    /// Checks: at least 2 points per axis, strictly increasing finite grids, z of shape
    /// x.len() × y.len(), every z finite.
    fn validate(&self) -> Result<(f64, f64), PlotError> {
        let bad = |why: String| PlotError::Render(format!("heat map {:?}: {why}", self.title));
        for (name, v) in [("x", &self.x), ("y", &self.y)] {
            if v.len() < 2 {
                return Err(bad(format!("{name} needs at least 2 grid points")));
            }
            if v.iter().any(|a| !a.is_finite()) || v.windows(2).any(|w| w[1] <= w[0]) {
                return Err(bad(format!(
                    "{name} must be finite and strictly increasing"
                )));
            }
        }
        if self.z.len() != self.x.len() || self.z.iter().any(|r| r.len() != self.y.len()) {
            return Err(bad(format!(
                "z must be {} × {} (x by y)",
                self.x.len(),
                self.y.len()
            )));
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (i, row) in self.z.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if !v.is_finite() {
                    return Err(bad(format!("z[{i}][{j}] is {v}, not a finite number")));
                }
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        Ok((lo, hi))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| PlotError::Render(e.to_string());
        let (lo, hi) = self.validate()?;
        // A constant map: one colour, the bar spanning ±1 around it (or ±10 %).
        let (zlo, zhi) = if hi > lo {
            (lo, hi)
        } else {
            let h = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
            (lo - h, hi + h)
        };
        root.fill(&WHITE).map_err(err)?;
        let body = root
            .margin(8, 8, 0, 12)
            .titled(&self.title, font(24.0).color(&INK))
            .map_err(err)?;
        let (w, _) = body.dim_in_pixel();
        let (map_area, bar_area) = body.split_horizontally(w.saturating_sub(150));
        let (xe, ye) = (edges(&self.x), edges(&self.y));
        let mut chart = ChartBuilder::on(&map_area)
            .margin(10)
            .x_label_area_size(55)
            .y_label_area_size(85)
            .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .axis_desc_style(font(17.0).color(&INK))
            .label_style(font(14.0).color(&INK))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(self.z.iter().enumerate().flat_map(|(i, row)| {
                let (xe, ye) = (&xe, &ye);
                row.iter().enumerate().map(move |(j, &v)| {
                    Rectangle::new(
                        [(xe[i], ye[j]), (xe[i + 1], ye[j + 1])],
                        viridis((v - zlo) / (zhi - zlo)).filled(),
                    )
                })
            }))
            .map_err(err)?;
        // The colour bar: 64 bands from zlo to zhi.
        let mut bar = ChartBuilder::on(&bar_area)
            .margin_top(10)
            .margin_bottom(65)
            .margin_right(10)
            .y_label_area_size(0)
            .right_y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, zlo..zhi)
            .map_err(err)?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(&self.z_label)
            .axis_desc_style(font(17.0).color(&INK))
            .label_style(font(14.0).color(&INK))
            .draw()
            .map_err(err)?;
        let bands = 64;
        bar.draw_series((0..bands).map(|k| {
            let a = zlo + (zhi - zlo) * k as f64 / bands as f64;
            let b = zlo + (zhi - zlo) * (k + 1) as f64 / bands as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                viridis((k as f64 + 0.5) / bands as f64).filled(),
            )
        }))
        .map_err(err)?;
        Ok(())
    }

    /// The map as an SVG document body (no XML prolog), for inline use.
    pub fn svg_string(&self) -> Result<String, PlotError> {
        ensure_font()?;
        let mut out = String::new();
        {
            let root = SVGBackend::with_string(&mut out, HEATMAP_SIZE).into_drawing_area();
            self.draw(&root)?;
            root.present()
                .map_err(|e| PlotError::Render(e.to_string()))?;
        }
        Ok(out)
    }

    /// Writes the SVG file (with its XML prolog).
    pub fn write_svg(&self, path: &Path) -> Result<(), PlotError> {
        let svg = self.svg_string()?;
        std::fs::write(
            path,
            format!("<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"no\"?>\n{svg}"),
        )
        .map_err(|e| PlotError::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// Writes the PNG file, drawn in memory first so that a failure leaves no file.
    pub fn write_png(&self, path: &Path) -> Result<(), PlotError> {
        ensure_font()?;
        let (w, h) = HEATMAP_SIZE;
        let mut pixels = vec![0u8; w as usize * h as usize * 3];
        {
            let root = super::glyphs::TextFix {
                inner: BitMapBackend::with_buffer(&mut pixels, HEATMAP_SIZE),
                font: super::plot::font_ref()?,
            }
            .into_drawing_area();
            self.draw(&root)?;
            root.present()
                .map_err(|e| PlotError::Render(e.to_string()))?;
        }
        let write_err = |message: String| PlotError::Write {
            path: path.to_path_buf(),
            message,
        };
        let mut file = BitMapBackend::new(path, HEATMAP_SIZE);
        file.blit_bitmap((0, 0), HEATMAP_SIZE, &pixels)
            .map_err(|e| write_err(e.to_string()))?;
        file.present().map_err(|e| write_err(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(z: Vec<Vec<f64>>) -> HeatMap {
        HeatMap {
            title: "t".into(),
            x_label: "x [m]".into(),
            y_label: "y [m/s]".into(),
            z_label: "F [N]".into(),
            x: (0..z.len()).map(|k| k as f64).collect(),
            y: (0..z[0].len()).map(|k| k as f64 * 0.5).collect(),
            z,
        }
    }

    /// Each grid cell is one rectangle in the SVG in its value's colour: the minimum
    /// cell viridis(0), the maximum viridis(1); the same map gives the same bytes; bad
    /// input is an error.
    #[test]
    fn cells_take_their_values_colour() {
        let z: Vec<Vec<f64>> = (0..4)
            .map(|i| (0..3).map(|j| (i * 3 + j) as f64).collect())
            .collect();
        let m = map(z);
        let svg = m.svg_string().expect("draws");
        assert_eq!(svg, m.svg_string().expect("draws"));
        let hex = |c: RGBColor| format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
        assert!(svg.contains(&hex(viridis(0.0))), "min colour");
        assert!(svg.contains(&hex(viridis(1.0))), "max colour");
        assert!(svg.contains(&hex(viridis(5.0 / 11.0))), "a middle cell");
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        let mut nan = m.clone();
        nan.z[1][1] = f64::NAN;
        assert!(nan.svg_string().is_err());
        let mut ragged = m.clone();
        ragged.z[0].pop();
        assert!(ragged.svg_string().is_err());
        let constant = map(vec![vec![2.0; 2]; 2]);
        assert!(constant.svg_string().is_ok());
    }
}
