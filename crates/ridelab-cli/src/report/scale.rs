//! Axis arithmetic behind [`super::plot`]: data extents, padded ranges, tick positions, tick
//! labels, point decimation and legend placement.
//!
//! Everything here works in *axis space*: the plain value for a linear axis and `log10(value)`
//! for a logarithmic one, so a single linear pixel mapping serves both kinds of axis. Nothing in
//! this module draws; it is plain arithmetic and is unit-tested on its own.

/// A closed interval `lo..=hi` in axis space, with `lo <= hi` and both ends finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Span {
    pub lo: f64,
    pub hi: f64,
}

impl Span {
    /// The smallest span holding every value, or `None` when there are no values.
    /// The values must be finite (the callers validate first).
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Span> {
        values.into_iter().fold(None, |acc, v| match acc {
            None => Some(Span { lo: v, hi: v }),
            Some(s) => Some(Span {
                lo: s.lo.min(v),
                hi: s.hi.max(v),
            }),
        })
    }

    /// The smallest span holding both spans.
    pub fn union(self, other: Span) -> Span {
        Span {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    pub fn width(self) -> f64 {
        self.hi - self.lo
    }

    /// True when the span is a single value for plotting purposes: zero width, or a width so
    /// small against the magnitude of its ends that ticks could not be told apart.
    fn is_degenerate(self) -> bool {
        let scale = self.lo.abs().max(self.hi.abs());
        self.width() <= scale * 1e-12
    }

    /// Turn the data extent into an axis range.
    ///
    /// * A degenerate (constant) extent becomes `mid ± half_width(mid)`, symmetric around the
    ///   value, so a constant series is drawn as a flat line through the middle of the plot.
    /// * Otherwise the extent is widened by `pad_fraction` of its width on both sides.
    ///
    /// Returns `None` when the result would not be finite (data close to `f64::MAX`).
    pub fn to_axis_range(self, pad_fraction: f64, half_width: impl Fn(f64) -> f64) -> Option<Span> {
        let out = if self.is_degenerate() {
            let mid = self.lo + (self.hi - self.lo) / 2.0;
            let half = half_width(mid);
            Span {
                lo: mid - half,
                hi: mid + half,
            }
        } else {
            let pad = self.width() * pad_fraction;
            Span {
                lo: self.lo - pad,
                hi: self.hi + pad,
            }
        };
        let ok = out.lo.is_finite()
            && out.hi.is_finite()
            && out.width().is_finite()
            && out.hi > out.lo
            && !out.is_degenerate();
        ok.then_some(out)
    }
}

/// Half-width used for a constant linear series: 10 % of the value, or 1 when the value is 0
/// (or so tiny that 10 % of it is not a normal float).
pub(crate) fn linear_half_width(mid: f64) -> f64 {
    let half = mid.abs() * 0.1;
    if half.is_normal() {
        half
    } else {
        1.0
    }
}

/// Half-width (in decades) used for a logarithmic axis whose data has a single x value.
pub(crate) fn log_half_width(_mid: f64) -> f64 {
    0.5
}

/// Tick positions for one axis, in axis space.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ticks {
    /// Labelled ticks, drawn with the stronger grid line.
    pub major: Vec<f64>,
    /// Unlabelled ticks, drawn with the faint grid line.
    pub minor: Vec<f64>,
    /// How to print the labels of `major`.
    pub format: TickFormat,
}

/// How tick labels are printed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum TickFormat {
    /// Linear axis: fixed decimals, or scientific notation with a fixed mantissa precision.
    Fixed {
        decimals: usize,
    },
    Scientific {
        mantissa_decimals: usize,
    },
    /// Logarithmic axis: the label is `10^u` printed with up to 3 significant digits.
    Log10,
}

impl TickFormat {
    /// The label for the tick at axis-space position `u`.
    pub fn label(self, u: f64) -> String {
        match self {
            TickFormat::Fixed { decimals } => {
                let s = format!("{u:.decimals$}");
                // "-0.00" reads badly; a tick at zero is exactly zero.
                if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
                    s[1..].to_string()
                } else {
                    s
                }
            }
            TickFormat::Scientific { mantissa_decimals } => {
                if u == 0.0 {
                    "0".to_string()
                } else {
                    format!("{u:.mantissa_decimals$e}")
                }
            }
            TickFormat::Log10 => format_significant(10f64.powf(u), 3),
        }
    }
}

