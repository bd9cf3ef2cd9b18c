//! `ridelab linear SCENARIO.toml --json`: state-space matrices and modes.

use crate::error::{CliError, CliResult};
use crate::output::json;
use ridelab::analysis::{linearize, modes};
use ridelab::scenario::Scenario;
use serde_json::json;
use std::path::Path;

use ridelab::linalg::matrix_rows as rows;

pub fn cmd(file: &Path, as_json: bool, overrides: &[(String, toml::Value)]) -> CliResult<()> {
    let f = file.display().to_string();
    let s = Scenario::from_file(file, overrides).map_err(|e| CliError::new(&f, e))?;
    let lin = linearize(&s.model).map_err(|e| CliError::new(&f, e))?;
    let ms = modes(&lin.a).map_err(|e| CliError::new(&f, e))?;
    if as_json {
        let doc = json!({
            "states": lin.states,
            "inputs": lin.inputs,
            "A": rows(&lin.a),
            "B": rows(&lin.b),
            "modes": ms.iter().map(|m| json!({
                "frequency_hz": m.frequency_hz,
                "damping_ratio": m.damping_ratio,
                "eigenvalue": [m.eigenvalue.re, m.eigenvalue.im],
            })).collect::<Vec<_>>(),
        });
        print!("{}", json(&doc));
    } else {
        println!(
            "{}: {} states, {} inputs",
            s.name,
            lin.states.len(),
            lin.inputs.len()
        );
        println!("{:>12} {:>10} {:>24}", "f [Hz]", "zeta", "eigenvalue");
        for m in ms {
            println!(
                "{:>12.6} {:>10.6} {:>11.5} {:+11.5}j",
                m.frequency_hz, m.damping_ratio, m.eigenvalue.re, m.eigenvalue.im
            );
        }
    }
    Ok(())
}
