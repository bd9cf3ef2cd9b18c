//! The road (profiles on two tracks, motion, CSV profiles) and the external loads.

use crate::error::{require_finite, require_non_negative, require_positive, Error, Result};
use crate::road::fade::FadeIn;
use crate::road::iso8608::{Iso8608Profile, Iso8608Settings, RoadClass, Spectrum};
use crate::road::iso8608_chunked::{ChunkedIso8608Profile, CHUNKED_ABOVE};
use crate::road::{
    Bump, BumpHole, Chirp, Flat, Motion, Profile, Road, Sine, Step, SumProfile, TableProfile,
};
use crate::scenario::schema::*;
use crate::vehicle::Loads;
use crate::TimeTable;
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::sync::Arc;

pub(super) fn table(path: &str, t: &TableSpec) -> Result<TimeTable> {
    TimeTable::new(t.t.clone(), t.value.clone(), path)
}

/// Forward motion from `road.speed` and `road.start`.
pub fn motion(spec: &RoadSpec) -> Result<Motion> {
    let start = require_finite("road.start", spec.start)?;
    match &spec.speed {
        SpeedSpec::Constant(v) => {
            require_positive("road.speed", *v)?;
            Motion::constant(start, *v)
        }
        SpeedSpec::Table(t) => Motion::table(start, t.t.clone(), t.value.clone(), "road.speed"),
    }
}

/// Reads a CSV road (distance, left height, right height; SI; optional header line).
pub fn read_csv_road(file: &Path, path: &str) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let text = crate::input::read_text(file)
        .map_err(|e| Error::invalid(path, format!("cannot read `{}`: {e}", file.display())))?;
    parse_csv_road(&text, &file.display().to_string(), path)
}

/// Parses the text of a CSV road (as [`read_csv_road`]); `file` names it in messages,
/// `path` is the scenario key the errors are reported at.
pub fn parse_csv_road(
    text: &str,
    file: &str,
    path: &str,
) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let (mut s, mut l, mut r) = (Vec::new(), Vec::new(), Vec::new());
    let mut header_seen = false;
    let mut columns: Option<usize> = None;
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cols: Vec<&str> = line.split(',').map(str::trim).collect();
        let nums: std::result::Result<Vec<f64>, _> =
            cols.iter().map(|c| c.parse::<f64>()).collect();
        match nums {
            Ok(n) if (n.len() == 2 || n.len() == 3) && columns.is_some_and(|c| c != n.len()) => {
                return Err(Error::invalid(path, format!("`{}` line {}: {} columns where the rows before have {}; every row needs the same columns", file, k + 1, n.len(), columns.unwrap_or(0))))
            }
            Ok(n) if n.len() == 2 || n.len() == 3 => {
                columns = Some(n.len());
                s.push(n[0]);
                l.push(n[1]);
                r.push(*n.get(2).unwrap_or(&n[1]));
            }
            Ok(n) => {
                return Err(Error::invalid(path, format!("`{}` line {}: expected 2 or 3 columns (distance m, left height m[, right height m]), got {}", file, k + 1, n.len())))
            }
            // A header: the first line that is not a comment, before any data.
            Err(_) if s.is_empty() && !header_seen => {
                header_seen = true;
                continue;
            }
            Err(_) => {
                return Err(Error::invalid(path, format!("`{}` line {}: not a number", file, k + 1)))
            }
        }
    }
    Ok((s, l, r))
}

/// The ISO 8608 settings of an `iso8608` profile part at `path` (its class defaults with
/// the given fields, [`iso8608_settings`]); any other kind of part is refused at `path`.
pub fn iso8608_part(part: &ProfileSpec, path: &str) -> Result<Iso8608Settings> {
    match part {
        ProfileSpec::Iso8608 {
            class,
            gd_n0,
            waviness,
            n_min,
            n_max,
            spectrum,
            ..
        } => iso8608_settings(
            class,
            [*gd_n0, *waviness, *n_min, *n_max],
            spectrum.as_deref(),
            path,
        ),
        _ => Err(Error::invalid(path, "must be an `iso8608` profile part")),
    }
}

/// The settings of an `iso8608` profile part at `path`: the class letter, the optional
/// `[gd_n0, waviness, n_min, n_max]` (class defaults where absent) and `spectrum`
/// (`band` or `filter`), validated; errors name `path.<field>`.
pub fn iso8608_settings(
    class: &str,
    given: [Option<f64>; 4],
    spectrum: Option<&str>,
    path: &str,
) -> Result<Iso8608Settings> {
    let c = RoadClass::from_letter(class).ok_or_else(|| {
        Error::invalid(
            format!("{path}.class"),
            format!("unknown ISO 8608 class `{class}`; allowed: A, B, C, D, E, F, G, H"),
        )
    })?;
    let d = Iso8608Settings::from_class(c);
    let [gd_n0, waviness, n_min, n_max] = given;
    let set = Iso8608Settings {
        gd_n0: gd_n0.unwrap_or(d.gd_n0),
        waviness: waviness.unwrap_or(d.waviness),
        n_min: n_min.unwrap_or(d.n_min),
        n_max: n_max.unwrap_or(d.n_max),
        spectrum: match spectrum {
            None | Some("band") => Spectrum::Band,
            Some("filter") => Spectrum::Filter,
            Some(other) => {
                return Err(Error::invalid(
                    format!("{path}.spectrum"),
                    format!("unknown spectrum `{other}`; allowed: band, filter"),
                ))
            }
        },
    };
    set.validate().map_err(|e| e.within(path))?;
    Ok(set)
}

