//! Streamed runs (issue 11, part 1): the online metrics equal the metrics of the whole
//! recording on every shipped scenario, bit for bit, and the time-series writers hold
//! exactly the selected, decimated samples.

mod common;

use ridelab::metrics::summary::summarize;
use ridelab::metrics::OnlineMetrics;
use ridelab::scenario::Scenario;
use ridelab::sim::timeseries::TimeseriesCsv;
use ridelab::sim::{Fanout, OutputSelection, Plant, SampleSink};

/// Records the samples in memory (the recording `summarize` reads).
#[derive(Default)]
struct Keep {
    t: Vec<f64>,
    rows: Vec<Vec<f64>>,
}

impl SampleSink for Keep {
    fn sample(&mut self, t: f64, y: &[f64]) -> ridelab::Result<()> {
        self.t.push(t);
        self.rows.push(y.to_vec());
        Ok(())
    }
}

/// The metrics of docs/outputs.md computed the old way, one pass per statistic over each
/// whole column with the `summary` and `iso2631` functions: the reference the streamed
/// sums must equal bit for bit.
fn whole_record_metrics(
    rec: &ridelab::sim::Recording,
    loads: &[(String, f64)],
) -> std::collections::BTreeMap<String, f64> {
    use ridelab::metrics::iso2631::{trapezoid_rms, vdv, Weighting, WeightingFilter};
    use ridelab::metrics::summary::{peak, rms, WEIGHTED_CHANNELS};
    let dt = rec.t[1] - rec.t[0];
    let wk = WeightingFilter::new(Weighting::Wk, dt).expect("Wk");
    let mut m = std::collections::BTreeMap::new();
    for (ch, x) in rec.channels.iter().zip(&rec.data) {
        let (r, p) = (rms(x), peak(x));
        m.insert(format!("{}.rms", ch.name), r);
        m.insert(format!("{}.peak", ch.name), p);
        if r > 0.0 {
            m.insert(format!("{}.crest", ch.name), p / r);
        }
        if ch.name.ends_with(".actuator_power") {
            let e: f64 = x.windows(2).map(|w| 0.5 * (w[0] + w[1]) * dt).sum();
            m.insert(format!("{}.energy", ch.name), e);
            m.insert(format!("{}.mean", ch.name), e / rec.duration);
        }
        if WEIGHTED_CHANNELS.contains(&ch.name.as_str()) || ch.name.ends_with(".body_acc") {
            let w = wk.apply(x).expect("weighted");
            m.insert(format!("{}.wk_rms", ch.name), trapezoid_rms(&w));
            m.insert(format!("{}.vdv", ch.name), vdv(&w, dt));
        }
    }
    for (id, w) in loads {
        if let Some(f) = rec.channel(&format!("{id}.tire_force")) {
            m.insert(format!("{id}.tire_force.rel_rms"), rms(f) / w);
            let off = f.iter().filter(|v| *w + **v <= 0.0).count();
            m.insert(
                format!("{id}.lift_off_fraction"),
                off as f64 / f.len() as f64,
            );
        }
    }
    if loads.len() > 1 {
        let prefix = format!("{}.", loads[0].0);
        let rests: Vec<String> = m
            .keys()
            .filter_map(|k| k.strip_prefix(&prefix).map(str::to_string))
            .collect();
        for rest in rests {
            let vals: Vec<f64> = loads
                .iter()
                .filter_map(|(id, _)| m.get(&format!("{id}.{rest}")).copied())
                .collect();
            if vals.len() == loads.len() {
                m.insert(
                    format!("corner_mean.{rest}"),
                    vals.iter().sum::<f64>() / vals.len() as f64,
                );
            }
        }
    }
    m
}

