//! `ridelab train nn TRAIN.toml --out DIR`: direct policy search of an MLP controller by
//! an evolution strategy on simulation.

use crate::error::{CliError, CliResult};
use crate::figures::write_plot;
use crate::output::{csv, json, Staging};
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

/// Standard normal from two 53-bit uniforms (Box–Muller).
fn normal(r: &mut ChaCha8Rng) -> f64 {
    let u = |r: &mut ChaCha8Rng| ((r.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let (a, b) = (u(r), u(r));
    (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
}

pub fn nn(file: &Path, out: &Path, force: bool) -> CliResult<()> {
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
    if spec.case.is_empty() {
        return Err(err("case", "needs at least one [[case]]".into()));
    }
    // The scenarios, built once; their own controller is replaced by the network.
    let mut cases = Vec::new();
    for (k, c) in spec.case.iter().enumerate() {
        let path = beside(file, &c.scenario);
        let tree = read_tree(&path).map_err(|e| CliError::new(path.display().to_string(), e))?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let set: Vec<(String, toml::Value)> =
            c.set.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        let s = Scenario::from_tree(tree, &base, &format!("case{k}"), &set, 0)
            .map_err(|e| CliError::new(format!("{} (case {k})", path.display()), e))?;
        cases.push(s);
    }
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
        let rec = Runner::run(&s.model, &mut c, &s.settings).ok()?;
        let y = rec.channel(&ch)?;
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
    let stage = Staging::new(out, force)?;
    let doc = serde_json::to_value(&net).map_err(|e| err("network", e.to_string()))?;
    stage.write("weights.json", json(&doc))?;
    stage.write(
        "training.csv",
        csv(
            &["iteration".into(), "best_objective".into()],
            &[
                (0..history.len()).map(|k| Some(k as f64)).collect(),
                history.iter().map(|v| Some(*v)).collect(),
            ],
        ),
    )?;
    let plot = PlotSpec::new("Best objective", "iteration", "objective").with_series(Series::new(
        "best",
        (0..history.len()).map(|k| k as f64).collect(),
        history.clone(),
    ));
    let svg = write_plot(&stage, "training", &plot)?;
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
