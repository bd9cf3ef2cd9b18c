//! `ridelab covariance SCENARIO.toml --out DIR`: stationary r.m.s. of a linear car on its
//! ISO 8608 road by the Lyapunov equation (docs/models.md §7, docs/outputs.md).

use crate::error::{CliError, CliResult};
use crate::output::{json, num, OutDir, Staging};
use ridelab::analysis::covariance::Covariance;
use ridelab::scenario::Scenario;
use ridelab::study::covariance::covariance;
use serde_json::json;
use std::path::Path;
use std::time::Instant;

/// A lift-off probability above this gets a warning on stderr.
pub const LIFT_OFF_WARNING: f64 = 0.01;

/// The covariance.json document (docs/outputs.md).
pub fn covariance_json(s: &Scenario, c: &Covariance, solve_time_s: f64) -> serde_json::Value {
    // The filters were solved once already inside the analysis: these cannot fail.
    let rms = |f: &ridelab::analysis::covariance::RoadFilter| {
        f.variances()
            .map_or((serde_json::Value::Null, serde_json::Value::Null), |v| {
                (json!(v.height.sqrt()), json!(v.rate.sqrt()))
            })
    };
    json!({
        "ridelab_version": env!("CARGO_PKG_VERSION"),
        "scenario": s.name,
        "metrics": c.metrics.values(),
        "units": c.metrics.iter().map(|k| (k.name, json!(k.unit))).collect::<serde_json::Map<String, serde_json::Value>>(),
        "road": {
            "speed": c.speed,
            "tracks": c.filters.iter().map(|f| (f, rms(f))).map(|(f, (height_rms, rate_rms))| json!({
                "alpha": f.alpha,
                "gamma": f.gamma,
                "beta": f.beta,
                "states": f.system.order(),
                "height_rms": height_rms,
                "rate_rms": rate_rms,
                "fit_error_db": f.fit_error_db,
            })).collect::<Vec<_>>(),
            "delays": c.delays.iter().map(|(k, v)| (k.clone(), json!(v))).collect::<serde_json::Map<String, serde_json::Value>>(),
        },
        "verification": {
            "states": c.states,
            "pade_order": c.pade_order,
            "pade_change": c.pade_change,
            "pade_compared_order": c.compared_order,
            "lift_off_probability": c.lift_off_probability.iter().map(|(k, v)| (k.clone(), json!(v))).collect::<serde_json::Map<String, serde_json::Value>>(),
            "lyapunov_residual": c.residual,
            "linearity_error": c.linearity_error,
        },
        "solve_time_s": solve_time_s,
    })
}

pub fn cmd(
    file: &Path,
    out: &OutDir,
    pade_order: usize,
    overrides: &[(String, toml::Value)],
) -> CliResult<()> {
    let f = file.display().to_string();
    let s = Scenario::from_file(file, overrides).map_err(|e| CliError::new(&f, e))?;
    let start = Instant::now();
    let c = covariance(&s, pade_order).map_err(|e| CliError::new(&f, e))?;
    let solve_time_s = start.elapsed().as_secs_f64();
    let stage = Staging::new(out)?;
    stage.write(
        "covariance.json",
        json(&covariance_json(&s, &c, solve_time_s)),
    )?;
    let mut table = String::from("metric,unit,value\n");
    for k in c.metrics.iter() {
        table.push_str(&format!("{},{},{}\n", k.name, k.unit, num(k.value)));
    }
    stage.write("covariance.csv", table)?;
    let dir = stage.commit()?;
    eprintln!(
        "{}: covariance of {} states in {:.3} ms (Lyapunov residual {:.1e}, Padé order {} changes r.m.s. by at most {:.1e} to order {})",
        s.name,
        c.states,
        solve_time_s * 1e3,
        c.residual,
        c.pade_order,
        c.pade_change,
        c.compared_order
    );
    for (corner, p) in &c.lift_off_probability {
        if *p > LIFT_OFF_WARNING {
            eprintln!(
                "warning: {corner}: the tyre would leave the road {:.1} % of the time (Gaussian tyre load, rel_rms {}); the linear analysis keeps it in contact, so its results overstate how well this car is described",
                100.0 * p,
                num(c.metrics.get(&format!("{corner}.tire_force.rel_rms")).unwrap_or(0.0))
            );
        }
    }
    for name in ["body.heave_acc.rms", "body.heave_acc.wk_rms"] {
        if let Some(v) = c.metrics.get(name) {
            eprintln!("  {name} = {}", num(v));
        }
    }
    eprintln!("wrote {}", dir.display());
    Ok(())
}
