//! `ridelab design lqr SCENARIO.toml --json`: an LQR gain with its verification.

use crate::error::{CliError, CliResult};
use crate::output::json;
use ridelab::scenario::{lqr_design, Scenario};
use serde_json::json;
use std::path::Path;

use ridelab::linalg::matrix_rows as rows;

pub fn lqr(file: &Path, as_json: bool, overrides: &[(String, toml::Value)]) -> CliResult<()> {
    let f = file.display().to_string();
    let err = |e: ridelab::Error| CliError::new(&f, e);
    let s = Scenario::from_file(file, overrides).map_err(err)?;
    let w = s
        .spec
        .design
        .as_ref()
        .and_then(|d| d.lqr.as_ref())
        .ok_or_else(|| {
            err(ridelab::Error::invalid(
                "design.lqr",
                "missing: the LQR weights (outputs, states, input_weight)",
            ))
        })?;
    let d = lqr_design(&s.model, w).map_err(err)?;
    let sol = &d.solution;
    if as_json {
        let doc = json!({
            "states": d.states,
            "inputs": d.inputs,
            "A": rows(&d.a),
            "B": rows(&d.b),
            "Q": rows(&d.q),
            "R": rows(&d.r),
            "N": rows(&d.n),
            "K": rows(&sol.k),
            "P": rows(&sol.p),
            "closed_loop_eigenvalues": sol.closed_loop_eigenvalues.iter().map(|l| [l.re, l.im]).collect::<Vec<_>>(),
            "riccati_residual": sol.residual,
            "newton_kleinman_steps": sol.refinements,
        });
        print!("{}", json(&doc));
    } else {
        println!(
            "{}: LQR u = -K x, {} states, {} inputs",
            s.name,
            d.states.len(),
            d.inputs.len()
        );
        println!(
            "relative Riccati residual {:.3e} after {} Newton-Kleinman steps",
            sol.residual, sol.refinements
        );
        for (i, input) in d.inputs.iter().enumerate() {
            println!("K[{input}]:");
            for (j, st) in d.states.iter().enumerate() {
                println!("  {st:>24} {:>14.6e}", sol.k[(i, j)]);
            }
        }
        println!("closed-loop eigenvalues:");
        for l in &sol.closed_loop_eigenvalues {
            println!("  {:>12.5} {:+12.5}j", l.re, l.im);
        }
    }
    Ok(())
}
