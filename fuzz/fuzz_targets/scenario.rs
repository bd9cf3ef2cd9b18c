//! Arbitrary scenario text and `--set` strings through the path of `ridelab run`:
//! TOML parse, damper and vehicle presets, overrides, schema and range validation, the
//! model, road and controller built (`Scenario::from_tree`); then, for what is accepted,
//! a short run (the duration cut to 50 ms, so that an accepted long run does not look
//! like a hang) whose every output sample and metric must be finite.
//!
//! Input layout (a seed is a shipped study as written): an optional first line
//! `#%dir <dir>` (a TOML comment) names the directory, relative to the repository root,
//! that relative file names (CSV roads, FIS files) resolve against; the scenario text;
//! then, after a line `#%set`, one `PATH=VALUE` per line, as `--set` would pass them.
//! Anything may be refused, as a typed error; nothing may panic, abort or write a
//! non-finite number.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ridelab::scenario::Scenario;
use ridelab::sim::SampleSink;
use std::path::Path;

/// Fails on the first non-finite output sample.
struct Finite;

impl SampleSink for Finite {
    fn sample(&mut self, t: f64, y: &[f64]) -> ridelab::Result<()> {
        assert!(t.is_finite(), "non-finite time {t}");
        if let Some(k) = y.iter().position(|v| !v.is_finite()) {
            panic!("non-finite output {} in channel {k} at t = {t}", y[k]);
        }
        Ok(())
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let (dir, text) = match text.strip_prefix("#%dir ") {
        Some(rest) => {
            let (d, t) = rest.split_once('\n').unwrap_or((rest, ""));
            (root.join(d.trim()), t)
        }
        None => (root.clone(), text),
    };
    let (toml_text, sets) = match text.split_once("\n#%set\n") {
        Some((t, s)) => (t, s.lines().map(str::to_string).collect::<Vec<_>>()),
        None => (text, Vec::new()),
    };
    let Ok(overrides) = ridelab::scenario::set::parse_sets(&sets) else {
        return;
    };
    let Ok(tree) = ridelab::scenario::parse_text(toml_text) else {
        return;
    };
    let Ok(mut s) = Scenario::from_tree(tree, &dir, "fuzz", &overrides, 0) else {
        return;
    };
    if ridelab::sim::runner::output_samples(&s.settings).is_err() {
        return;
    }
    s.settings.duration = s.settings.duration.min(0.05);
    if let Ok(r) = ridelab::study::execute_into(&s, &mut Finite) {
        for (name, v) in r.metrics.values() {
            assert!(v.is_finite(), "metric {name} = {v}");
        }
    }
});