/// One simulation per shipped scenario (the first 0.6 s), its samples fed both to the
/// online sums and to a recording: the streamed metrics must be the same bits as the
/// whole-record formulas (above) and as `summarize`. Files that are not single scenarios
/// (compare, sweep, batch, study files) do not build as one and are skipped; at least 20
/// scenarios must be checked.
#[test]
fn online_metrics_are_the_recordings_metrics_on_every_shipped_scenario() {
    let mut files = Vec::new();
    common::tomls(&common::repo_root().join("studies"), &mut files);
    let set = [("simulation.duration".to_string(), toml::Value::Float(0.6))];
    let mut checked = Vec::new();
    for f in &files {
        let Ok(s) = Scenario::from_file(f, &set) else {
            continue;
        };
        let loads = ridelab::study::static_loads(&s);
        let channels = s.model.channels().to_vec();
        let dt = 1.0 / s.settings.output_rate;
        let mut online =
            OnlineMetrics::new(&channels, &loads, dt, s.settings.duration).expect("sums");
        let mut keep = Keep::default();
        s.run_into(&mut Fanout(vec![&mut online, &mut keep]))
            .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let rec = ridelab::sim::Recording {
            data: (0..channels.len())
                .map(|j| keep.rows.iter().map(|r| r[j]).collect())
                .collect(),
            channels,
            t: keep.t,
            stats: Default::default(),
            duration: s.settings.duration,
        };
        let reference = whole_record_metrics(&rec, &loads);
        let streamed = online.finish().expect("metrics");
        assert_eq!(
            reference.keys().collect::<Vec<_>>(),
            streamed.names().collect::<Vec<_>>(),
            "{}",
            f.display()
        );
        for (name, value) in &reference {
            let v = streamed.get(name).expect("same names");
            assert_eq!(
                v.to_bits(),
                value.to_bits(),
                "{}: {name} streamed {v:e}, whole record {value:e}",
                f.display()
            );
        }
        assert_eq!(summarize(&rec, &loads).expect("metrics"), streamed);
        checked.push(f.display().to_string());
    }
    assert!(
        checked.len() >= 20,
        "only {} scenarios: {checked:?}",
        checked.len()
    );
}

/// The in-memory run and the streamed run are the same simulation: the CSV writer's rows
/// are the recording's samples at the kept indices, in the selected columns.
#[test]
fn the_csv_writer_holds_the_selected_decimated_samples_of_the_recording() {
    let f = common::repo_root().join("studies/model-comparison/quarter-bump-hole.toml");
    let s = Scenario::from_file(&f, &[]).expect("scenario");
    let rec = s.run().expect("recording");
    let patterns = vec!["*.tire_force".to_string(), "body.heave*".to_string()];
    let sel = OutputSelection::new(s.model.channels(), Some(&patterns), Some(7)).expect("sel");
    let mut csv = TimeseriesCsv::new(Vec::new(), s.model.channels(), &sel, "t.csv").expect("csv");
    s.run_into(&mut csv).expect("run");
    let text = String::from_utf8(csv.finish().expect("bytes")).expect("utf8");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let names: Vec<&str> = sel
        .columns
        .iter()
        .map(|&j| rec.channels[j].name.as_str())
        .collect();
    assert_eq!(header[0], "t");
    assert_eq!(&header[1..], names.as_slice());
    assert!(names.contains(&"wheel.tire_force") && names.contains(&"body.heave_acc"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), rec.t.len().div_ceil(7));
    for (i, row) in rows.iter().enumerate() {
        let k = 7 * i;
        let v: Vec<f64> = row.split(',').map(|x| x.parse().expect("number")).collect();
        assert_eq!(v[0], rec.t[k]);
        for (c, &j) in sel.columns.iter().enumerate() {
            assert_eq!(v[c + 1], rec.data[j][k], "row {i} column {}", names[c]);
        }
    }
}

/// Keeps the channels it says it reads ([`SampleSink::reads`]), and nothing else.
struct KeepSome {
    cols: Vec<usize>,
    rows: Vec<Vec<f64>>,
}

impl SampleSink for KeepSome {
    fn sample(&mut self, _t: f64, y: &[f64]) -> ridelab::Result<()> {
        self.rows.push(self.cols.iter().map(|&k| y[k]).collect());
        Ok(())
    }
    fn reads(&self) -> Option<Vec<usize>> {
        Some(self.cols.clone())
    }
}