/// Print a positive number with at most `digits` significant digits and no trailing zeros:
/// plain decimals between 0.001 and 100 000, otherwise scientific (`2e-5`, `1.5e6`).
pub(crate) fn format_significant(v: f64, digits: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = digits.max(1);
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let exponent = a.log10().floor() as i64;
        let decimals = (digits as i64 - 1 - exponent).max(0) as usize;
        trim_zeros(&format!("{v:.decimals$}"))
    } else {
        let s = format!("{v:.prec$e}", prec = digits - 1);
        match s.split_once('e') {
            Some((mantissa, exp)) => format!("{}e{exp}", trim_zeros(mantissa)),
            None => s,
        }
    }
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// A "nice" step (1, 2 or 5 times a power of ten) giving about `target` intervals over `width`,
/// returned with its leading digit.
fn nice_step(width: f64, target: usize) -> (f64, u8) {
    let raw = width / target.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let norm = raw / magnitude;
    let (mantissa, digit) = if norm < 1.5 {
        (1.0, 1)
    } else if norm < 3.5 {
        (2.0, 2)
    } else if norm < 7.5 {
        (5.0, 5)
    } else {
        (10.0, 1)
    };
    (mantissa * magnitude, digit)
}

/// Every multiple of `step` inside `span` (with a little tolerance at the ends), computed as
/// `k * step` rather than by accumulation so there is no drift.
fn multiples(span: Span, step: f64) -> Vec<(i64, f64)> {
    let eps = 1e-9;
    let first = (span.lo / step - eps).ceil();
    let last = (span.hi / step + eps).floor();
    if !(first.is_finite() && last.is_finite()) || last < first || last - first > 10_000.0 {
        return Vec::new();
    }
    let (first, last) = (first as i64, last as i64);
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            // Snap values that are zero up to rounding to an exact zero.
            (k, if v.abs() < step * eps { 0.0 } else { v })
        })
        .collect()
}

/// Ticks for a linear axis: about `target` labelled intervals at 1-2-5 steps, with faint minor
/// lines between them.
pub(crate) fn linear_ticks(span: Span, target: usize) -> Ticks {
    let (step, digit) = nice_step(span.width(), target);
    let major: Vec<f64> = multiples(span, step).into_iter().map(|(_, v)| v).collect();
    let subdivisions: i64 = if digit == 2 { 4 } else { 5 };
    let minor = multiples(span, step / subdivisions as f64)
        .into_iter()
        .filter(|(k, _)| k % subdivisions != 0)
        .map(|(_, v)| v)
        .collect();

    let max_abs = span.lo.abs().max(span.hi.abs());
    let step_exp = step.log10().floor() as i64;
    let format = if max_abs >= 1e6 || (max_abs < 1e-3 && max_abs > 0.0) {
        let value_exp = max_abs.log10().floor() as i64;
        TickFormat::scientific(value_exp - step_exp)
    } else {
        TickFormat::Fixed {
            decimals: (-step_exp).clamp(0, 12) as usize,
        }
    };
    Ticks {
        major,
        minor,
        format,
    }
}

impl TickFormat {
    fn scientific(mantissa_decimals: i64) -> TickFormat {
        TickFormat::Scientific {
            mantissa_decimals: mantissa_decimals.clamp(0, 12) as usize,
        }
    }
}

/// Ticks for a log10 axis (`span` is in decades, i.e. log10 of the data).
///
/// * Up to 12 decades: a labelled tick at every power of ten, faint lines at 2..9 × 10^k when
///   the span is at most 6 decades.
/// * More than 12 decades: labelled ticks every n-th decade, the others faint.
/// * Less than about two decades: 2 and 5 × 10^k are labelled as well; if that still gives fewer
///   than three labels (a narrow range), a linear 1-2-5 tick set in data space is used.
pub(crate) fn log_ticks(span: Span) -> Ticks {
    let decades = multiples(span, 1.0);
    if span.width() > 12.0 {
        let every = (span.width() / 10.0).ceil() as i64;
        let (major, minor): (Vec<_>, Vec<_>) = decades.iter().partition(|(k, _)| k % every == 0);
        return Ticks {
            major: major.into_iter().map(|(_, v)| v).collect(),
            minor: minor.into_iter().map(|(_, v)| v).collect(),
            format: TickFormat::Log10,
        };
    }

    // Candidate positions d + log10(m) for every decade touching the span.
    let first = span.lo.floor() as i64;
    let last = span.hi.ceil() as i64;
    let inside = |u: f64| u >= span.lo - 1e-9 && u <= span.hi + 1e-9;
    let mut major = Vec::new();
    let mut minor = Vec::new();
    let label_2_5 = decades.len() < 2;
    for d in first..=last {
        for m in 1..=9u32 {
            let u = d as f64 + f64::from(m).log10();
            if !inside(u) {
                continue;
            }
            if m == 1 || (label_2_5 && (m == 2 || m == 5)) {
                major.push(u);
            } else if span.width() <= 6.0 {
                minor.push(u);
            }
        }
    }
    if major.len() >= 3 {
        return Ticks {
            major,
            minor,
            format: TickFormat::Log10,
        };
    }

    // Narrow range: nice linear ticks in data space, mapped back to log space.
    let data = Span {
        lo: 10f64.powf(span.lo),
        hi: 10f64.powf(span.hi),
    };
    let lin = linear_ticks(data, 5);
    let to_log =
        |v: Vec<f64>| -> Vec<f64> { v.into_iter().filter(|x| *x > 0.0).map(f64::log10).collect() };
    Ticks {
        major: to_log(lin.major),
        minor: to_log(lin.minor),
        format: TickFormat::Log10,
    }
}

