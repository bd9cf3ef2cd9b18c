//! End-to-end tests through the `ridelab` binary against the output contract
//! (docs/outputs.md): files, names, determinism, refusal, atomicity,
//! linear modes and frequency responses against closed-form results, studies.
#![allow(clippy::unwrap_used)]

use serde_json::Value as Json;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BUMP_HOLE: &str = "studies/model-comparison/quarter-bump-hole.toml";
const RANDOM: &str = "studies/model-comparison/quarter-random.toml";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs the binary from the repository root.
fn ridelab<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ridelab"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts success and returns stdout.
fn ok(o: &Output, what: &str) -> String {
    assert!(
        o.status.success(),
        "{what} failed ({}):\n{}",
        o.status,
        stderr(o)
    );
    String::from_utf8(o.stdout.clone()).unwrap()
}

/// A scratch directory unique to this process and test, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(test: &str) -> Self {
        let p = std::env::temp_dir().join(format!("ridelab-cli-{}-{test}", std::process::id()));
        if p.exists() {
            std::fs::remove_dir_all(&p).unwrap();
        }
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
    fn join(&self, rel: &str) -> PathBuf {
        self.0.join(rel)
    }
    /// Writes a file into the scratch directory and returns its path.
    fn write(&self, rel: &str, text: &str) -> PathBuf {
        let p = self.join(rel);
        std::fs::write(&p, text).unwrap();
        p
    }
    /// Entries of the scratch directory (names).
    fn entries(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn read_json(p: &Path) -> Json {
    serde_json::from_str(&read(p)).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A CSV with a header: (header, rows of cells).
fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = read(p);
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// Column `name` of a numeric CSV.
fn column(header: &[String], rows: &[Vec<String>], name: &str) -> Vec<f64> {
    let k = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column `{name}` in {header:?}"));
    rows.iter()
        .map(|r| {
            r[k].parse::<f64>()
                .unwrap_or_else(|_| panic!("`{name}`: {:?} is not a number", r[k]))
        })
        .collect()
}

/// A TOML string literal (for absolute paths in study files).
fn toml_str(p: &Path) -> String {
    toml::Value::String(p.display().to_string()).to_string()
}

fn scenario_abs(rel: &str) -> PathBuf {
    root().join(rel).canonicalize().unwrap()
}

/// metrics.json without the timing fields that may differ between runs.
fn metrics_without_timing(p: &Path) -> Json {
    let mut m = read_json(p);
    let run = m["run"].as_object_mut().unwrap();
    assert!(run.remove("wall_time_s").is_some());
    assert!(run.remove("real_time_factor").is_some());
    m
}

fn run_scenario(scenario: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<String> = vec![
        "run".into(),
        scenario.into(),
        "--out".into(),
        out.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    ridelab(&args)
}

// ---- run ------------------------------------------------------------------------------------

/// `output.metrics = "selected"` on the random quarter car: metrics.json says so and holds
/// the metrics of the selected channels only, each equal to the default run's; the plots
/// and the PSDs are of those channels (no road channel selected: no psd.csv); a selection
/// of states costs one right-hand side fewer per output sample. A misspelt scope is
/// refused at its key with the allowed values.
#[test]
fn selected_metrics_cover_the_selected_channels_only() {
    let dir = Scratch::new("run-selected");
    let states = r#"output={channels=["body.heave", "body.heave_vel", "wheel.wheel", "wheel.wheel_vel"], metrics="selected"}"#;
    ok(&run_scenario(RANDOM, &dir.join("all"), &[]), "run");
    ok(
        &run_scenario(RANDOM, &dir.join("sel"), &["--set", states]),
        "run selected",
    );
    let all = read_json(&dir.join("all/metrics.json"));
    let sel = read_json(&dir.join("sel/metrics.json"));
    assert!(all.get("metrics_scope").is_none());
    assert_eq!(sel["metrics_scope"], "selected");
    let names: Vec<&String> = sel["metrics"].as_object().unwrap().keys().collect();
    assert_eq!(
        names.len(),
        4 * 3,
        "rms, peak, crest of 4 channels: {names:?}"
    );
    for (k, v) in sel["metrics"].as_object().unwrap() {
        assert_eq!(v, &all["metrics"][k], "{k}");
    }
    assert!(dir.join("all/psd.csv").exists());
    assert!(!dir.join("sel/psd.csv").exists());
    let report = std::fs::read_to_string(dir.join("sel/report.html")).unwrap();
    assert!(report.contains("Body motion") && !report.contains("Dynamic tyre force"));
    let evals = |m: &Json| m["run"]["rhs_evals"].as_u64().unwrap();
    let samples = read_csv(&dir.join("sel/timeseries.csv")).1.len() as u64;
    assert_eq!(evals(&all) - evals(&sel), samples);

    let bad = run_scenario(
        RANDOM,
        &dir.join("bad"),
        &["--set", r#"output={metrics="some"}"#],
    );
    assert!(!bad.status.success());
    let e = stderr(&bad);
    assert!(
        e.contains("output.metrics") && e.contains("all") && e.contains("selected"),
        "{e}"
    );
    assert!(!dir.join("bad").exists());
}

#[test]
fn run_writes_the_documented_outputs() {
    let dir = Scratch::new("run-outputs");
    let out = dir.join("out");
    ok(&run_scenario(BUMP_HOLE, &out, &[]), "run");

    // timeseries.csv
    let (header, rows) = read_csv(&out.join("timeseries.csv"));
    assert_eq!(header[0], "t");
    for ch in [
        "body.heave",
        "body.heave_acc",
        "wheel.travel",
        "wheel.tire_force",
        "wheel.road",
    ] {
        assert!(header.iter().any(|h| h == ch), "{ch} missing in {header:?}");
    }
    let unique: BTreeSet<&String> = header.iter().collect();
    assert_eq!(unique.len(), header.len(), "duplicate columns");
    // 4 s at 1000 Hz, both ends included.
    assert_eq!(rows.len(), 4001);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len(), "row {i}");
        for (j, cell) in r.iter().enumerate() {
            let v: f64 = cell
                .parse()
                .unwrap_or_else(|_| panic!("row {i} `{}`: {cell:?}", header[j]));
            assert!(v.is_finite(), "row {i} `{}`: {cell}", header[j]);
        }
    }
    let t = column(&header, &rows, "t");
    assert_eq!(t[0], 0.0);
    assert!((t[4000] - 4.0).abs() < 1e-12);
    assert!(t.windows(2).all(|w| w[1] > w[0]));

    // channels.json: the same columns, in the same order, with units.
    let channels = read_json(&out.join("channels.json"));
    let channels = channels.as_array().unwrap();
    let names: Vec<&str> = channels
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, header.iter().map(String::as_str).collect::<Vec<_>>());
    for c in channels {
        assert!(!c["unit"].as_str().unwrap().is_empty(), "{c}: unit missing");
        assert!(c["description"].is_string(), "{c}");
    }
    let unit = |n: &str| {
        channels
            .iter()
            .find(|c| c["name"] == n)
            .unwrap()
            .get("unit")
            .unwrap()
            .as_str()
            .unwrap()
            .to_string()
    };
    assert_eq!(unit("t"), "s");
    assert_eq!(unit("body.heave"), "m");
    assert_eq!(unit("wheel.travel"), "m");
    assert_eq!(unit("wheel.tire_force"), "N");

    // metrics.json
    let m = read_json(&out.join("metrics.json"));
    let keys: BTreeSet<&str> = m.as_object().unwrap().keys().map(String::as_str).collect();
    for k in ["ridelab_version", "scenario", "seed", "metrics", "run"] {
        assert!(keys.contains(k), "metrics.json lacks `{k}`");
    }
    assert_eq!(m["ridelab_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(m["scenario"], "quarter-bump-hole");
    assert!(
        m["seed"].is_null(),
        "deterministic road: seed {}",
        m["seed"]
    );
    let metrics = m["metrics"].as_object().unwrap();
    for k in [
        "body.heave_acc.wk_rms",
        "body.heave_acc.vdv",
        "wheel.tire_force.rel_rms",
        "wheel.lift_off_fraction",
        "wheel.travel.rms",
        "wheel.travel.peak",
        "body.heave.crest",
    ] {
        let v = metrics
            .get(k)
            .unwrap_or_else(|| panic!("metric `{k}` missing"));
        assert!(v.as_f64().unwrap().is_finite(), "{k} = {v}");
    }
    for (k, v) in metrics {
        assert!(v.as_f64().is_some_and(f64::is_finite), "{k} = {v}");
    }
    // rms and peak for every channel.
    for ch in header.iter().skip(1) {
        for stat in ["rms", "peak"] {
            assert!(
                metrics.contains_key(&format!("{ch}.{stat}")),
                "{ch}.{stat} missing"
            );
        }
    }
    let run = &m["run"];
    assert!(run["wall_time_s"].as_f64().unwrap() > 0.0);
    assert!(
        run["real_time_factor"].as_f64().unwrap() > 1.0,
        "real-time factor {}",
        run["real_time_factor"]
    );
    let steps = run["steps"].as_u64().unwrap();
    assert!(steps > 0);
    assert!(run["rejected_steps"].as_u64().is_some());
    assert!(run["rhs_evals"].as_u64().unwrap() > steps);

    // Plots as SVG and PNG.
    let plots: Vec<String> = std::fs::read_dir(out.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let svgs: Vec<&String> = plots.iter().filter(|p| p.ends_with(".svg")).collect();
    assert!(!svgs.is_empty(), "no SVG plots: {plots:?}");
    for svg in &svgs {
        let png = svg.replace(".svg", ".png");
        assert!(plots.contains(&png), "{png} missing");
        let bytes = std::fs::read(out.join("plots").join(&png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{png} is not a PNG");
    }

    // report.html: self-contained.
    let html = read(&out.join("report.html"));
    assert!(html.contains("<svg"), "plots inline");
    let stripped = html.replace("http://www.w3.org/2000/svg", "");
    assert!(
        !stripped.contains("http://") && !stripped.contains("https://"),
        "report.html refers to an external URL"
    );
}

#[test]
fn runs_are_deterministic() {
    let dir = Scratch::new("determinism");
    for (scenario, seed) in [(BUMP_HOLE, Json::Null), (RANDOM, Json::from(2026))] {
        let a = dir.join("a");
        let b = dir.join("b");
        ok(&run_scenario(scenario, &a, &["--force"]), scenario);
        ok(&run_scenario(scenario, &b, &["--force"]), scenario);
        for f in ["timeseries.csv", "channels.json", "scenario.toml"] {
            assert!(
                std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
                "{scenario}: {f} differs between two runs"
            );
        }
        let ma = metrics_without_timing(&a.join("metrics.json"));
        let mb = metrics_without_timing(&b.join("metrics.json"));
        assert_eq!(ma, mb, "{scenario}: metrics.json differs");
        assert_eq!(ma["seed"], seed, "{scenario}");
    }
}

#[test]
fn existing_output_directory_is_refused_without_force() {
    let dir = Scratch::new("refusal");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "user data").unwrap();
    let o = run_scenario(BUMP_HOLE, &out, &[]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.starts_with("error: ") && e.contains("--force"), "{e}");
    assert!(
        out.join("keep.txt").exists(),
        "refused run touched the directory"
    );
    assert!(!out.join("timeseries.csv").exists());
    assert_eq!(dir.entries(), vec!["out".to_string()], "leftovers");

    // --force alone replaces only ridelab outputs; this one is the user's.
    let o = run_scenario(BUMP_HOLE, &out, &["--force"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--force-foreign"), "{}", stderr(&o));
    assert!(out.join("keep.txt").exists(), "--force removed user data");
    ok(
        &run_scenario(BUMP_HOLE, &out, &["--force", "--force-foreign"]),
        "run --force --force-foreign",
    );
    assert!(out.join("timeseries.csv").exists());
    assert!(
        !out.join("keep.txt").exists(),
        "--force --force-foreign replaces the directory"
    );
    // Now a ridelab output: --force alone replaces it.
    ok(&run_scenario(BUMP_HOLE, &out, &["--force"]), "run --force");
    assert_eq!(dir.entries(), vec!["out".to_string()], "leftovers");

    // An existing empty directory is fine without --force.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    ok(
        &run_scenario(BUMP_HOLE, &empty, &[]),
        "run into an empty dir",
    );
    assert!(empty.join("metrics.json").exists());
}

/// A copy of `BUMP_HOLE` with `extra` TOML appended, in `dir` as `name`.
fn bump_hole_with(dir: &Scratch, name: &str, extra: &str) -> PathBuf {
    let text = read(&root().join(BUMP_HOLE));
    dir.write(name, &format!("{text}\n{extra}\n"))
}

/// The one `error: ` line of a failed command; asserts there is exactly one line.
fn one_error_line(o: &Output) -> String {
    assert!(!o.status.success(), "should have failed");
    let e = stderr(o);
    let lines: Vec<&str> = e.lines().collect();
    assert_eq!(lines.len(), 1, "stderr should be one line: {e:?}");
    assert!(lines[0].starts_with("error: "), "{e:?}");
    lines[0].to_string()
}

#[test]
fn bad_scenario_leaves_no_output() {
    let dir = Scratch::new("atomic-bad-value");
    let file = bump_hole_with(&dir, "bad-mass.toml", "[vehicle.body]\nmass = -300.0");
    let out = dir.join("out");
    let line = one_error_line(&run_scenario(file.to_str().unwrap(), &out, &[]));
    assert!(line.contains("bad-mass.toml"), "{line}");
    assert!(line.contains("vehicle.body.mass"), "{line}");
    assert!(line.contains("allowed") || line.contains("must"), "{line}");
    assert!(!out.exists(), "output directory created");
    assert_eq!(
        dir.entries(),
        vec!["bad-mass.toml".to_string()],
        "leftovers"
    );

    // Same through --set.
    let o = run_scenario(BUMP_HOLE, &out, &["--set", "vehicle.body.mass=-1"]);
    let line = one_error_line(&o);
    assert!(
        line.contains("quarter-bump-hole.toml") && line.contains("vehicle.body.mass"),
        "{line}"
    );
    assert!(!out.exists());
}

/// A run that fails after the output directory was staged leaves nothing behind either.
#[test]
fn failed_run_leaves_no_output() {
    let dir = Scratch::new("atomic-failed-run");
    // A 1e308 N actuator command: valid input, but the run cannot proceed.
    let file = bump_hole_with(
        &dir,
        "huge-force.toml",
        "[vehicle.corner_defaults.actuator]\n[control]\ntype = \"open-loop\"\nsample_time = 0.01\ncommands.wheel = { t = [0.0], value = [1e308] }",
    );
    let out = dir.join("out");
    let line = one_error_line(&run_scenario(file.to_str().unwrap(), &out, &[]));
    assert!(line.contains("huge-force.toml"), "{line}");
    assert!(!out.exists(), "output directory created");
    assert_eq!(
        dir.entries(),
        vec!["huge-force.toml".to_string()],
        "leftovers (e.g. .out.partial-*)"
    );
    // An existing output is kept as it was when --force was given but the run failed.
    ok(&run_scenario(BUMP_HOLE, &out, &[]), "first run");
    let before = read(&out.join("timeseries.csv"));
    let o = run_scenario(file.to_str().unwrap(), &out, &["--force"]);
    assert!(!o.status.success());
    assert_eq!(
        read(&out.join("timeseries.csv")),
        before,
        "failed --force run changed the old output"
    );
    assert_eq!(
        dir.entries(),
        vec!["huge-force.toml".to_string(), "out".to_string()]
    );
}

#[test]

fn wrong_type_error_is_one_line() {
    let dir = Scratch::new("wrong-type-line");
    let text = read(&root().join(BUMP_HOLE)).replace("duration = 4.0", "duration = \"long\"");
    let file = dir.write("wrong-type.toml", &text);
    let line = one_error_line(&run_scenario(file.to_str().unwrap(), &dir.join("out"), &[]));
    assert!(
        line.contains("wrong-type.toml") && line.contains("simulation.duration"),
        "{line}"
    );
}

#[test]
fn set_override_changes_the_results() {
    let dir = Scratch::new("set-override");
    let base = dir.join("base");
    let heavy = dir.join("heavy");
    ok(&run_scenario(BUMP_HOLE, &base, &[]), "run");
    ok(
        &run_scenario(BUMP_HOLE, &heavy, &["--set", "vehicle.body.mass=350"]),
        "run --set",
    );
    let rms = |d: &Path| {
        read_json(&d.join("metrics.json"))["metrics"]["body.heave.rms"]
            .as_f64()
            .unwrap()
    };
    let (a, b) = (rms(&base), rms(&heavy));
    assert!(
        (a - b).abs() > 1e-6 * a.abs(),
        "body.heave.rms unchanged: {a} vs {b}"
    );
    // The override is recorded in the scenario as run.
    assert!(read(&heavy.join("scenario.toml")).contains("350"));
    // A malformed --set is refused with a hint.
    let o = run_scenario(BUMP_HOLE, &dir.join("x"), &["--set", "vehicle.body.mass"]);
    let line = one_error_line(&o);
    assert!(line.contains("PATH=VALUE"), "{line}");
}

// ---- linear -------------------------------------------------------------------------------

#[test]
fn linear_json_modes_match_the_closed_form_eigenvalues() {
    let out = ok(&ridelab(&["linear", BUMP_HOLE, "--json"]), "linear --json");
    let doc: Json = serde_json::from_str(&out).unwrap();
    let states = doc["states"].as_array().unwrap();
    let inputs = doc["inputs"].as_array().unwrap();
    let n = states.len();
    assert_eq!(n, 4, "{states:?}");
    assert!(inputs.iter().any(|i| i == "wheel.road"), "{inputs:?}");
    let a = doc["A"].as_array().unwrap();
    assert_eq!(a.len(), n);
    assert!(a.iter().all(|r| r.as_array().unwrap().len() == n));
    let b = doc["B"].as_array().unwrap();
    assert_eq!(b.len(), n);
    assert!(b
        .iter()
        .all(|r| r.as_array().unwrap().len() == inputs.len()));

    let reference = read_json(&root().join("crates/ridelab/tests/fixtures/linear_reference.json"));
    let upper: Vec<(f64, f64)> = reference["quarter"]["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| (e[0].as_f64().unwrap(), e[1].as_f64().unwrap()))
        .filter(|(_, im)| *im >= 0.0)
        .collect();
    assert_eq!(upper.len(), 2);
    let modes = doc["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 2, "{modes:?}");
    let mut matched = BTreeSet::new();
    let mut last_f = 0.0;
    for m in modes {
        let re = m["eigenvalue"][0].as_f64().unwrap();
        let im = m["eigenvalue"][1].as_f64().unwrap().abs();
        let (k, (rr, ri)) = upper
            .iter()
            .enumerate()
            .min_by(|(_, x), (_, y)| {
                let dx = (x.0 - re).hypot(x.1 - im);
                let dy = (y.0 - re).hypot(y.1 - im);
                dx.total_cmp(&dy)
            })
            .unwrap();
        matched.insert(k);
        let mag = rr.hypot(*ri);
        let err = (re - rr).hypot(im - ri) / mag;
        assert!(
            err < 1e-6,
            "mode {m}: relative error {err:e} against ({rr}, {ri})"
        );
        let f = m["frequency_hz"].as_f64().unwrap();
        let z = m["damping_ratio"].as_f64().unwrap();
        let lam = re.hypot(im);
        assert!(
            (f - lam / (2.0 * std::f64::consts::PI)).abs() < 1e-9 * f,
            "frequency_hz {f}"
        );
        assert!((z - (-re / lam)).abs() < 1e-9, "damping_ratio {z}");
        assert!(f > last_f, "modes sorted by frequency");
        last_f = f;
    }
    assert_eq!(matched.len(), 2, "both modes matched");
}

// ---- freq ---------------------------------------------------------------------------------

/// Quarter-car responses to road height at f Hz: (body.heave_acc, wheel.travel,
/// wheel.tire_force) per metre of road, the road's rate taken as s times it.
fn quarter_response(f: f64) -> [num::Complex; 3] {
    use num::Complex as C;
    let (ms, mu, ks, cs, kt, ct) = (300.0, 50.0, 18000.0, 1200.0, 180000.0, 120.0);
    let s = C::new(0.0, 2.0 * std::f64::consts::PI * f);
    let k = C::re(ks).add(s.scale(cs));
    let t = C::re(kt).add(s.scale(ct));
    // (ms s² + K) zs − K zu = 0;  −K zs + (mu s² + K + T) zu = T zr,  zr = 1.
    let a11 = s.mul(s).scale(ms).add(k);
    let a12 = k.neg();
    let a21 = k.neg();
    let a22 = s.mul(s).scale(mu).add(k).add(t);
    let det = a11.mul(a22).sub(a12.mul(a21));
    let zs = a12.neg().mul(t).div(det);
    let zu = a11.mul(t).div(det);
    [s.mul(s).mul(zs), zs.sub(zu), t.mul(C::re(1.0).sub(zu))]
}

/// Minimal complex arithmetic (the CLI crate has no complex-number dependency).
mod num {
    #[derive(Clone, Copy, Debug)]
    pub struct Complex {
        pub re: f64,
        pub im: f64,
    }
    impl Complex {
        pub fn new(re: f64, im: f64) -> Self {
            Self { re, im }
        }
        pub fn re(re: f64) -> Self {
            Self { re, im: 0.0 }
        }
        pub fn add(self, o: Self) -> Self {
            Self::new(self.re + o.re, self.im + o.im)
        }
        pub fn sub(self, o: Self) -> Self {
            Self::new(self.re - o.re, self.im - o.im)
        }
        pub fn neg(self) -> Self {
            Self::new(-self.re, -self.im)
        }
        pub fn scale(self, k: f64) -> Self {
            Self::new(self.re * k, self.im * k)
        }
        pub fn mul(self, o: Self) -> Self {
            Self::new(
                self.re * o.re - self.im * o.im,
                self.re * o.im + self.im * o.re,
            )
        }
        pub fn div(self, o: Self) -> Self {
            let d = o.re * o.re + o.im * o.im;
            Self::new(
                (self.re * o.re + self.im * o.im) / d,
                (self.im * o.re - self.re * o.im) / d,
            )
        }
        pub fn abs(self) -> f64 {
            self.re.hypot(self.im)
        }
        pub fn arg_deg(self) -> f64 {
            self.im.atan2(self.re).to_degrees()
        }
    }
}

/// Difference of two angles in degrees, wrapped to [−180, 180).
fn angle_diff(a: f64, b: f64) -> f64 {
    (a - b + 540.0).rem_euclid(360.0) - 180.0
}

#[test]
fn freq_matches_the_analytic_quarter_car() {
    let dir = Scratch::new("freq");
    let out = dir.join("out");
    let args = [
        "freq",
        BUMP_HOLE,
        "--out",
        out.to_str().unwrap(),
        "--from",
        "0.1",
        "--to",
        "50",
        "--points",
        "50",
    ];
    ok(&ridelab(&args), "freq");
    let (header, rows) = read_csv(&out.join("frequency_response.csv"));
    let outputs = ["body.heave_acc", "wheel.travel", "wheel.tire_force"];
    let mut expected = vec!["f_hz".to_string()];
    for o in outputs {
        expected.push(format!("{o}/wheel.road.mag"));
        expected.push(format!("{o}/wheel.road.phase_deg"));
    }
    assert_eq!(header, expected);
    assert_eq!(rows.len(), 50);
    let f = column(&header, &rows, "f_hz");
    assert!(
        (f[0] - 0.1).abs() < 1e-12 && (f[49] - 50.0).abs() < 1e-9,
        "{f:?}"
    );
    for w in f.windows(2) {
        assert!(
            ((w[1] / w[0]).ln() - (500f64).ln() / 49.0).abs() < 1e-9,
            "log spacing"
        );
    }
    for (j, o) in outputs.iter().enumerate() {
        let mag = column(&header, &rows, &format!("{o}/wheel.road.mag"));
        let ph = column(&header, &rows, &format!("{o}/wheel.road.phase_deg"));
        for (k, fk) in f.iter().enumerate() {
            let h = quarter_response(*fk)[j];
            let rel = (mag[k] - h.abs()).abs() / h.abs();
            assert!(
                rel < 1e-6,
                "{o} at {fk} Hz: |H| {} vs {} ({rel:e})",
                mag[k],
                h.abs()
            );
            let d = angle_diff(ph[k], h.arg_deg());
            assert!(
                d.abs() < 1e-5,
                "{o} at {fk} Hz: phase {} vs {} deg",
                ph[k],
                h.arg_deg()
            );
            assert!(ph[k] > -180.0 && ph[k] <= 180.0, "phase wrapped: {}", ph[k]);
        }
    }
    // Bode plots.
    for o in outputs {
        let name = format!("bode_{}", o.replace('.', "_"));
        for ext in ["svg", "png"] {
            let p = out.join("plots").join(format!("{name}.{ext}"));
            assert!(p.exists(), "{} missing", p.display());
        }
    }
    let html = read(&out.join("report.html"));
    assert!(!html
        .replace("http://www.w3.org/2000/svg", "")
        .contains("http"));
}

#[test]
fn freq_rejects_a_bad_range() {
    let dir = Scratch::new("freq-range");
    let out = dir.join("out");
    let o = ridelab(&[
        "freq",
        BUMP_HOLE,
        "--out",
        out.to_str().unwrap(),
        "--from",
        "10",
        "--to",
        "1",
    ]);
    let line = one_error_line(&o);
    assert!(
        line.contains("--from") && line.contains("from < to"),
        "{line}"
    );
    assert!(!out.exists());
}

// ---- compare and sweep --------------------------------------------------------------------

fn compare_study(baseline: &str) -> String {
    let scen = toml_str(&scenario_abs(BUMP_HOLE));
    format!(
        r#"schema_version = 1
name = "spring rate"
baseline = "{baseline}"

[[config]]
name = "base"
scenario = {scen}

[[config]]
name = "soft"
scenario = {scen}
set = {{ "vehicle.corner_defaults.spring.stiffness" = 9000.0 }}
"#
    )
}

#[test]
fn compare_writes_changes_against_the_baseline() {
    let dir = Scratch::new("compare");
    let study = dir.write("study.toml", &compare_study("base"));
    let out = dir.join("out");
    ok(
        &ridelab(&[
            "compare",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]),
        "compare",
    );
    let (header, rows) = read_csv(&out.join("comparison.csv"));
    assert_eq!(header[0], "config");
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0][0], "base");
    assert_eq!(rows[1][0], "soft");
    let metrics: Vec<&String> = header[1..]
        .iter()
        .filter(|h| !h.ends_with(".change_pct"))
        .collect();
    let pct: Vec<&String> = header[1..]
        .iter()
        .filter(|h| h.ends_with(".change_pct"))
        .collect();
    assert!(metrics.iter().any(|m| *m == "body.heave_acc.rms"));
    assert!(metrics.iter().any(|m| *m == "body.heave_acc.wk_rms"));
    assert_eq!(metrics.len(), pct.len());
    for m in &metrics {
        assert!(
            header.contains(&format!("{m}.change_pct")),
            "{m}.change_pct missing"
        );
    }
    // Metric columns first, then the change columns.
    assert!(header[1..=metrics.len()]
        .iter()
        .all(|h| !h.ends_with(".change_pct")));
    let cell = |row: usize, name: &str| {
        let k = header.iter().position(|h| h == name).unwrap();
        rows[row][k].clone()
    };
    for m in &metrics {
        let base = cell(0, m);
        let own = cell(0, &format!("{m}.change_pct"));
        let b: f64 = base.parse().unwrap();
        if b == 0.0 {
            assert!(
                own.is_empty() || own == "0",
                "{m}: baseline 0, change {own:?}"
            );
        } else {
            assert_eq!(own.parse::<f64>().unwrap(), 0.0, "{m}: baseline row change");
        }
    }
    let m = "body.heave_acc.rms";
    let b: f64 = cell(0, m).parse().unwrap();
    let s: f64 = cell(1, m).parse().unwrap();
    let p: f64 = cell(1, &format!("{m}.change_pct")).parse().unwrap();
    assert!(s != b, "a softer spring changes {m}");
    assert!(
        (p - 100.0 * (s - b) / b).abs() < 1e-9 * p.abs().max(1.0),
        "{p}"
    );
    assert!(out.join("report.html").exists());
    // The configurations match single runs of the same scenario, to the last digit.
    // (Compared as text: serde_json's default float parser may be off by one ulp.)
    let single = dir.join("single");
    ok(&run_scenario(BUMP_HOLE, &single, &[]), "run");
    let json_text = read(&single.join("metrics.json"));
    let literal = format!("\"{m}\": {}", cell(0, m));
    assert!(
        json_text.contains(&literal),
        "compare's base equals a plain run: {literal} not in metrics.json"
    );
}

#[test]
fn compare_rejects_an_unknown_baseline() {
    let dir = Scratch::new("compare-baseline");
    let study = dir.write("study.toml", &compare_study("nominal"));
    let out = dir.join("out");
    let o = ridelab(&[
        "compare",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let line = one_error_line(&o);
    assert!(line.contains("study.toml"), "{line}");
    assert!(line.contains("baseline"), "{line}");
    assert!(
        line.contains("`nominal`") && line.contains("allowed: base, soft"),
        "{line}"
    );
    assert!(!out.exists());
}

#[test]
fn sweep_tabulates_every_run() {
    let dir = Scratch::new("sweep");
    let path = "vehicle.corner_defaults.damper.coefficient";
    let study = dir.write(
        "sweep.toml",
        &format!(
            "schema_version = 1\nname = \"damping\"\nscenario = {}\n\n[[parameter]]\npath = \"{path}\"\nvalues = [600.0, 1200.0, 2400.0]\n",
            toml_str(&scenario_abs(BUMP_HOLE))
        ),
    );
    let out = dir.join("out");
    ok(
        &ridelab(&[
            "sweep",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]),
        "sweep",
    );
    let (header, rows) = read_csv(&out.join("results.csv"));
    assert_eq!(header[0], "run");
    assert_eq!(header[1], path);
    assert!(header[2..].iter().any(|h| h == "body.heave_acc.rms"));
    assert!(header[2..].iter().any(|h| h == "wheel.travel.rms"));
    assert_eq!(rows.len(), 3);
    assert_eq!(column(&header, &rows, "run"), vec![0.0, 1.0, 2.0]);
    assert_eq!(column(&header, &rows, path), vec![600.0, 1200.0, 2400.0]);
    let acc = column(&header, &rows, "body.heave_acc.rms");
    assert!(
        acc[0] != acc[1] && acc[1] != acc[2] && acc[0] != acc[2],
        "{acc:?}"
    );
    let monotonic = (acc[0] < acc[1] && acc[1] < acc[2]) || (acc[0] > acc[1] && acc[1] > acc[2]);
    eprintln!("body.heave_acc.rms over damping: {acc:?} (monotonic: {monotonic})");
    // More damping, less suspension travel.
    let travel = column(&header, &rows, "wheel.travel.rms");
    assert!(travel[0] > travel[1] && travel[1] > travel[2], "{travel:?}");
    assert!(out.join("report.html").exists());
    // Each plotted channel's metrics against the parameter, the base value (1200) marked.
    let svg =
        std::fs::read_to_string(out.join(
            "plots/metric_body_heave_acc_rms_vs_vehicle_corner_defaults_damper_coefficient.svg",
        ))
        .unwrap();
    assert!(
        svg.contains("base scenario (1200)"),
        "baseline in the legend"
    );
    assert!(out
        .join(
            "plots/metric_body_heave_acc_wk_rms_vs_vehicle_corner_defaults_damper_coefficient.png"
        )
        .is_file());
}

/// `[plots].metrics` and `[[plots.mark]]`: any metric against the parameter, with named
/// values marked; a mark on a parameter that is not swept is refused before any run,
/// naming the key; a metric no run has is reported and skipped.
#[test]
fn sweep_plots_chosen_metrics_with_marked_values() {
    let dir = Scratch::new("sweep-marks");
    let path = "vehicle.corner_defaults.damper.coefficient";
    let text = |plots: &str| {
        format!(
            "schema_version = 1\nscenario = {}\n\n[[parameter]]\npath = \"{path}\"\nvalues = [600.0, 1200.0, 2400.0]\n\n[plots]\nchannels = [\"body.heave\"]\n{plots}",
            toml_str(&scenario_abs(BUMP_HOLE))
        )
    };
    let study = dir.write(
        "sweep.toml",
        &text("metrics = [\"wheel.tire_force.rel_rms\"]\n[[plots.mark]]\nvalue = 900.0\nlabel = \"soft design\"\n"),
    );
    let out = dir.join("out");
    ok(
        &ridelab(&[
            "sweep",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]),
        "sweep",
    );
    let svg = std::fs::read_to_string(out.join(
        "plots/metric_wheel_tire_force_rel_rms_vs_vehicle_corner_defaults_damper_coefficient.svg",
    ))
    .unwrap();
    assert!(svg.contains("soft design (900)"), "mark in the legend");
    assert!(svg.contains("base scenario (1200)"), "base in the legend");
    let body = std::fs::read_to_string(
        out.join("plots/metric_body_heave_rms_vs_vehicle_corner_defaults_damper_coefficient.svg"),
    )
    .unwrap();
    assert!(
        body.contains("soft design (900)"),
        "marks on every plot of the parameter"
    );

    let bad = dir.write(
        "bad.toml",
        &text("[[plots.mark]]\nparameter = \"vehicle.body.mass\"\nvalue = 1.0\nlabel = \"x\"\n"),
    );
    let out = dir.join("bad-out");
    let o = ridelab(&[
        "sweep",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let line = one_error_line(&o);
    assert!(
        line.contains("bad.toml") && line.contains("plots.mark[0].parameter"),
        "{line}"
    );
    assert!(!out.exists());
    // A metric no run has is known only after the runs: reported, and the sweep kept.
    // A metric the default filter would drop (vdv) is plotted when asked for.
    let odd = dir.write(
        "odd.toml",
        &text("metrics = [\"wheel.nothing.rms\", \"body.heave_acc.vdv\"]\n"),
    );
    let out = dir.join("odd-out");
    let o = ridelab(&[
        "sweep",
        odd.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("plots.metrics[0]") && err.contains("not plotted"),
        "{err}"
    );
    assert!(out
        .join("plots/metric_body_heave_acc_vdv_vs_vehicle_corner_defaults_damper_coefficient.svg")
        .is_file());
}

#[test]
fn sweep_rejects_a_bad_parameter_path() {
    let dir = Scratch::new("sweep-bad-path");
    let study = dir.write(
        "sweep.toml",
        &format!(
            "schema_version = 1\nscenario = {}\n\n[[parameter]]\npath = \"vehicle..mass\"\nvalues = [1.0]\n",
            toml_str(&scenario_abs(BUMP_HOLE))
        ),
    );
    let out = dir.join("out");
    let o = ridelab(&[
        "sweep",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let line = one_error_line(&o);
    assert!(
        line.contains("sweep.toml")
            && line.contains("parameter[0].path")
            && line.contains("allowed"),
        "{line}"
    );
    assert!(!out.exists());
}

/// A sweep value or a compare configuration that its scenario refuses is traced back to
/// the study file's own key (`parameter[0].values[1]`, `config[1]`), before the
/// scenario's key and message.
#[test]
fn a_run_the_scenario_refuses_names_the_study_key_that_asked_for_it() {
    let dir = Scratch::new("sweep-origin");
    let scen = toml_str(&scenario_abs(BUMP_HOLE));
    let study = dir.write(
        "sweep.toml",
        &format!(
            "schema_version = 1\nscenario = {scen}\n\n[[parameter]]\npath = \"vehicle.body.mass\"\nvalues = [300.0, -1.0]\n"
        ),
    );
    let cmp = dir.write(
        "compare.toml",
        &compare_study("base").replace("= 9000.0", "= -9000.0"),
    );
    let out = dir.join("out");
    for (command, file, needles) in [
        (
            "sweep",
            &study,
            [
                "sweep.toml: parameter[0].values[1] (run `vehicle.body.mass=-1 (run 1)`)",
                "vehicle.body.mass: must be a finite number > 0",
            ],
        ),
        (
            "compare",
            &cmp,
            [
                "compare.toml: config[1] (run `soft`)",
                "vehicle.corner_defaults.spring.stiffness: must be a finite number >= 0, got -9000 (at corner `wheel`)",
            ],
        ),
    ] {
        let o = ridelab(&[command, file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let line = one_error_line(&o);
        assert!(needles.iter().all(|n| line.contains(n)), "{line}");
        assert!(!out.exists());
    }
}

// ---- help ---------------------------------------------------------------------------------

#[test]
fn every_command_has_help() {
    let top = ok(&ridelab(&["--help"]), "--help");
    for cmd in ["run", "linear", "freq", "compare", "sweep"] {
        assert!(top.contains(cmd), "top-level help lists {cmd}");
        let o = ridelab(&[cmd, "--help"]);
        let text = ok(&o, &format!("{cmd} --help"));
        assert!(text.contains("Usage"), "{cmd} --help: {text}");
    }
    ok(&ridelab(&["--version"]), "--version");
    // No command at all is an error.
    assert!(!ridelab::<&str>(&[]).status.success());
}

#[test]
fn characterize_spencer1997_matches_the_independent_loops() {
    let dir = Scratch::new("characterize");
    let out = dir.join("loops");
    let o = ridelab(&[
        "characterize",
        "studies/mr-damper/spencer1997.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    ok(&o, "characterize");
    let (header, rows) = read_csv(&out.join("loops.csv"));
    assert_eq!(
        header,
        ["command", "t", "displacement", "velocity", "force"]
    );
    // 4 command levels x (3 cycles x 800 samples + 1).
    assert_eq!(rows.len(), 4 * 2401);
    let (sh, srows) = read_csv(&out.join("summary.csv"));
    let peak = column(&sh, &srows, "peak_force");
    let area = column(&sh, &srows, "loop_area");
    // tests/fixtures/mr/spencer1997.json (SciPy Radau, rtol 1e-11): 0 V and 2.25 V.
    let fixture: Json =
        read_json(&root().join("crates/ridelab/tests/fixtures/mr/spencer1997.json"));
    let runs = fixture["spencer1997"]["runs"].as_array().unwrap();
    for (k, i) in [(0usize, 0usize), (3, 3)] {
        let p = runs[i]["last_cycle"]["peak_force"].as_f64().unwrap();
        let a = runs[i]["last_cycle"]["loop_area"].as_f64().unwrap();
        assert!((peak[k] - p).abs() < 0.01 * p, "peak {} vs {p}", peak[k]);
        assert!((area[k] - a).abs() < 0.01 * a, "area {} vs {a}", area[k]);
    }
    for p in [
        "plots/force_displacement.svg",
        "plots/force_velocity.png",
        "report.html",
    ] {
        assert!(out.join(p).exists(), "{p}");
    }
}

#[test]
fn fis_eval_and_surface_follow_the_contract() {
    let o = ridelab(&[
        "fis",
        "eval",
        "studies/fullcar-mr-fuzzy/fuzzy.toml",
        "--input",
        "deflection=0.01",
        "--input",
        "velocity=0.2",
    ]);
    let j: Json = serde_json::from_str(&ok(&o, "fis eval")).unwrap();
    let f = j["force"].as_f64().unwrap();
    assert!(f > 0.0 && f < 3000.0, "{f}");
    // Odd controller: the mirrored point gives the opposite force.
    let o = ridelab(&[
        "fis",
        "eval",
        "studies/fullcar-mr-fuzzy/fuzzy.toml",
        "--input",
        "deflection=-0.01",
        "--input",
        "velocity=-0.2",
    ]);
    let j2: Json = serde_json::from_str(&ok(&o, "fis eval")).unwrap();
    assert!((j2["force"].as_f64().unwrap() + f).abs() < 1e-9 * 3000.0);
    let o = ridelab(&[
        "fis",
        "eval",
        "studies/fullcar-mr-fuzzy/fuzzy.toml",
        "--input",
        "speed=1",
    ]);
    assert!(!o.status.success() && stderr(&o).contains("unknown input `speed`"));
    let dir = Scratch::new("fis-surface");
    let out = dir.join("s");
    ok(
        &ridelab(&[
            "fis",
            "surface",
            "studies/fullcar-mr-fuzzy/fuzzy.toml",
            "--out",
            out.to_str().unwrap(),
            "--points",
            "11",
        ]),
        "fis surface",
    );
    let (h, rows) = read_csv(&out.join("surface.csv"));
    assert_eq!(h, ["deflection", "velocity", "force"]);
    assert_eq!(rows.len(), 121);
    // First input varies slowest.
    assert_eq!(rows[0][0], rows[10][0]);
    assert_ne!(rows[0][0], rows[11][0]);
}

#[test]
fn design_lqr_json_matches_scipy_and_carries_its_verification() {
    let o = ridelab(&[
        "design",
        "lqr",
        "studies/active-quarter-car/lqr.toml",
        "--json",
    ]);
    let j: Json = serde_json::from_str(&ok(&o, "design lqr")).unwrap();
    for k in [
        "states",
        "inputs",
        "A",
        "B",
        "Q",
        "R",
        "N",
        "K",
        "P",
        "closed_loop_eigenvalues",
    ] {
        assert!(j.get(k).is_some(), "missing {k}");
    }
    let fx = read_json(&root().join("crates/ridelab/tests/fixtures/lqr/quarter_lqr.json"));
    let flat = |v: &Json| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
            .collect()
    };
    for key in ["K", "P"] {
        let (a, b) = (flat(&j[key]), flat(&fx[key]));
        let num: f64 = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            .sqrt();
        let den: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt();
        assert!(num / den < 1e-8, "{key}: {}", num / den);
    }
    assert!(j["riccati_residual"].as_f64().unwrap() < 1e-12);
    assert!(j["closed_loop_eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .all(|e| e[0].as_f64().unwrap() < 0.0));
}

#[test]
fn train_nn_writes_weights_that_never_get_worse() {
    let dir = Scratch::new("train-nn");
    let spec =
        std::fs::read_to_string(root().join("studies/active-quarter-car/nn-train.toml")).unwrap();
    // A short version: one case, a 1 s run, three iterations.
    let mut short = String::new();
    let mut skip = false;
    for line in spec.lines() {
        if line.starts_with("[[case]]") && short.contains("[[case]]") {
            skip = true;
        }
        if line.starts_with("[network]") {
            skip = false;
        }
        if !skip {
            short.push_str(line);
            short.push('\n');
        }
    }
    let short = short
        .replace(
            "scenario = \"pid.toml\"",
            &format!(
                "scenario = \"{}\"\nset = {{ \"simulation.duration\" = 1.0 }}",
                root().join("studies/active-quarter-car/pid.toml").display()
            ),
        )
        .replace("iterations = 60", "iterations = 3")
        .replace("population = 8", "population = 2");
    let file = dir.write("train.toml", &short);
    let out = dir.join("nn");
    ok(
        &ridelab(&[
            "train",
            "nn",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]),
        "train nn",
    );
    let (h, rows) = read_csv(&out.join("training.csv"));
    let best = column(&h, &rows, "best_objective");
    assert_eq!(best.len(), 4);
    assert!(best.windows(2).all(|w| w[1] <= w[0]));
    let w = read_json(&out.join("weights.json"));
    assert_eq!(w["layers"].as_array().unwrap().len(), 2);
}

#[test]
fn tune_pid_improves_or_keeps_its_objective() {
    let dir = Scratch::new("tune-pid");
    let spec =
        std::fs::read_to_string(root().join("studies/active-quarter-car/pid-tune.toml")).unwrap();
    let start = spec.find("[[case]]").unwrap();
    let pid_at = spec.find("[pid]").unwrap();
    let short = format!(
        "{}[[case]]\nscenario = \"{}\"\nset = {{ \"simulation.duration\" = 1.0 }}\n\n{}",
        &spec[..start],
        root().join("studies/active-quarter-car/pid.toml").display(),
        &spec[pid_at..]
    )
    .replace("iterations = 40", "iterations = 3");
    let file = dir.write("tune.toml", &short);
    let out = dir.join("t");
    ok(
        &ridelab(&[
            "tune",
            "pid",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]),
        "tune pid",
    );
    let j = read_json(&out.join("pid.json"));
    assert!(j["objective"].as_f64().unwrap() <= j["objective_start"].as_f64().unwrap());
    for k in ["kp", "ki", "kd"] {
        assert!(j[k].as_f64().unwrap() > 0.0);
    }
    let (h, rows) = read_csv(&out.join("tuning.csv"));
    let best = column(&h, &rows, "best_objective");
    assert!(best.windows(2).all(|w| w[1] <= w[0] + 1e-15));
    // tuned.toml runs the tuned controller as it is.
    let tuned = std::fs::read_to_string(out.join("tuned.toml")).unwrap();
    let table: toml::Table = tuned.parse().unwrap();
    let control = table["control"].as_table().unwrap();
    assert_eq!(control["type"].as_str(), Some("pid"));
    for k in ["kp", "ki", "kd"] {
        assert_eq!(control[k].as_float(), j[k].as_f64(), "{k}");
    }
    let run = dir.join("run");
    ok(
        &ridelab(&[
            "run",
            out.join("tuned.toml").to_str().unwrap(),
            "--out",
            run.to_str().unwrap(),
        ]),
        "run tuned.toml",
    );
    assert!(
        read_json(&run.join("metrics.json"))["metrics"]["wheel.actuator_force.rms"]
            .as_f64()
            .unwrap()
            > 0.0
    );
}

/// Issue 9, item 6: `network.hidden = [0]` used to panic (index out of bounds); sizes that
/// cannot finish are refused up front with their key.
#[test]
fn train_nn_refuses_impossible_network_and_training_sizes() {
    let dir = Scratch::new("nn-sizes");
    let text = read(&root().join("studies/active-quarter-car/nn-train.toml"));
    for (from, to, key) in [
        ("hidden = [8]", "hidden = [0]", "network.hidden[0]"),
        ("hidden = [8]", "hidden = [5000]", "network.hidden[0]"),
        ("population = 8", "population = 1000000000", "training"),
    ] {
        assert!(text.contains(from));
        // The cases' scenario, made absolute so that the copy reads the shipped one.
        let pid = root().join("studies/active-quarter-car/pid.toml");
        let edited = text
            .replacen(from, to, 1)
            .replace("\"pid.toml\"", &format!("{:?}", pid.display().to_string()));
        let spec = dir.write("nn.toml", &edited);
        let out = dir.join("out");
        let o = ridelab(&[
            "train",
            "nn",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let line = one_error_line(&o);
        assert!(line.contains(key) && line.contains("allowed"), "{line}");
        assert!(!out.exists());
    }
}

/// Issue 9: `compare` and `sweep` write the same bytes on 1 and 2 threads (results are
/// collected in plan order), timings excepted (they are only in report.html and the
/// progress lines).
#[test]
fn compare_and_sweep_do_not_depend_on_the_thread_count() {
    let dir = Scratch::new("threads");
    for (cmd, file, table) in [
        (
            "sweep",
            "studies/sensitivity/suspension-damping.toml",
            "results.csv",
        ),
        (
            "compare",
            "studies/model-comparison/compare-random.toml",
            "comparison.csv",
        ),
    ] {
        let mut tables = Vec::new();
        for threads in ["1", "2"] {
            let out = dir.join(&format!("{cmd}-{threads}"));
            let o = Command::new(env!("CARGO_BIN_EXE_ridelab"))
                .args([cmd, file, "--out", out.to_str().unwrap()])
                .env("RAYON_NUM_THREADS", threads)
                .current_dir(root())
                .output()
                .unwrap();
            ok(&o, cmd);
            assert!(
                stderr(&o).contains(&format!("on {threads} threads")),
                "{}",
                stderr(&o)
            );
            tables.push(read(&out.join(table)));
        }
        assert_eq!(
            tables[0], tables[1],
            "{cmd}: {table} depends on the thread count"
        );
    }
}

/// Issue 9, item 10: a line break in a `--set` value used to drop the rest silently;
/// `freq --from -1` used to be read as a flag.
#[test]
fn set_values_with_line_breaks_and_negative_freq_bounds_are_refused_clearly() {
    let dir = Scratch::new("set-newline");
    let out = dir.join("out");
    let o = run_scenario(BUMP_HOLE, &out, &["--set", "vehicle.body.mass=300\nseed=1"]);
    let line = one_error_line(&o);
    assert!(
        line.contains("line break") && line.contains("vehicle.body.mass"),
        "{line}"
    );
    let o = ridelab(&[
        "freq",
        BUMP_HOLE,
        "--out",
        out.to_str().unwrap(),
        "--from",
        "-1",
    ]);
    let line = one_error_line(&o);
    assert!(line.contains("--from"), "{line}");
    assert!(!out.exists());
}

/// Issue 9, item 8: values that used to give `inf` in a summary or fail late, naming no
/// key, are refused up front with their key.
#[test]
fn late_failures_are_refused_up_front_with_their_key() {
    let dir = Scratch::new("late-failures");
    let out = dir.join("out");
    // An amplitude of 1e-300 m (the summary's equivalent damping was inf), a stroke
    // frequency no damper test resolves (the sample rate then printed as a 300-digit
    // number), and a damper table whose `preset` was deleted.
    let spencer = read(&root().join("studies/mr-damper/spencer1997.toml"));
    for (from, to, needles) in [
        (
            "amplitude = 0.015",
            "amplitude = 1e-300",
            ["test.amplitude", "allowed"],
        ),
        (
            "frequency = 2.5",
            "frequency = 1e300",
            ["test.frequency: 1e300 Hz", "at most 1e4 Hz"],
        ),
        (
            "preset = \"spencer1997\"",
            "",
            [
                "damper.type: missing field `type`",
                "or name a damper `preset`",
            ],
        ),
    ] {
        assert!(spencer.contains(from), "{from}");
        let f = dir.write("d2.toml", &spencer.replacen(from, to, 1));
        let o = ridelab(&[
            "characterize",
            f.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let line = one_error_line(&o);
        assert!(needles.iter().all(|n| line.contains(n)), "{line}");
        assert!(!out.exists());
    }
    let pid = root().join("studies/active-quarter-car/pid.toml");
    let tune = read(&root().join("studies/active-quarter-car/pid-tune.toml"))
        .replace("\"pid.toml\"", &format!("{:?}", pid.display().to_string()));
    for (from, to, key) in [
        (
            "derivative_filter = 628.3",
            "derivative_filter = 0.0",
            "pid.derivative_filter",
        ),
        (
            "force_weight = 0.05",
            "force_weight = nan",
            "tuning.force_weight",
        ),
    ] {
        assert!(tune.contains(from), "{from}");
        let f = dir.write("tune.toml", &tune.replacen(from, to, 1));
        let o = ridelab(&[
            "tune",
            "pid",
            f.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let line = one_error_line(&o);
        assert!(line.contains(key), "{line}");
    }
    assert!(!out.exists());
}

/// `ridelab covariance`: covariance.json follows docs/outputs.md, its metrics are the
/// library's, twice the same bytes apart from `solve_time_s`, and the CSV holds the same
/// values; a controlled scenario and a nonlinear car are refused naming file and key, with
/// no output directory.
#[test]
fn covariance_writes_the_stationary_metrics_and_refuses_what_it_cannot_analyse() {
    let dir = Scratch::new("covariance");
    let full = "studies/model-comparison/full-random.toml";
    let out = dir.join("out");
    ok(
        &ridelab(&["covariance", full, "--out", out.to_str().unwrap()]),
        "covariance",
    );
    let doc: Json =
        serde_json::from_str(&std::fs::read_to_string(out.join("covariance.json")).unwrap())
            .unwrap();
    for key in [
        "metrics",
        "units",
        "road",
        "verification",
        "solve_time_s",
        "scenario",
    ] {
        assert!(doc.get(key).is_some(), "covariance.json lacks {key}");
    }
    let s = ridelab::scenario::Scenario::from_file(&root().join(full), &[]).unwrap();
    let lib = ridelab::study::covariance::covariance(&s, 6).unwrap();
    for name in [
        "body.heave_acc.rms",
        "body.heave_acc.wk_rms",
        "corner_mean.tire_force.rel_rms",
        "rl.travel.rms",
    ] {
        let v = doc["metrics"][name].as_f64().unwrap();
        assert_eq!(v, lib.metrics.get(name).unwrap(), "{name}");
    }
    assert_eq!(doc["units"]["body.heave_acc.rms"], "m/s^2");
    assert_eq!(doc["verification"]["pade_order"], 6);
    assert!(doc["verification"]["pade_change"].as_f64().unwrap() < 1e-3);
    let delay = doc["road"]["delays"]["rl"].as_f64().unwrap();
    assert!(delay > 0.0 && doc["road"]["delays"]["fl"].as_f64().unwrap() == 0.0);
    let csv = std::fs::read_to_string(out.join("covariance.csv")).unwrap();
    assert!(csv.starts_with("metric,unit,value\n"));
    let row = csv
        .lines()
        .find(|l| l.starts_with("body.heave_acc.wk_rms,"))
        .unwrap();
    let v: f64 = row.rsplit(',').next().unwrap().parse().unwrap();
    assert_eq!(v, lib.metrics.get("body.heave_acc.wk_rms").unwrap());
    // Deterministic apart from the solve time.
    let again = dir.join("again");
    ok(
        &ridelab(&["covariance", full, "--out", again.to_str().unwrap()]),
        "covariance again",
    );
    let strip = |p: &Path| {
        let mut d: Json = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        d["solve_time_s"] = Json::Null;
        d
    };
    assert_eq!(
        strip(&out.join("covariance.json")),
        strip(&again.join("covariance.json"))
    );
    // Refusals: a controller and a nonlinear (MR) car.
    for (file, key) in [
        ("studies/active-quarter-car/lqr.toml", "control.type"),
        ("studies/fullcar-mr-fuzzy/sedan-mr.toml", "control.type"),
    ] {
        let bad = dir.join("bad");
        let o = ridelab(&["covariance", file, "--out", bad.to_str().unwrap()]);
        assert!(!o.status.success(), "{file}");
        let e = stderr(&o);
        assert!(e.contains(file) && e.contains(key), "{file}: {e}");
        assert!(!bad.exists());
    }
    let o = ridelab(&[
        "covariance",
        BUMP_HOLE,
        "--out",
        dir.join("bump").to_str().unwrap(),
    ]);
    assert!(stderr(&o).contains("road.profile"), "{}", stderr(&o));
    let o = ridelab(&[
        "covariance",
        RANDOM,
        "--out",
        dir.join("p").to_str().unwrap(),
        "--pade-order",
        "13",
    ]);
    assert!(stderr(&o).contains("pade_order"), "{}", stderr(&o));
}

/// A random-road run writes `psd.csv` and its figure: the road's PSD follows the ISO 8608
/// reference it was drawn from (±1.5 dB on average over the band), every density
/// integrates to about its channel's variance from `timeseries.csv` (Parseval, within
/// 10 %: the Hann window and the segment means), and a deterministic road writes none.
/// A comparison on a random road writes one PSD per configuration and channel
/// (`psd.csv`, `plots/psd.*`); each integrates to its run's mean square (Parseval, within
/// 10 % of r.m.s.², the Hann window's leakage and the dropped tail), and a comparison on a
/// deterministic road writes none.
#[test]
fn random_road_comparisons_write_their_psds() {
    let dir = Scratch::new("compare-psd");
    let out = dir.join("out");
    ok(
        &ridelab(&[
            "compare",
            "studies/active-quarter-car/compare-random.toml",
            "--out",
            out.to_str().unwrap(),
        ]),
        "compare",
    );
    let (header, rows) = read_csv(&out.join("psd.csv"));
    let (ch, crows) = read_csv(&out.join("comparison.csv"));
    let f = column(&header, &rows, "f_hz");
    let df = f[1] - f[0];
    for config in ["passive", "lqr", "mpc-preview", "nn"] {
        let row = crows.iter().find(|r| r[0] == config).expect("config row");
        for channel in ["body.heave_acc", "wheel.travel", "wheel.tire_force"] {
            let k = ch
                .iter()
                .position(|c| *c == format!("{channel}.rms"))
                .expect("rms column");
            let rms: f64 = row[k].parse().unwrap();
            let power: f64 = column(&header, &rows, &format!("{config}:{channel}"))
                .iter()
                .sum::<f64>()
                * df;
            assert!(
                (power / (rms * rms) - 1.0).abs() < 0.1,
                "{config} {channel}: {power} vs {}",
                rms * rms
            );
        }
    }
    assert!(out.join("plots/psd.svg").exists() && out.join("plots/psd.png").exists());
    let bump = dir.join("bump");
    ok(
        &ridelab(&[
            "compare",
            "studies/active-quarter-car/compare-bump-hole.toml",
            "--out",
            bump.to_str().unwrap(),
        ]),
        "compare bump",
    );
    assert!(!bump.join("psd.csv").exists());
}

#[test]
fn random_road_runs_write_their_psds() {
    let dir = Scratch::new("psd");
    let out = dir.join("out");
    ok(
        &ridelab(&["run", RANDOM, "--out", out.to_str().unwrap()]),
        "run",
    );
    let (header, rows) = read_csv(&out.join("psd.csv"));
    for h in [
        "f_hz",
        "wheel.road",
        "body.heave_acc",
        "wheel.travel",
        "wheel.tire_force",
        "iso8608_road",
    ] {
        assert!(
            header.iter().any(|c| c == h),
            "psd.csv lacks {h}: {header:?}"
        );
    }
    let f = column(&header, &rows, "f_hz");
    let df = f[1] - f[0];
    assert!((df - 1000.0 / 2048.0).abs() < 1e-12, "{df}");
    let road = column(&header, &rows, "wheel.road");
    let iso_col = header.iter().position(|c| c == "iso8608_road").unwrap();
    let (mut sum, mut count) = (0.0, 0);
    for (k, r) in rows.iter().enumerate() {
        // 30 m/s: the band 0.011–2.83 cycles/m is 0.33–85 Hz; fit 2–40 Hz.
        if let Some(g) = r.get(iso_col).and_then(|c| c.parse::<f64>().ok()) {
            if f[k] >= 2.0 && f[k] <= 40.0 {
                sum += 10.0 * (road[k] / g).log10();
                count += 1;
            }
        }
    }
    assert!(count > 50);
    assert!(
        (sum / count as f64).abs() < 1.5,
        "{} dB",
        sum / count as f64
    );
    let (th, trows) = read_csv(&out.join("timeseries.csv"));
    for name in ["body.heave_acc", "wheel.travel", "wheel.tire_force"] {
        let y = column(&th, &trows, name);
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        let var = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / y.len() as f64;
        let power: f64 = column(&header, &rows, name).iter().sum::<f64>() * df;
        assert!((power / var - 1.0).abs() < 0.1, "{name}: {power} vs {var}");
    }
    assert!(out.join("plots/psd.svg").exists() && out.join("plots/psd.png").exists());
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("Power spectral densities"));
    let bump = dir.join("bump");
    ok(
        &ridelab(&["run", BUMP_HOLE, "--out", bump.to_str().unwrap()]),
        "run bump",
    );
    assert!(!bump.join("psd.csv").exists());
}