/// On every shipped scenario: the channels a model says equal a state
/// (`Plant::channel_state`) are, at every output sample, the bits the full evaluation
/// gives them; a run whose sinks read only those copies them and evaluates the model at
/// no output sample (the same steps, one right-hand side fewer per sample). Every body
/// coordinate's displacement and velocity is among them.
#[test]
fn a_states_only_run_copies_the_states_and_evaluates_nothing_per_sample() {
    let mut files = Vec::new();
    common::tomls(&common::repo_root().join("studies"), &mut files);
    let set = [("simulation.duration".to_string(), toml::Value::Float(0.6))];
    let mut checked = 0;
    for f in &files {
        let Ok(s) = Scenario::from_file(f, &set) else {
            continue;
        };
        let name = f.display();
        let n_ch = s.model.channels().len();
        let cols: Vec<usize> = (0..n_ch)
            .filter(|&k| s.model.channel_state(k).is_some())
            .collect();
        let pos = |c: &str| s.model.channels().iter().position(|x| x.name == c);
        if pos("body.heave").is_some() {
            for c in ["body.heave", "body.heave_vel"] {
                assert!(
                    pos(c).is_some_and(|k| cols.contains(&k)),
                    "{name}: {c} is a state channel"
                );
            }
        }
        let mut all = Keep::default();
        let (st_all, _) = s.run_into(&mut all).expect("run");
        let mut some = KeepSome {
            cols: cols.clone(),
            rows: Vec::new(),
        };
        let (st_some, _) = s.run_into(&mut some).expect("run");
        assert_eq!(some.rows.len(), all.rows.len(), "{name}");
        for (a, b) in all.rows.iter().zip(&some.rows) {
            for (&k, v) in cols.iter().zip(b) {
                assert_eq!(a[k].to_bits(), v.to_bits(), "{name}: channel {k}");
            }
        }
        assert_eq!(st_all.steps, st_some.steps, "{name}");
        assert_eq!(
            st_all.rhs_evals - st_some.rhs_evals,
            all.rows.len() as u64,
            "{name}"
        );
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} scenarios");
}

/// `output.metrics = "selected"`: metrics of the selected channels only, each the same
/// bits as in the run with every channel, from the streamed and the in-memory path; a
/// selection of states evaluates the model at no output sample.
#[test]
fn selected_metrics_are_those_of_the_full_run_for_the_selected_channels() {
    let file = common::repo_root().join("studies/model-comparison/full-random.toml");
    let set = |extra: &str| {
        let mut v = vec![("simulation.duration".to_string(), toml::Value::Float(2.0))];
        if !extra.is_empty() {
            let t: toml::Table = toml::from_str(&format!("output = {extra}")).expect("toml");
            v.push(("output".to_string(), t["output"].clone()));
        }
        v
    };
    let full = Scenario::from_file(&file, &set("")).expect("scenario");
    let r_full = ridelab::study::execute_into(&full, &mut Keep::default()).expect("run");
    for (sel, states_only) in [
        (
            r#"{ channels = ["body.heave", "body.heave_acc", "fl.tire_force"], metrics = "selected" }"#,
            false,
        ),
        (
            r#"{ channels = ["body.*", "*.wheel", "*.wheel_vel"], metrics = "selected" }"#,
            false,
        ),
        (
            r#"{ channels = ["body.heave", "body.pitch", "body.roll", "body.*_vel", "*.wheel", "*.wheel_vel"], metrics = "selected" }"#,
            true,
        ),
    ] {
        let s = Scenario::from_file(&file, &set(sel)).expect("scenario");
        let cols = s.metric_channels().expect("selected").to_vec();
        assert_eq!(cols, s.output.columns);
        let mut nothing = KeepSome {
            cols: Vec::new(),
            rows: Vec::new(),
        };
        let r = ridelab::study::execute_into(&s, &mut nothing).expect("run");
        let names: Vec<String> = s.model.channels().iter().map(|c| c.name.clone()).collect();
        // A channel's own metrics, and a corner's lift-off fraction with its tyre force;
        // the corner means where every corner is selected (compared below).
        let covered = |metric: &str| {
            cols.iter().any(|&k| {
                let c = &names[k];
                metric.starts_with(&format!("{c}."))
                    || c.strip_suffix(".tire_force")
                        .is_some_and(|id| metric == format!("{id}.lift_off_fraction"))
            })
        };
        let own = |m: &&str| !m.starts_with("corner_mean.");
        let expected: Vec<&str> = r_full
            .metrics
            .names()
            .map(String::as_str)
            .filter(|m| covered(m))
            .collect();
        assert_eq!(
            r.metrics
                .names()
                .map(String::as_str)
                .filter(own)
                .collect::<Vec<_>>(),
            expected,
            "{sel}"
        );
        assert!(!expected.is_empty());
        let means = r.metrics.names().map(String::as_str).filter(|m| !own(m));
        for m in expected.iter().copied().chain(means) {
            assert_eq!(
                r.metrics.get(m).map(f64::to_bits),
                r_full.metrics.get(m).map(f64::to_bits),
                "{sel}: {m}"
            );
        }
        let in_memory = ridelab::study::execute(&s).expect("run");
        assert_eq!(in_memory.metrics, r.metrics, "{sel}");
        // One evaluation fewer per output sample exactly when only states are read.
        let samples = 2001;
        let fewer = r_full.stats.rhs_evals - r.stats.rhs_evals;
        assert_eq!(fewer, if states_only { samples } else { 0 }, "{sel}");
    }
}
