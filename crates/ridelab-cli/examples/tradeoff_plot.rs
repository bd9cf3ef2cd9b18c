//! The comfort-travel trade-off plots of study 000 (studies/halfcar-mr-ts/README.md):
//! r.m.s. body heave acceleration against the mean of the front and rear r.m.s. travel,
//! for the MR damper held at fixed currents (a line through them), skyhook and the H∞ PDC
//! designs, one plot per test. Reads `OUT/tradeoff.csv` and the skyhook rows of
//! `OUT/pdc-travel-10/closed_loop.csv`, as written by `pdc-tradeoff.sh OUT`; writes
//! `OUT/tradeoff-<test>.{svg,png}`.
//!
//! `cargo run -p ridelab-cli --example tradeoff_plot -- OUT`

use ridelab_cli::report::{write_png, write_svg, PlotSpec, Series};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).ok_or("usage: tradeoff_plot OUT")?;
    let out = Path::new(&out);
    let text = std::fs::read_to_string(out.join("tradeoff.csv"))?;
    let cl = std::fs::read_to_string(out.join("pdc-travel-10/closed_loop.csv"))?;
    let header: Vec<&str> = cl
        .lines()
        .next()
        .ok_or("empty closed_loop.csv")?
        .split(',')
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("no column {name}"))
    };
    let (ca, cf, cr) = (
        col("rms.body.heave_acc")?,
        col("rms.front.travel")?,
        col("rms.rear.travel")?,
    );
    for test in ["bump", "sine"] {
        let mut passive = (Vec::new(), Vec::new());
        let mut pdc = (Vec::new(), Vec::new());
        for line in text.lines().skip(1) {
            let c: Vec<&str> = line.split(',').collect();
            if c[0] != test {
                continue;
            }
            let (acc, travel): (f64, f64) = (c[4].parse()?, c[5].parse()?);
            let target = if c[1].starts_with("passive") {
                &mut passive
            } else {
                &mut pdc
            };
            target.0.push(1e3 * travel);
            target.1.push(acc);
        }
        let mut sky = (Vec::new(), Vec::new());
        for line in cl.lines().skip(1) {
            let c: Vec<&str> = line.split(',').collect();
            if c[0] == test && c[1] == "skyhook" {
                let t: f64 = (c[cf].parse::<f64>()? + c[cr].parse::<f64>()?) / 2.0;
                sky.0.push(1e3 * t);
                sky.1.push(c[ca].parse()?);
            }
        }
        // The passive family as a line in order of travel.
        let mut order: Vec<usize> = (0..passive.0.len()).collect();
        order.sort_by(|&i, &j| passive.0[i].total_cmp(&passive.0[j]));
        let spec = PlotSpec::new(
            format!("Study 000 half car, {test}: comfort against travel"),
            "mean r.m.s. suspension travel, front and rear [mm]",
            "r.m.s. body heave acceleration [m/s^2]",
        )
        .with_series(
            Series::new(
                "MR damper held at 0.18 to 1.75 A",
                order.iter().map(|&i| passive.0[i]).collect(),
                order.iter().map(|&i| passive.1[i]).collect(),
            )
            .with_color(0),
        )
        .with_series(
            Series::points("MR damper held (each current)", passive.0, passive.1).with_color(0),
        )
        .with_series(Series::points("H∞ PDC, travel weight 1 to 10^5", pdc.0, pdc.1).with_color(3))
        .with_series(Series::points("skyhook on-off", sky.0, sky.1).with_color(2));
        write_svg(&spec, &out.join(format!("tradeoff-{test}.svg")))?;
        write_png(&spec, &out.join(format!("tradeoff-{test}.png")))?;
    }
    println!(
        "wrote {}",
        out.join("tradeoff-{bump,sine}.{svg,png}").display()
    );
    Ok(())
}
