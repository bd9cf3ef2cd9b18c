//! End-to-end tests, on real processes and directories, of what `--out` may write and
//! replace (issue 9, items 1, 2, 7 and 10): `--force` never empties the working
//! directory, its parents or the directory of an input file, and replaces only ridelab
//! outputs unless `--force-foreign`; two runs on one `--out` cannot both succeed; a run
//! interrupted by a signal leaves nothing behind, and a killed run's leftovers are removed
//! by the next run.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario_text() -> String {
    std::fs::read_to_string(root().join("studies/model-comparison/quarter-bump-hole.toml")).unwrap()
}

/// A scratch directory unique to this process and test, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(test: &str) -> Self {
        let p = std::env::temp_dir().join(format!("ridelab-safety-{}-{test}", std::process::id()));
        if p.exists() {
            std::fs::remove_dir_all(&p).unwrap();
        }
        std::fs::create_dir_all(&p).unwrap();
        Self(p.canonicalize().unwrap())
    }
    fn join(&self, rel: &str) -> PathBuf {
        self.0.join(rel)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Sorted entry names of a directory (hidden ones included).
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn command(cwd: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ridelab"));
    c.args(args).current_dir(cwd);
    c
}

fn ridelab(cwd: &Path, args: &[&str]) -> Output {
    command(cwd, args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_refused(o: &Output, needle: &str) {
    assert!(!o.status.success(), "should have been refused");
    let e = stderr(o);
    assert!(e.starts_with("error: "), "{e}");
    assert_eq!(e.lines().count(), 1, "one line: {e}");
    assert!(e.contains(needle), "expected {needle:?} in {e}");
}

/// A project directory: the scenario `s.toml` and a user file beside it.
fn project(dir: &Scratch) -> PathBuf {
    let proj = dir.join("proj");
    std::fs::create_dir_all(proj.join("sub")).unwrap();
    std::fs::write(proj.join("s.toml"), scenario_text()).unwrap();
    std::fs::write(proj.join("notes.txt"), "user data").unwrap();
    proj
}

#[test]
fn force_never_empties_the_working_directory_its_parents_or_the_inputs_directory() {
    let dir = Scratch::new("force-dot");
    let proj = project(&dir);
    let before = entries(&proj);
    let abs = proj.display().to_string();
    let cases: [(&Path, &[&str]); 6] = [
        (&proj, &["run", "s.toml", "--out", ".", "--force"]),
        (&proj, &["run", "s.toml", "--out", "..", "--force"]),
        (&proj, &["run", "s.toml", "--out", "sub/..", "--force"]),
        (
            &proj,
            &["run", "s.toml", "--out", &abs, "--force", "--force-foreign"],
        ),
        (
            &proj.join("sub"),
            &["run", "../s.toml", "--out", "..", "--force"],
        ),
        // From elsewhere: the directory that holds the scenario.
        (
            &dir.0,
            &[
                "run",
                "proj/s.toml",
                "--out",
                "proj",
                "--force",
                "--force-foreign",
            ],
        ),
    ];
    for (cwd, args) in cases {
        let o = ridelab(cwd, args);
        assert!(!o.status.success(), "{args:?} was accepted");
        let e = stderr(&o);
        assert!(
            e.contains("working directory") || e.contains("contains the input file"),
            "{args:?}: {e}"
        );
        assert_eq!(entries(&proj), before, "{args:?} touched the project");
        assert_eq!(entries(&dir.0), vec!["proj".to_string()], "{args:?}");
    }
    // The root is refused too.
    assert_refused(
        &ridelab(&proj, &["run", "s.toml", "--out", "/", "--force"]),
        "file-system root",
    );
}

#[test]
fn force_replaces_only_ridelab_outputs_unless_force_foreign() {
    let dir = Scratch::new("force-foreign");
    let proj = project(&dir);
    let foreign = dir.join("photos");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("a.jpg"), "not an output").unwrap();
    let f = foreign.display().to_string();
    assert_refused(
        &ridelab(&proj, &["run", "s.toml", "--out", &f, "--force"]),
        "--force-foreign",
    );
    assert_eq!(entries(&foreign), vec!["a.jpg".to_string()]);
    // --force-foreign alone is a usage error (it needs --force).
    let o = ridelab(&proj, &["run", "s.toml", "--out", &f, "--force-foreign"]);
    assert!(!o.status.success());
    assert_eq!(entries(&foreign), vec!["a.jpg".to_string()]);

    // A ridelab output is replaced by --force alone, and carries the marker.
    let out = dir.join("out").display().to_string();
    let o = ridelab(&proj, &["run", "s.toml", "--out", &out]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("out/.ridelab-output").is_file());
    let o = ridelab(
        &proj,
        &[
            "run",
            "s.toml",
            "--out",
            &out,
            "--force",
            "--set",
            "simulation.duration=1.0",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let ts = std::fs::read_to_string(dir.join("out/timeseries.csv")).unwrap();
    assert_eq!(
        ts.lines().count(),
        1 + 1001,
        "the new output replaced the old"
    );
    // Nothing left beside it: no lock, no staging, no old output moved aside.
    assert_eq!(
        entries(&dir.0),
        vec!["out".to_string(), "photos".to_string(), "proj".to_string()]
    );
    // An output written before the marker existed (metrics.json, no marker) still counts.
    std::fs::remove_file(dir.join("out/.ridelab-output")).unwrap();
    let o = ridelab(&proj, &["run", "s.toml", "--out", &out, "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Then --force --force-foreign replaces the foreign directory.
    let o = ridelab(
        &proj,
        &["run", "s.toml", "--out", &f, "--force", "--force-foreign"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(foreign.join("metrics.json").is_file());
    assert!(!foreign.join("a.jpg").exists());
}

#[test]
fn a_symbolic_link_or_a_file_as_out_is_refused_and_left_alone() {
    let dir = Scratch::new("symlink");
    let proj = project(&dir);
    let real = dir.join("real");
    let o = ridelab(&proj, &["run", "s.toml", "--out", real.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let link = dir.join("link");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    assert_refused(
        &ridelab(
            &proj,
            &["run", "s.toml", "--out", link.to_str().unwrap(), "--force"],
        ),
        "symbolic link",
    );
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(real.join("metrics.json").is_file());
    let file = dir.join("file.txt");
    std::fs::write(&file, "x").unwrap();
    assert_refused(
        &ridelab(
            &proj,
            &["run", "s.toml", "--out", file.to_str().unwrap(), "--force"],
        ),
        "not a directory",
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

#[test]
fn a_250_byte_output_name_works() {
    let dir = Scratch::new("long-name");
    let proj = project(&dir);
    let name = "o".repeat(250);
    let out = dir.join(&name);
    let o = ridelab(&proj, &["run", "s.toml", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("metrics.json").is_file());
    let o = ridelab(
        &proj,
        &["run", "s.toml", "--out", out.to_str().unwrap(), "--force"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(entries(&dir.0), vec![name, "proj".to_string()]);
}

/// A run long enough (a few seconds in a debug build) to be caught in the act.
fn start_long_run(proj: &Path, out: &Path, extra: &[&str]) -> Child {
    let mut args = vec![
        "run",
        "s.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "simulation.duration=20000",
        "--set",
        "simulation.output_rate=1",
    ];
    args.extend_from_slice(extra);
    command(proj, &args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits until the run `child` on `out` holds its lock (the `.out.lock` sibling names its
/// pid) and has created its staging directory with the marker in it.
fn wait_for_lock(out: &Path, child: &mut Child) {
    let name = out.file_name().unwrap().to_string_lossy().into_owned();
    let parent = out.parent().unwrap();
    let lock = parent.join(format!(".{name}.lock"));
    let staged = parent.join(format!(".{name}.partial-{}/.ridelab-output", child.id()));
    let start = Instant::now();
    while std::fs::read_to_string(&lock).unwrap_or_default() != child.id().to_string()
        || !staged.is_file()
    {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the long run ended before taking its lock"
        );
        assert!(start.elapsed() < Duration::from_secs(120), "no lock file");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn a_second_run_on_a_locked_output_is_refused_and_the_first_result_kept() {
    let dir = Scratch::new("concurrent");
    let proj = project(&dir);
    let out = dir.join("X");
    for force in [false, true] {
        let flag: &[&str] = if force { &["--force"] } else { &[] };
        let mut a = start_long_run(&proj, &out, flag);
        wait_for_lock(&out, &mut a);
        let mut args = vec!["run", "s.toml", "--out", out.to_str().unwrap()];
        args.extend_from_slice(flag);
        let b = ridelab(&proj, &args);
        assert_refused(&b, "another ridelab process");
        assert!(
            stderr(&b).contains(&format!("pid {}", a.id())),
            "{}",
            stderr(&b)
        );
        // A sweep is refused the same way.
        std::fs::write(
            proj.join("sweep.toml"),
            "schema_version = 1\nname = \"w\"\nscenario = \"s.toml\"\n[[parameter]]\npath = \"vehicle.body.mass\"\nfactors = [1.0, 2.0]\n",
        )
        .unwrap();
        let mut args = vec!["sweep", "sweep.toml", "--out", out.to_str().unwrap()];
        args.extend_from_slice(flag);
        assert_refused(&ridelab(&proj, &args), "another ridelab process");
        let a = a.wait_with_output().unwrap();
        assert!(a.status.success(), "{}", stderr(&a));
        let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
        assert_eq!(
            ts.lines().count(),
            1 + 20001,
            "X holds the long run's result"
        );
        // (The second round, with --force, replaces this output.)
        assert_eq!(entries(&dir.0), vec!["X".to_string(), "proj".to_string()]);
    }
}

#[test]
fn a_signal_mid_run_leaves_no_partial_output_and_stale_staging_is_removed() {
    let dir = Scratch::new("signal");
    let proj = project(&dir);
    let out = dir.join("X");
    for (sig, code) in [("TERM", 143), ("INT", 130)] {
        let mut a = start_long_run(&proj, &out, &[]);
        wait_for_lock(&out, &mut a);
        let k = Command::new("kill")
            .args([&format!("-{sig}"), &a.id().to_string()])
            .status()
            .unwrap();
        assert!(k.success());
        let a = a.wait_with_output().unwrap();
        assert_eq!(a.status.code(), Some(code), "{}", stderr(&a));
        assert!(stderr(&a).contains("interrupted"), "{}", stderr(&a));
        assert_eq!(
            entries(&dir.0),
            vec!["proj".to_string()],
            "SIG{sig} leftovers"
        );
    }
    // kill -9 cannot be caught: the next run on the same output removes what it left.
    let mut a = start_long_run(&proj, &out, &[]);
    wait_for_lock(&out, &mut a);
    a.kill().unwrap();
    let _ = a.wait();
    let left = entries(&dir.0);
    assert!(
        left.iter().any(|e| e.starts_with(".X.partial-")),
        "kill -9 should leave its staging: {left:?}"
    );
    let o = ridelab(&proj, &["run", "s.toml", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(entries(&dir.0), vec!["X".to_string(), "proj".to_string()]);

    // A replaced output moved aside by a run killed before removing it is removed; names
    // that only look like ridelab's siblings are the user's and stay.
    std::fs::create_dir_all(dir.join(".X.old-999999999")).unwrap();
    for keep in [".X.old-keep", ".X.partial-notes", ".X.old-1.lock"] {
        std::fs::create_dir_all(dir.join(keep)).unwrap();
        std::fs::write(dir.join(keep).join("mine.txt"), "user data").unwrap();
    }
    std::fs::create_dir_all(dir.join(".X.partial-12345")).unwrap();
    std::fs::write(dir.join(".X.partial-12345/mine.txt"), "not staging").unwrap();
    let o = ridelab(
        &proj,
        &["run", "s.toml", "--out", out.to_str().unwrap(), "--force"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        entries(&dir.0),
        [
            ".X.old-1.lock",
            ".X.old-keep",
            ".X.partial-12345",
            ".X.partial-notes",
            "X",
            "proj"
        ]
        .map(String::from)
        .to_vec()
    );

    // A run killed between its two renames leaves no X but `.X.old-<pid>`: put back.
    std::fs::rename(&out, dir.join(".X.old-424242")).unwrap();
    let o = ridelab(&proj, &["run", "s.toml", "--out", out.to_str().unwrap()]);
    assert!(
        !o.status.success(),
        "the restored output is not empty: needs --force"
    );
    assert!(
        out.join("metrics.json").is_file(),
        "old output not restored"
    );
}

#[test]
fn a_directory_made_at_the_target_during_a_run_is_not_replaced() {
    let dir = Scratch::new("appeared");
    let proj = project(&dir);
    let out = dir.join("X");
    let mut a = start_long_run(&proj, &out, &[]);
    wait_for_lock(&out, &mut a);
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "user data").unwrap();
    let a = a.wait_with_output().unwrap();
    assert!(
        !a.status.success(),
        "the run replaced a directory made meanwhile"
    );
    assert!(stderr(&a).contains("during the run"), "{}", stderr(&a));
    assert_eq!(entries(&out), vec!["notes.txt".to_string()]);
    assert_eq!(entries(&dir.0), vec!["X".to_string(), "proj".to_string()]);
}

#[test]
fn a_run_under_nohup_ignores_sighup() {
    let dir = Scratch::new("nohup");
    let proj = project(&dir);
    let out = dir.join("X");
    // `trap '' HUP` is what nohup does: the signal is ignored before ridelab starts.
    let script = format!(
        "trap '' HUP; exec {} run s.toml --out {} --set simulation.duration=20000 --set simulation.output_rate=1",
        env!("CARGO_BIN_EXE_ridelab"),
        out.display()
    );
    let mut a = Command::new("sh")
        .args(["-c", &script])
        .current_dir(&proj)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_lock(&out, &mut a);
    let k = Command::new("kill")
        .args(["-HUP", &a.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let a = a.wait_with_output().unwrap();
    assert!(a.status.success(), "{}", stderr(&a));
    assert!(out.join("metrics.json").is_file());
}

#[test]
fn inputs_through_links_and_files_a_study_reads_are_protected() {
    let dir = Scratch::new("inputs");
    let proj = project(&dir);
    // The scenario given through a symbolic link in another folder.
    let links = dir.join("links");
    std::fs::create_dir_all(&links).unwrap();
    std::os::unix::fs::symlink(proj.join("s.toml"), links.join("s.toml")).unwrap();
    let o = ridelab(
        &dir.0,
        &[
            "run",
            "links/s.toml",
            "--out",
            "links",
            "--force",
            "--force-foreign",
        ],
    );
    assert_refused(&o, "contains the input file");
    assert!(links.join("s.toml").exists());
    // A sweep whose base scenario sits in the output directory.
    let w = dir.join("w");
    std::fs::create_dir_all(&w).unwrap();
    std::fs::write(
        w.join("sweep.toml"),
        "schema_version = 1\nname = \"w\"\nscenario = \"../proj/s.toml\"\n[[parameter]]\npath = \"vehicle.body.mass\"\nfactors = [1.0, 2.0]\n",
    )
    .unwrap();
    let o = ridelab(
        &dir.0,
        &[
            "sweep",
            "w/sweep.toml",
            "--out",
            "proj",
            "--force",
            "--force-foreign",
        ],
    );
    assert_refused(&o, "contains the input file");
    assert!(proj.join("s.toml").is_file());
}

#[test]
fn a_folder_with_a_common_output_name_is_not_taken_for_an_output() {
    let dir = Scratch::new("lookalike");
    let proj = project(&dir);
    let data = dir.join("data");
    std::fs::create_dir_all(&data).unwrap();
    std::fs::write(data.join("results.csv"), "a,b\n").unwrap();
    std::fs::write(data.join("thesis.tex"), "\\begin{document}").unwrap();
    let o = ridelab(
        &proj,
        &["run", "s.toml", "--out", data.to_str().unwrap(), "--force"],
    );
    assert_refused(&o, "--force-foreign");
    assert!(data.join("thesis.tex").is_file());
}

/// Issue 11, part 1: a run whose files could not fit is refused before anything is
/// written, naming the key and the size, and leaves no directory (no staging) behind.
#[test]
fn a_run_whose_files_exceed_the_disk_or_the_limit_is_refused_up_front() {
    let dir = Scratch::new("too-big");
    let proj = project(&dir);
    let before = entries(&proj);
    let o = ridelab(
        &proj,
        &[
            "run",
            "s.toml",
            "--out",
            "out",
            "--set",
            "simulation.duration=1e8",
            "--set",
            "simulation.output_rate=100",
        ],
    );
    assert_refused(&o, "simulation.duration: ");
    let e = stderr(&o);
    assert!(e.contains("free") && e.contains("an upper estimate"), "{e}");
    assert!(
        e.contains("decimation") && e.contains("--format parquet"),
        "{e}"
    );
    assert_eq!(entries(&proj), before, "nothing written");

    let o = ridelab(
        &proj,
        &[
            "run",
            "s.toml",
            "--out",
            "out",
            "--set",
            "output.max_bytes=1e5",
        ],
    );
    assert_refused(&o, "output.max_bytes: ");
    assert!(stderr(&o).contains("at most 100.000 kB"), "{}", stderr(&o));
    assert_eq!(entries(&proj), before, "nothing written");

    // Decimated and selected, the same run fits the same limit.
    let o = ridelab(
        &proj,
        &[
            "run",
            "s.toml",
            "--out",
            "out",
            "--format",
            "parquet",
            "--set",
            "output.max_bytes=1e5",
            "--set",
            "output.decimation=10",
            "--set",
            "output.channels=[\"body.*\"]",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = entries(&proj.join("out"));
    assert!(out.contains(&"timeseries.parquet".to_string()), "{out:?}");
    assert!(!out.contains(&"timeseries.csv".to_string()), "{out:?}");
    let channels = std::fs::read_to_string(proj.join("out/channels.json")).unwrap();
    assert!(channels.contains("body.heave_acc") && !channels.contains("wheel.travel"));
}
