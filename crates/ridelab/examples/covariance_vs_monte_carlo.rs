//! The covariance analysis against a long Monte Carlo run, with the speed-up: the study 002
//! quarter or full car (independent tracks) at 20 m/s on class C roads drawn with the
//! shaping filter's own PSD (`spectrum = "filter"`, n_max = 1 cycle/m, so the road rate
//! rolls off above 20 Hz), each run 45 s on its own random stream, r.m.s. over 5–45 s.
//! Prints a Markdown table: covariance, Monte Carlo mean with its 99 % interval, the
//! difference, and the wall times. docs/validation.md quotes its output.
//!
//! `cargo run --release -p ridelab --example covariance_vs_monte_carlo -- quarter 1000`
//! (or `full`; `quarter-band` and `full-band` simulate the band-limited ISO road of the same
//! class on the default band instead); the default is `quarter 100`. A third argument adds `[simulation]` lines
//! (e.g. `"rtol = 1e-9"`).

use rayon::prelude::*;
use ridelab::scenario::{parse_text, Scenario};
use ridelab::study::covariance::covariance;
use std::path::Path;
use std::time::Instant;

fn scenario(
    preset: &str,
    road: &str,
    run_index: u64,
    simulation: &str,
) -> ridelab::Result<Scenario> {
    let text = format!(
        r#"schema_version = 1
seed = 2026
[vehicle]
preset = "{preset}"
[road]
speed = 20.0
tracks = "independent"
[road.profile]
type = "iso8608"
class = "C"
{road}
[simulation]
duration = 45.0
output_rate = 200.0
{simulation}
"#
    );
    Scenario::from_tree(
        parse_text(&text)?,
        Path::new("."),
        "covariance-vs-mc",
        &[],
        run_index,
    )
}

fn main() -> ridelab::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let which = args.first().map_or("quarter", String::as_str);
    let runs: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(100);
    // Optional third argument: extra `[simulation]` lines, e.g. "rtol = 1e-9".
    let simulation = args.get(2).cloned().unwrap_or_default();
    // `quarter`/`full`: roads with the filter's own PSD (n_max = 1 cycle/m as the filter's
    // upper corner); `quarter-band`/`full-band`: the band-limited ISO road of the same
    // class on the default band, which the filter only approximates.
    let road = if which.ends_with("-band") {
        ""
    } else {
        "spectrum = \"filter\"\nn_max = 1.0"
    };
    let (preset, names): (&str, Vec<&str>) = match which.trim_end_matches("-band") {
        "full" => (
            "study002-full",
            vec![
                "body.heave_acc",
                "body.pitch_acc",
                "body.roll_acc",
                "fl.travel",
                "rl.travel",
                "fl.tire_force",
                "rl.tire_force",
            ],
        ),
        _ => (
            "study002-quarter",
            vec!["body.heave_acc", "wheel.travel", "wheel.tire_force"],
        ),
    };
    let s0 = scenario(preset, road, 0, &simulation)?;
    // The analysis' time: the median of 21 solves (the first includes no warm-up cost
    // worth keeping apart, but the median hides scheduler noise).
    let mut times = Vec::new();
    let mut cov = None;
    for _ in 0..21 {
        let start = Instant::now();
        cov = Some(covariance(&s0, 6)?);
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let cov_time = times[times.len() / 2];
    let cov = cov.expect("21 solves");
    let start = Instant::now();
    let ms: Vec<Vec<f64>> = (0..runs)
        .into_par_iter()
        .map(|i| -> ridelab::Result<Vec<f64>> {
            let r = ridelab::study::execute(&scenario(preset, road, i, &simulation)?)?;
            let rec = &r.recording;
            let from = rec.t.iter().position(|&t| t >= 5.0).unwrap_or(0);
            Ok(names
                .iter()
                .map(|n| {
                    let y = &rec.channel(n).unwrap_or(&[])[from..];
                    y.iter().map(|v| v * v).sum::<f64>() / y.len().max(1) as f64
                })
                .collect())
        })
        .collect::<ridelab::Result<_>>()?;
    let mc_time = start.elapsed().as_secs_f64();
    println!(
        "{preset} ({which}), {runs} runs of 45 s (r.m.s. over 5–45 s), {} threads\n",
        rayon::current_num_threads()
    );
    println!("| channel | covariance | Monte Carlo mean | 99 % interval | difference |");
    println!("|---|---|---|---|---|");
    let n = runs as f64;
    // Normal quantile for 99 %: with hundreds of runs the t quantile is within 0.3 % of it.
    let z = 2.576;
    for (k, name) in names.iter().enumerate() {
        let v: Vec<f64> = ms.iter().map(|m| m[k]).collect();
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let half = z * (var / n).sqrt();
        let c = cov.metrics.get(&format!("{name}.rms")).unwrap_or(f64::NAN);
        println!(
            "| `{name}.rms` | {c:.5e} | {:.5e} | [{:.5e}, {:.5e}] | {:+.2} % |",
            mean.sqrt(),
            (mean - half).max(0.0).sqrt(),
            (mean + half).sqrt(),
            100.0 * (c / mean.sqrt() - 1.0)
        );
    }
    println!(
        "\ncovariance: {:.3} ms ({} states, median of 21); Monte Carlo: {:.2} s; speed-up {:.0}×",
        cov_time * 1e3,
        cov.states,
        mc_time,
        mc_time / cov_time
    );
    Ok(())
}
