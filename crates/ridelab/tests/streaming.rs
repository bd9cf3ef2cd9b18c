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
