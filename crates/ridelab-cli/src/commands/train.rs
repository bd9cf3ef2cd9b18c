//! `ridelab train nn TRAIN.toml --out DIR`: direct policy search of an MLP controller by
//! an evolution strategy on simulation.

use crate::error::{CliError, CliResult};
use crate::figures::write_plot;
use crate::output::{csv, json, OutDir, Staging};
use crate::report::{render_html, Block, PlotSpec, Series};
use crate::study::{beside, load};
use indicatif::{ProgressBar, ProgressStyle};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use rayon::prelude::*;
use ridelab::control::nn::{Layer, MlpSpec, NnInput};
use ridelab::control::NnController;
use ridelab::scenario::{read_tree, Scenario};
use ridelab::sim::Runner;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrainSpec {
    schema_version: i64,
    #[serde(default)]
    name: Option<String>,
    /// The training scenarios (all with actuators): the objective is their mean.
    case: Vec<CaseSpec>,
    network: NetworkSpec,
    training: EsSpec,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseSpec {
    scenario: String,
    #[serde(default)]
    set: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NetworkSpec {
    inputs: Vec<NnInput>,
    /// Hidden layer sizes (tanh); the output layer is linear.
    hidden: Vec<usize>,
    /// N per unit of network output.
    output_scale: f64,
    /// Optional warm start: a linear law u = Σ gains_k · input_k (N per input unit, before
    /// scaling), put into the first hidden unit in its linear range — e.g. a PID's gains.
    #[serde(default)]
    init_linear: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EsSpec {
    iterations: usize,
    /// Antithetic pairs per iteration.
    population: usize,
    sigma: f64,
    learning_rate: f64,
    seed: u64,
    /// Objective: mean over cases of rms(objective_channel) / its passive value
    /// + force_weight · rms(actuator force) / output_scale (+ the tyre term below).
    objective_channel: String,
    #[serde(default)]
    force_weight: f64,
    /// + tyre_weight · rms(dynamic tyre force) / static load (road holding).
    #[serde(default)]
    tyre_weight: f64,
    /// Output limit during training and in the written controller (N).
    max_force: f64,
}

/// Writes NAME.csv (`iteration,best_objective`) and plots/NAME.{svg,png}; returns the
/// inline SVG for the report.
fn write_history(stage: &Staging, name: &str, history: &[f64]) -> CliResult<String> {
    let it: Vec<f64> = (0..history.len()).map(|k| k as f64).collect();
    stage.write(
        &format!("{name}.csv"),
        csv(
            &["iteration".into(), "best_objective".into()],
            &[
                it.iter().map(|v| Some(*v)).collect(),
                history.iter().map(|v| Some(*v)).collect(),
            ],
        ),
    )?;
    let plot = PlotSpec::new("Best objective", "iteration", "objective").with_series(Series::new(
        "best",
        it,
        history.to_vec(),
    ));
    write_plot(stage, name, &plot)
}

/// Loads the training / tuning cases of a spec file (scenarios with their overrides).
fn load_cases(file: &Path, cases: &[CaseSpec]) -> CliResult<Vec<Scenario>> {
    let mut out = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        let path = beside(file, &c.scenario);
        let tree = read_tree(&path).map_err(|e| CliError::new(path.display().to_string(), e))?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let set: Vec<(String, toml::Value)> =
            c.set.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        // Every candidate runs each case in memory: refuse a case too long to hold now,
        // not as a "diverged" candidate later.
        let s = Scenario::from_tree(tree, &base, &format!("case{k}"), &set, 0)
            .and_then(|s| s.recorded_samples().map(|_| s))
            .map_err(|e| CliError::new(format!("{} (case {k})", path.display()), e))?;
        out.push(s);
    }
    Ok(out)
}

/// `tuned.toml`: the first case's scenario as run with the tuned PID as its `[control]`,
/// checked by building it, so that `ridelab run tuned.toml` runs the tuned controller.
fn tuned_scenario(case: &Scenario, p: &PidStart, gains: [f64; 3]) -> ridelab::Result<String> {
    let mut control = toml::map::Map::new();
    control.insert("type".into(), "pid".into());
    control.insert("sample_time".into(), p.sample_time.into());
    control.insert("measured".into(), p.measured.clone().into());
    control.insert("setpoint".into(), p.setpoint.into());
    control.insert("kp".into(), gains[0].into());
    control.insert("ki".into(), gains[1].into());
    control.insert("kd".into(), gains[2].into());
    if let Some(n) = p.derivative_filter {
        control.insert("derivative_filter".into(), n.into());
    }
    control.insert("max_force".into(), p.max_force.into());
    control.insert("anti_windup".into(), true.into());
    let mut tree = case.tree.clone();
    ridelab::scenario::apply_override(&mut tree, "control", toml::Value::Table(control))?;
    Scenario::from_tree(tree.clone(), &case.base_dir, &case.name, &[], 0)?;
    let text =
        toml::to_string(&tree).map_err(|e| ridelab::Error::invalid("control", e.to_string()))?;
    Ok(format!(
        "# The first case's scenario with the PID tuned by `ridelab tune pid` (pid.json).\n# Run: ridelab run tuned.toml --out DIR (relative file names resolve from this file's folder).\n{text}"
    ))
}

/// rms(channel), rms(actuator force) and rms(tyre force)/static load of one run of `s`
/// under controller `c`; None if the run fails (diverges).
fn case_metrics(
    s: &Scenario,
    c: &mut dyn ridelab::control::Controller,
    channel: &str,
) -> Option<(f64, f64, f64)> {
    let rec = Runner::run(&s.model, c, &s.settings).ok()?;
    let y = rec.channel(channel)?;
    let col = |suffix: &str| {
        rec.channels
            .iter()
            .position(|c| c.name.ends_with(suffix))
            .map(|j| rec.data[j].clone())
    };
    let fz = col(".actuator_force")?;
    let ft = col(".tire_force")?;
    let w = s.model.static_tire_loads().first().copied().unwrap_or(1.0);
    Some((
        ridelab::metrics::summary::rms(y),
        ridelab::metrics::summary::rms(&fz),
        ridelab::metrics::summary::rms(&ft) / w,
    ))
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TuneSpec {
    schema_version: i64,
    #[serde(default)]
    name: Option<String>,
    case: Vec<CaseSpec>,
    /// The PID's fixed settings; kp, ki, kd are the starting point of the search.
    pid: PidStart,
    tuning: TuneSettings,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PidStart {
    sample_time: f64,
    measured: String,
    #[serde(default)]
    setpoint: f64,
    kp: f64,
    ki: f64,
    kd: f64,
    #[serde(default)]
    derivative_filter: Option<f64>,
    max_force: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TuneSettings {
    /// Nelder–Mead iterations (in log-gain space).
    iterations: usize,
    objective_channel: String,
    #[serde(default)]
    force_weight: f64,
    #[serde(default)]
    tyre_weight: f64,
}

/// `ridelab tune pid TUNE.toml --out DIR`: PID gains by Nelder–Mead on simulation, in
/// log space (gains stay positive, decades weigh alike), minimising the mean over cases
/// of rms(objective)/passive + force_weight·rms(force)/max_force + tyre_weight·rms(tyre)/W.
pub fn pid(file: &Path, out: &OutDir) -> CliResult<()> {
    let f = file.display().to_string();
    let err = |p: &str, m: String| CliError::new(&f, ridelab::Error::invalid(p, m));
    let spec: TuneSpec = load(file)?;
    if spec.schema_version != 1 {
        return Err(err("schema_version", "unsupported; allowed: 1".into()));
    }
    let p = &spec.pid;
    for (k, v) in [
        ("pid.kp", p.kp),
        ("pid.ki", p.ki),
        ("pid.kd", p.kd),
        ("pid.max_force", p.max_force),
        ("pid.sample_time", p.sample_time),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(err(
                k,
                format!("must be a finite number > 0 (the search is in log space), got {v}"),
            ));
        }
    }
    if spec.case.is_empty() || spec.tuning.iterations == 0 {
        return Err(err(
            "case",
            "needs at least one [[case]] and tuning.iterations >= 1".into(),
        ));
    }
    if let Some(n) = p.derivative_filter {
        ridelab::error::require_positive("pid.derivative_filter", n)
            .map_err(|e| CliError::new(&f, e))?;
    }
    objective_weights(
        &f,
        "tuning",
        spec.tuning.force_weight,
        spec.tuning.tyre_weight,
    )?;
    if spec.tuning.iterations > MAX_ITERATIONS {
        return Err(err(
            "tuning.iterations",
            format!(
                "{}; allowed: at most {MAX_ITERATIONS}",
                spec.tuning.iterations
            ),
        ));
    }
    let cases = load_cases(file, &spec.case)?;
    let n_filter = p.derivative_filter.unwrap_or(f64::INFINITY);
    let pid_of = |g: &[f64]| {
        ridelab::control::Pid::new(
            p.sample_time,
            g[0].exp(),
            g[1].exp(),
            g[2].exp(),
            n_filter,
            p.max_force,
            p.setpoint,
            p.measured.clone(),
            true,
        )
    };
    let t = &spec.tuning;
    let ch = t.objective_channel.clone();
    let refs: Vec<f64> = cases
        .iter()
        .map(|s| {
            case_metrics(s, &mut ridelab::control::Passive, &ch)
                .map(|m| m.0)
                .ok_or_else(|| err("case", "a passive reference run failed".into()))
        })
        .collect::<CliResult<_>>()?;
    let objective = |g: &[f64]| -> f64 {
        let vals: Vec<f64> = cases
            .par_iter()
            .zip(&refs)
            .map(|(s, r)| {
                let mut c = pid_of(g);
                match case_metrics(s, &mut c, &ch) {
                    Some((y, u, tyre)) if y.is_finite() => {
                        y / r + t.force_weight * u / p.max_force + t.tyre_weight * tyre
                    }
                    _ => 1e6,
                }
            })
            .collect();
        vals.iter().sum::<f64>() / vals.len() as f64
    };
    // Nelder–Mead (reflection 1, expansion 2, contraction 0.5, shrink 0.5).
    let x0 = [p.kp.ln(), p.ki.ln(), p.kd.ln()];
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::new();
    simplex.push((x0.to_vec(), objective(&x0)));
    for i in 0..3 {
        let mut x = x0.to_vec();
        x[i] += 0.5;
        let fx = objective(&x);
        simplex.push((x, fx));
    }
    let mut history = vec![simplex[0].1];
    let pb = ProgressBar::new(t.iterations as u64);
    for _ in 0..t.iterations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let c: Vec<f64> = (0..3)
            .map(|k| simplex[..3].iter().map(|v| v.0[k]).sum::<f64>() / 3.0)
            .collect();
        let worst = simplex[3].clone();
        let lerp =
            |a: f64| -> Vec<f64> { (0..3).map(|k| c[k] + a * (worst.0[k] - c[k])).collect() };
        let xr = lerp(-1.0);
        let fr = objective(&xr);
        if fr < simplex[0].1 {
            let xe = lerp(-2.0);
            let fe = objective(&xe);
            simplex[3] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[2].1 {
            simplex[3] = (xr, fr);
        } else {
            let xc = lerp(0.5);
            let fc = objective(&xc);
            if fc < worst.1 {
                simplex[3] = (xc, fc);
            } else {
                let best = simplex[0].0.clone();
                for v in simplex.iter_mut().skip(1) {
                    v.0 = (0..3).map(|k| best[k] + 0.5 * (v.0[k] - best[k])).collect();
                    v.1 = objective(&v.0);
                }
            }
        }
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        history.push(simplex[0].1);
        pb.inc(1);
    }
    pb.finish_and_clear();
    let best = &simplex[0];
    let gains = [best.0[0].exp(), best.0[1].exp(), best.0[2].exp()];
    let stage = Staging::new(out)?;
    let doc = serde_json::json!({
        "kp": gains[0], "ki": gains[1], "kd": gains[2],
        "start": {"kp": p.kp, "ki": p.ki, "kd": p.kd},
        "objective_start": history[0], "objective": best.1,
    });
    stage.write("pid.json", json(&doc))?;
    let tuned = tuned_scenario(&cases[0], p, gains).map_err(|e| CliError::new(&f, e))?;
    stage.write("tuned.toml", &tuned)?;
    let svg = write_history(&stage, "tuning", &history)?;
    let blocks = vec![
        Block::Paragraph(format!(
            "Nelder–Mead in log-gain space, {} iterations over {} cases; objective = mean of rms({ch}) / passive + {} rms(force) / max_force + {} rms(tyre force) / static load.",
            t.iterations, cases.len(), t.force_weight, t.tyre_weight
        )),
        Block::KeyValues(vec![
            ("start".into(), format!("kp {} ki {} kd {} (objective {:.6})", p.kp, p.ki, p.kd, history[0])),
            ("tuned".into(), format!("kp {:.6e} ki {:.6e} kd {:.6e} (objective {:.6})", gains[0], gains[1], gains[2], best.1)),
        ]),
        Block::Svg(svg),
        Block::Heading("tuned.toml: the first case with the tuned PID (ridelab run tuned.toml)".into()),
        Block::Pre(tuned),
    ];
    stage.write(
        "report.html",
        render_html(
            &format!(
                "ridelab tune pid: {}",
                spec.name.clone().unwrap_or_default()
            ),
            &blocks,
        ),
    )?;
    let dir = stage.commit()?;
    eprintln!(
        "objective {:.6} -> {:.6}: kp {:.6e}, ki {:.6e}, kd {:.6e}",
        history[0], best.1, gains[0], gains[1], gains[2]
    );
    eprintln!("wrote {}", dir.display());
    Ok(())
}

/// Standard normal from two 53-bit uniforms (Box–Muller).
fn normal(r: &mut ChaCha8Rng) -> f64 {
    let u = |r: &mut ChaCha8Rng| ((r.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let (a, b) = (u(r), u(r));
    (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
}

/// The objective's weights: finite and ≥ 0 (NaN used to train for 10 s and then fail in
/// a plot, naming no key).
fn objective_weights(f: &str, table: &str, force: f64, tyre: f64) -> CliResult<()> {
    for (k, v) in [("force_weight", force), ("tyre_weight", tyre)] {
        ridelab::error::require_non_negative(&format!("{table}.{k}"), v)
            .map_err(|e| CliError::new(f, e))?;
    }
    Ok(())
}

/// Limits of `train nn` (docs/scenarios.md): sizes beyond them cannot finish in any
/// reasonable time or memory, so they are refused up front with the key.
pub const MAX_ITERATIONS: usize = 100_000;
pub const MAX_POPULATION: usize = 10_000;
pub const MAX_HIDDEN_UNITS: usize = 1024;
pub const MAX_HIDDEN_LAYERS: usize = 8;

pub fn nn(file: &Path, out: &OutDir) -> CliResult<()> {
    let f = file.display().to_string();
    let err = |p: &str, m: String| CliError::new(&f, ridelab::Error::invalid(p, m));
    let spec: TrainSpec = load(file)?;
    if spec.schema_version != 1 {
        return Err(err("schema_version", "unsupported; allowed: 1".into()));
    }
    let t = &spec.training;
    if t.iterations == 0
        || t.population == 0
        || [t.sigma, t.learning_rate, t.max_force]
            .iter()
            .any(|v| !v.is_finite() || *v <= 0.0)
    {
        return Err(err(
            "training",
            "iterations, population, sigma, learning_rate and max_force must be > 0".into(),
        ));
    }
    objective_weights(&f, "training", t.force_weight, t.tyre_weight)?;
    // Sizes a run can finish: every iteration simulates 2 × population × cases runs.
    if t.iterations > MAX_ITERATIONS || t.population > MAX_POPULATION {
        return Err(err(
            "training",
            format!(
                "iterations {} and population {}: allowed at most {MAX_ITERATIONS} iterations and {MAX_POPULATION} antithetic pairs",
                t.iterations, t.population
            ),
        ));
    }
    for (k, &h) in spec.network.hidden.iter().enumerate() {
        if !(1..=MAX_HIDDEN_UNITS).contains(&h) {
            return Err(err(
                &format!("network.hidden[{k}]"),
                format!("a layer of {h} units; allowed: 1 to {MAX_HIDDEN_UNITS}"),
            ));
        }
    }
    if spec.network.hidden.len() > MAX_HIDDEN_LAYERS {
        return Err(err(
            "network.hidden",
            format!(
                "{} hidden layers; allowed: at most {MAX_HIDDEN_LAYERS}",
                spec.network.hidden.len()
            ),
        ));
    }
    if spec.case.is_empty() {
        return Err(err("case", "needs at least one [[case]]".into()));
    }
    // The scenarios, built once; their own controller is replaced by the network.
    let cases = load_cases(file, &spec.case)?;
    // Network shape and its parameters.
    let n_in = spec.network.inputs.len();
    let mut sizes = vec![n_in];
    sizes.extend(&spec.network.hidden);
    sizes.push(1);
    let mut rng = ChaCha8Rng::seed_from_u64(t.seed);
    let mut layers = Vec::new();
    for w in sizes.windows(2) {
        let last = layers.len() + 2 == sizes.len();
        layers.push(Layer {
            weights: (0..w[1])
                .map(|_| {
                    (0..w[0])
                        .map(|_| 0.1 * normal(&mut rng) / (w[0] as f64).sqrt())
                        .collect()
                })
                .collect(),
            bias: vec![0.0; w[1]],
            activation: if last { "linear".into() } else { "tanh".into() },
        });
    }
    let mut net = MlpSpec {
        inputs: spec.network.inputs.clone(),
        layers,
        output_scale: spec.network.output_scale,
        // No force at rest, whatever the biases (the 738 N of the first trained network).
        centred: true,
    };
    if let Some(g) = &spec.network.init_linear {
        if g.len() != n_in || spec.network.hidden.is_empty() {
            return Err(err(
                "network.init_linear",
                format!("needs {n_in} gains and at least one hidden layer"),
            ));
        }
        // Hidden unit 0 carries ε·(gains in network units); the output weight 1/ε undoes ε.
        let eps = 0.05;
        for (j, gj) in g.iter().enumerate() {
            net.layers[0].weights[0][j] = eps * gj * net.inputs[j].scale / net.output_scale;
        }
        let nl = net.layers.len();
        for row in net.layers[nl - 1].weights.iter_mut() {
            row[0] = 1.0 / eps;
        }
    }
    net.validate("network").map_err(|e| CliError::new(&f, e))?;
    let ch = t.objective_channel.clone();
    // Passive reference for each case (network output 0).
    let run = |s: &Scenario, p: &MlpSpec| -> Option<(f64, f64, f64)> {
        let mut c = NnController::new(0.001, p.clone(), t.max_force);
        case_metrics(s, &mut c, &ch)
    };
    let mut zero = net.clone();
    zero.set_parameters(&vec![0.0; net.parameters().len()]);
    let refs: Vec<f64> = cases
        .iter()
        .map(|s| {
            run(s, &zero)
                .map(|r| r.0)
                .ok_or_else(|| err("case", "a passive reference run failed".into()))
        })
        .collect::<CliResult<_>>()?;
    let objective = |p: &MlpSpec| -> f64 {
        let vals: Vec<f64> = cases
            .iter()
            .zip(&refs)
            .map(|(s, r)| match run(s, p) {
                Some((y, u, tyre)) if y.is_finite() => {
                    y / r + t.force_weight * u / net.output_scale + t.tyre_weight * tyre
                }
                _ => 1e6,
            })
            .collect();
        vals.iter().sum::<f64>() / vals.len() as f64
    };
    let mut theta = net.parameters();
    let np = theta.len();
    let mut best = (objective(&net), theta.clone());
    let mut history = vec![best.0];
    let pb = ProgressBar::new(t.iterations as u64);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} iterations, best {msg}") {
        pb.set_style(style);
    }
    // Adam on the ES gradient estimate (Salimans et al. 2017, antithetic pairs,
    // centred ranks).
    let (mut m1, mut m2) = (vec![0.0; np], vec![0.0; np]);
    for it in 0..t.iterations {
        let eps: Vec<Vec<f64>> = (0..t.population)
            .map(|_| (0..np).map(|_| normal(&mut rng)).collect())
            .collect();
        let scores: Vec<(f64, f64)> = eps
            .par_iter()
            .map(|e| {
                let mut a = net.clone();
                let mut b = net.clone();
                a.set_parameters(
                    &theta
                        .iter()
                        .zip(e)
                        .map(|(x, d)| x + t.sigma * d)
                        .collect::<Vec<_>>(),
                );
                b.set_parameters(
                    &theta
                        .iter()
                        .zip(e)
                        .map(|(x, d)| x - t.sigma * d)
                        .collect::<Vec<_>>(),
                );
                (objective(&a), objective(&b))
            })
            .collect();
        let mut all: Vec<(f64, usize)> =
            scores.iter().flat_map(|(a, b)| [*a, *b]).zip(0..).collect();
        all.sort_by(|x, y| x.0.total_cmp(&y.0));
        let n = all.len();
        let mut rank = vec![0.0; n];
        for (r, (_, idx)) in all.iter().enumerate() {
            rank[*idx] = r as f64 / (n - 1).max(1) as f64 - 0.5;
        }
        let mut g = vec![0.0; np];
        for (i, e) in eps.iter().enumerate() {
            let w = rank[2 * i] - rank[2 * i + 1];
            for (gk, ek) in g.iter_mut().zip(e) {
                *gk += w * ek / (t.population as f64 * t.sigma);
            }
        }
        for k in 0..np {
            m1[k] = 0.9 * m1[k] + 0.1 * g[k];
            m2[k] = 0.999 * m2[k] + 0.001 * g[k] * g[k];
            let (mh, vh) = (
                m1[k] / (1.0 - 0.9f64.powi(it as i32 + 1)),
                m2[k] / (1.0 - 0.999f64.powi(it as i32 + 1)),
            );
            theta[k] -= t.learning_rate * mh / (vh.sqrt() + 1e-8);
        }
        let mut cur = net.clone();
        cur.set_parameters(&theta);
        let j = objective(&cur);
        if j < best.0 {
            best = (j, theta.clone());
        }
        history.push(best.0);
        pb.set_message(format!("{:.5}", best.0));
        pb.inc(1);
    }
    pb.finish_and_clear();
    net.set_parameters(&best.1);
    let stage = Staging::new(out)?;
    let doc = serde_json::to_value(&net).map_err(|e| err("network", e.to_string()))?;
    stage.write("weights.json", json(&doc))?;
    let svg = write_history(&stage, "training", &history)?;
    let blocks = vec![
        Block::Paragraph(format!(
            "Evolution strategy: {} iterations x {} antithetic pairs, sigma {}, Adam step {}, seed {}; objective = mean over {} cases of rms({}) / passive + {} rms(force) / output_scale + {} rms(tyre force) / static load.",
            t.iterations, t.population, t.sigma, t.learning_rate, t.seed, cases.len(), ch, t.force_weight, t.tyre_weight
        )),
        Block::KeyValues(vec![
            ("initial objective".into(), format!("{:.6}", history[0])),
            ("final objective".into(), format!("{:.6}", best.0)),
            ("parameters".into(), np.to_string()),
        ]),
        Block::Svg(svg),
    ];
    stage.write(
        "report.html",
        render_html(
            &format!(
                "ridelab train nn: {}",
                spec.name.clone().unwrap_or_default()
            ),
            &blocks,
        ),
    )?;
    let dir = stage.commit()?;
    eprintln!(
        "objective {:.6} -> {:.6} ({} parameters)",
        history[0], best.0, np
    );
    eprintln!("wrote {}", dir.display());
    Ok(())
}