/// Reduce a long polyline for drawing with the min/max-per-pixel-column method.
///
/// The x range `x_span` is divided into `columns` equal columns (one per pixel of plot width).
/// Consecutive points that fall into the same column are replaced by at most four of them, kept
/// in their original order: the first, the lowest, the highest and the last. Every peak and
/// trough therefore survives (the drawn envelope is identical at pixel resolution) while the
/// point count drops to at most `4 × columns`. Points are grouped by *consecutive runs*, so data
/// whose x is not monotonic is still drawn correctly, only with less reduction.
pub(crate) fn decimate(points: &[(f64, f64)], x_span: Span, columns: u32) -> Vec<(f64, f64)> {
    let columns = columns.max(1);
    let scale = f64::from(columns) / x_span.width();
    let column_of = |x: f64| -> i64 {
        let c = ((x - x_span.lo) * scale).floor();
        c.clamp(0.0, f64::from(columns - 1)) as i64
    };
    let mut out = Vec::with_capacity((columns as usize * 4).min(points.len()));
    let mut start = 0;
    while start < points.len() {
        let col = column_of(points[start].0);
        let mut end = start + 1;
        let (mut i_min, mut i_max) = (start, start);
        while end < points.len() && column_of(points[end].0) == col {
            if points[end].1 < points[i_min].1 {
                i_min = end;
            }
            if points[end].1 > points[i_max].1 {
                i_max = end;
            }
            end += 1;
        }
        let mut keep = [start, i_min, i_max, end - 1];
        keep.sort_unstable();
        let mut previous = None;
        for i in keep {
            if previous != Some(i) {
                out.push(points[i]);
                previous = Some(i);
            }
        }
        start = end;
    }
    out
}

/// The four legend corners tried, in order of preference when they are equally free.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Corner {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
}