/// Default fade-in length of random profiles (m).
pub const DEFAULT_FADE_IN: f64 = 10.0;

/// One profile part; `start` is the front axle's distance at t = 0 (random profiles
/// fade in from there).
/// The most road wavelengths a run may drive over: the integrator resolves each, so a
/// 1e-9 m sine (which used to hang) is refused with its key.
const MAX_ROAD_CYCLES: f64 = 1e7;

/// `wavelength` (m) if the road span `range` holds at most [`MAX_ROAD_CYCLES`] of it.
fn cycles_ok(path: &str, wavelength: f64, range: (f64, f64)) -> Result<f64> {
    let cycles = (range.1 - range.0).abs() / wavelength;
    if cycles > MAX_ROAD_CYCLES {
        return Err(Error::invalid(
            path,
            format!(
                "a wavelength of {} m over the {} m the wheels drive (road.speed × simulation.duration, and the wheelbase) is {} cycles; allowed: at most 1e7",
                crate::number::format(wavelength),
                crate::number::format((range.1 - range.0).abs()),
                crate::number::format(cycles)
            ),
        ));
    }
    Ok(wavelength)
}

/// A spatial frequency n (cycles/m) checked as the wavelength 1/n, returned unchanged.
fn spatial_frequency(path: &str, n: f64, range: (f64, f64)) -> Result<f64> {
    cycles_ok(path, 1.0 / n, range).map(|_| n)
}

#[allow(clippy::too_many_arguments)]
fn profile(
    p: &ProfileSpec,
    start: f64,
    path: &str,
    side: &str,
    base_dir: &Path,
    range: (f64, f64),
    rng: &mut ChaCha8Rng,
) -> Result<Box<dyn Profile>> {
    let f = |k: &str, v: f64| require_finite(&format!("{path}.{k}"), v);
    let pos = |k: &str, v: f64| require_positive(&format!("{path}.{k}"), v);
    let nonneg = |k: &str, v: f64| require_non_negative(&format!("{path}.{k}"), v);
    Ok(match p {
        ProfileSpec::Flat {} => Box::new(Flat),
        ProfileSpec::Step {
            at,
            height,
            rise_length,
        } => Box::new(Step {
            at: f("at", *at)?,
            height: f("height", *height)?,
            rise_length: nonneg("rise_length", *rise_length)?,
        }),
        ProfileSpec::Bump {
            start,
            length,
            height,
        } => Box::new(Bump {
            start: f("start", *start)?,
            length: pos("length", *length)?,
            height: f("height", *height)?,
        }),
        ProfileSpec::BumpHole {
            start,
            edge,
            height,
            bump_length,
            gap,
            depth,
            hole_length,
        } => Box::new(BumpHole {
            start: f("start", *start)?,
            edge: nonneg("edge", *edge)?,
            height: f("height", *height)?,
            bump_length: nonneg("bump_length", *bump_length)?,
            gap: nonneg("gap", *gap)?,
            depth: f("depth", *depth)?,
            hole_length: nonneg("hole_length", *hole_length)?,
        }),
        ProfileSpec::Sine {
            start,
            length,
            amplitude,
            wavelength,
            phase,
        } => Box::new(Sine {
            start: f("start", *start)?,
            length: match length {
                Some(l) => pos("length", *l)?,
                None => f64::INFINITY,
            },
            amplitude: f("amplitude", *amplitude)?,
            wavelength: cycles_ok(
                &format!("{path}.wavelength"),
                pos("wavelength", *wavelength)?,
                range,
            )?,
            phase: f("phase", *phase)?,
        }),
        ProfileSpec::Chirp {
            start,
            length,
            amplitude,
            n_start,
            n_end,
        } => Box::new(Chirp {
            start: f("start", *start)?,
            length: pos("length", *length)?,
            amplitude: f("amplitude", *amplitude)?,
            n_start: spatial_frequency(
                &format!("{path}.n_start"),
                pos("n_start", *n_start)?,
                range,
            )?,
            n_end: spatial_frequency(&format!("{path}.n_end"), pos("n_end", *n_end)?, range)?,
        }),
        ProfileSpec::Iso8608 { fade_in, .. } => {
            let set = iso8608_part(p, path)?;
            let fade = nonneg("fade_in", fade_in.unwrap_or(DEFAULT_FADE_IN))?;
            // Long roads in lazily synthesised chunks, so memory does not grow with the
            // distance driven; shorter ones in one exact piece.
            let inner: Box<dyn Profile> = if range.1 - range.0 > CHUNKED_ABOVE {
                Box::new(
                    ChunkedIso8608Profile::generate(&set, range.0, range.1, rng)
                        .map_err(|e| e.within(path))?,
                )
            } else {
                Box::new(
                    Iso8608Profile::generate(&set, range.0, range.1, rng)
                        .map_err(|e| e.within(path))?,
                )
            };
            if fade > 0.0 {
                Box::new(FadeIn {
                    inner,
                    from: start,
                    length: fade,
                })
            } else {
                inner
            }
        }
        ProfileSpec::Csv { file, column } => {
            let fp = format!("{path}.file");
            let (s, l, r) = read_csv_road(&base_dir.join(file), &fp)?;
            let col = column.as_deref().unwrap_or(side);
            let h = match col {
                "left" => l,
                "right" => r,
                other => {
                    return Err(Error::invalid(
                        format!("{path}.column"),
                        format!("unknown column `{other}`; allowed: left, right"),
                    ))
                }
            };
            Box::new(TableProfile::new(s, h, &fp)?)
        }
    })
}