/// Pick the legend corner that hides the least of the drawn lines.
///
/// The plot area is rasterised onto a coarse grid; every line segment marks the cells it
/// crosses. A legend box of `legend_frac` (width, height as fractions of the plot area) is
/// tried in each corner and the one covering the fewest marked cells wins; ties go to the
/// earlier corner in [`Corner`] order, so the choice is deterministic.
/// `lines` are polylines in axis space, mapped with `x_span` and `y_span`.
pub(crate) fn pick_legend_corner(
    lines: &[&[(f64, f64)]],
    x_span: Span,
    y_span: Span,
    legend_frac: (f64, f64),
) -> Corner {
    const GW: usize = 80;
    const GH: usize = 48;
    let mut grid = vec![false; GW * GH];
    let to_cell = |x: f64, y: f64| -> (f64, f64) {
        (
            (x - x_span.lo) / x_span.width() * GW as f64,
            (y - y_span.lo) / y_span.width() * GH as f64,
        )
    };
    let mut mark = |cx: f64, cy: f64| {
        let ix = cx.floor().clamp(0.0, (GW - 1) as f64) as usize;
        let iy = cy.floor().clamp(0.0, (GH - 1) as f64) as usize;
        grid[iy * GW + ix] = true;
    };
    for line in lines {
        for (i, &(x, y)) in line.iter().enumerate() {
            let (cx, cy) = to_cell(x, y);
            mark(cx, cy);
            if let Some(&(px, py)) = i.checked_sub(1).and_then(|j| line.get(j)) {
                let (pcx, pcy) = to_cell(px, py);
                let steps = ((cx - pcx).abs().max((cy - pcy).abs()) * 2.0)
                    .ceil()
                    .min(400.0);
                let n = steps.max(1.0) as usize;
                for s in 1..n {
                    let t = s as f64 / n as f64;
                    mark(pcx + (cx - pcx) * t, pcy + (cy - pcy) * t);
                }
            }
        }
    }
    let bw = ((legend_frac.0 * GW as f64).ceil() as usize).clamp(1, GW);
    let bh = ((legend_frac.1 * GH as f64).ceil() as usize).clamp(1, GH);
    let count = |x0: usize, y0: usize| -> usize {
        (y0..y0 + bh)
            .map(|iy| {
                grid[iy * GW + x0..iy * GW + x0 + bw]
                    .iter()
                    .filter(|c| **c)
                    .count()
            })
            .sum()
    };
    // Grid row 0 is the *bottom* of the plot (low y values).
    let candidates = [
        (Corner::UpperRight, count(GW - bw, GH - bh)),
        (Corner::UpperLeft, count(0, GH - bh)),
        (Corner::LowerRight, count(GW - bw, 0)),
        (Corner::LowerLeft, count(0, 0)),
    ];
    let mut best = candidates[0];
    for c in candidates.into_iter().skip(1) {
        if c.1 < best.1 {
            best = c;
        }
    }
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_extent_becomes_symmetric_range() {
        let s = Span { lo: 5.0, hi: 5.0 }
            .to_axis_range(0.05, linear_half_width)
            .expect("range");
        assert!((s.lo - 4.5).abs() < 1e-12 && (s.hi - 5.5).abs() < 1e-12);
        let z = Span { lo: 0.0, hi: 0.0 }
            .to_axis_range(0.05, linear_half_width)
            .expect("range");
        assert_eq!((z.lo, z.hi), (-1.0, 1.0));
    }

    #[test]
    fn huge_extent_is_rejected() {
        let s = Span {
            lo: -f64::MAX,
            hi: f64::MAX,
        };
        assert!(s.to_axis_range(0.05, linear_half_width).is_none());
    }

    #[test]
    fn linear_ticks_are_nice() {
        let t = linear_ticks(Span { lo: 0.0, hi: 10.0 }, 8);
        assert_eq!(
            t.major,
            vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]
        );
        assert_eq!(t.format.label(3.0), "3");
        let t = linear_ticks(
            Span {
                lo: -0.013,
                hi: 0.021,
            },
            6,
        );
        assert!(t.major.contains(&0.0));
        assert_eq!(t.format.label(0.005), "0.005");
        assert_eq!(t.format.label(-0.0), "0.000");
    }

    #[test]
    fn log_ticks_mark_decades() {
        let t = log_ticks(Span { lo: -1.0, hi: 2.0 });
        assert_eq!(t.major.len(), 4);
        let labels: Vec<String> = t.major.iter().map(|u| t.format.label(*u)).collect();
        assert_eq!(labels, ["0.1", "1", "10", "100"]);
        assert_eq!(t.minor.len(), 24);
        // Narrow range still gets at least a few labels.
        let narrow = log_ticks(Span { lo: 0.1, hi: 0.3 });
        assert!(narrow.major.len() >= 3, "{narrow:?}");
    }

    #[test]
    fn significant_formatting() {
        assert_eq!(format_significant(1000.0, 3), "1000");
        assert_eq!(format_significant(0.02, 3), "0.02");
        assert_eq!(format_significant(2e-5, 3), "2e-5");
        assert_eq!(format_significant(1.5e6, 3), "1.5e6");
    }

    #[test]
    fn decimation_keeps_extremes() {
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| {
                let x = i as f64;
                (x, if i == 4321 { 50.0 } else { (x * 0.01).sin() })
            })
            .collect();
        let out = decimate(
            &pts,
            Span {
                lo: 0.0,
                hi: 9999.0,
            },
            800,
        );
        assert!(out.len() <= 3200, "{}", out.len());
        assert!(out.contains(&(4321.0, 50.0)));
        assert_eq!(out.first(), pts.first());
        assert_eq!(out.last(), pts.last());
    }

    #[test]
    fn legend_avoids_occupied_corner() {
        // A line rising to the upper right: the upper-left corner is free.
        let line = vec![(0.0, 0.0), (1.0, 1.0)];
        let span = Span { lo: 0.0, hi: 1.0 };
        let c = pick_legend_corner(&[&line], span, span, (0.3, 0.2));
        assert_eq!(c, Corner::UpperLeft);
    }
}