fn track(
    list: &[ProfileSpec],
    start: f64,
    path: &str,
    side: &str,
    base_dir: &Path,
    range: (f64, f64),
    rng: &mut ChaCha8Rng,
) -> Result<Arc<dyn Profile>> {
    let mut parts = Vec::new();
    for (k, p) in list.iter().enumerate() {
        parts.push(profile(
            p,
            start,
            &format!("{path}[{k}]"),
            side,
            base_dir,
            range,
            rng,
        )?);
    }
    Ok(match parts.len() {
        0 => Arc::new(Flat),
        1 => Arc::from(parts.remove(0)),
        _ => Arc::new(SumProfile { parts }),
    })
}

/// Builds the two-track road. `range` is the distance span the wheels cover (m).
/// Random parts draw from `rng` in order: left track parts, then right track parts.
/// `right_used` is false when no wheel runs on the right track (the quarter car): an
/// independent right track is then not synthesised (it is the last draw, so the left
/// track is the same either way) and the left one stands in for it.
pub fn road(
    spec: &RoadSpec,
    base_dir: &Path,
    range: (f64, f64),
    rng: &mut ChaCha8Rng,
    right_used: bool,
) -> Result<Road> {
    let motion = motion(spec)?;
    let independent = spec.tracks == Some(Tracks::Independent);
    let (left, right) = match (&spec.profile, &spec.left, &spec.right) {
        (Some(p), None, None) => {
            // Identical tracks: the right track's random parts replay the left track's
            // stream (same phases); a CSV part still reads each track's own column.
            let replay = rng.clone();
            let l = track(p, spec.start, "road.profile", "left", base_dir, range, rng)?;
            let has_csv = p.iter().any(|x| matches!(x, ProfileSpec::Csv { .. }));
            let r = if independent && right_used {
                track(p, spec.start, "road.profile", "right", base_dir, range, rng)?
            } else if has_csv {
                let mut replay = replay;
                track(
                    p,
                    spec.start,
                    "road.profile",
                    "right",
                    base_dir,
                    range,
                    &mut replay,
                )?
            } else {
                l.clone()
            };
            (l, r)
        }
        (None, l, r) => {
            if spec.tracks.is_some() {
                return Err(Error::invalid("road.tracks", "applies only with road.profile (both tracks); with road.left / road.right each track is given"));
            }
            let empty = Vec::new();
            (
                track(
                    l.as_ref().unwrap_or(&empty),
                    spec.start,
                    "road.left",
                    "left",
                    base_dir,
                    range,
                    rng,
                )?,
                track(
                    r.as_ref().unwrap_or(&empty),
                    spec.start,
                    "road.right",
                    "right",
                    base_dir,
                    range,
                    rng,
                )?,
            )
        }
        (Some(_), _, _) => {
            return Err(Error::invalid(
                "road.profile",
                "give either road.profile (both tracks) or road.left / road.right, not both",
            ))
        }
    };
    Ok(Road {
        left,
        right,
        motion,
    })
}

pub fn loads(spec: &LoadsSpec) -> Result<Loads> {
    Ok(Loads {
        heave_force: spec
            .heave_force
            .as_ref()
            .map(|t| table("loads.heave_force", t))
            .transpose()?,
        pitch_moment: spec
            .pitch_moment
            .as_ref()
            .map(|t| table("loads.pitch_moment", t))
            .transpose()?,
        roll_moment: spec
            .roll_moment
            .as_ref()
            .map(|t| table("loads.roll_moment", t))
            .transpose()?,
    })
}
