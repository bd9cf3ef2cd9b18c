//! `ridelab fmu build`: the archive's entries, the same bytes on a rebuild, the
//! embedded files, and clear refusals that leave nothing behind. The library packaged
//! here is a stand-in file (`--library`): FMPy runs real FMUs in tests/python/test_fmu.py.
#![allow(clippy::unwrap_used)]

mod common;
use common::{ok, ridelab, root, stderr, Scratch};
use std::io::Read;

fn entries(fmu: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    (0..z.len())
        .map(|i| {
            let mut f = z.by_index(i).unwrap();
            let mut data = Vec::new();
            f.read_to_end(&mut data).unwrap();
            (f.name().unwrap().to_string(), data)
        })
        .collect()
}

#[test]
fn an_fmu_holds_its_description_library_and_scenario_and_rebuilds_to_the_same_bytes() {
    let d = Scratch::new("fmu-build");
    let lib = d.join("libstand-in.so");
    std::fs::write(&lib, b"not really a shared library").unwrap();
    let scenario = root().join("studies/fullcar-mr-fuzzy/sedan-mr.toml");
    let fuzzy = r#"control={type="semi-active", sample_time=0.001, command="clipped-optimal", law={type="fuzzy", file="fuzzy.toml", inputs={deflection="travel", velocity="travel_vel"}}}"#;
    let build = |out: &str, kind: &str| {
        ridelab(&[
            "fmu",
            "build",
            scenario.to_str().unwrap(),
            "--out",
            d.join(out).to_str().unwrap(),
            "--kind",
            kind,
            "--library",
            lib.to_str().unwrap(),
            "--set",
            fuzzy,
        ])
    };
    let o = build("a.fmu", "controller");
    ok(&o);
    let e = entries(&d.join("a.fmu"));
    let names: Vec<&str> = e.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "modelDescription.xml",
            "binaries/linux64/sedan_mr_controller.so",
            "resources/unit.toml",
            "resources/files/0-fuzzy.toml"
        ]
    );
    assert_eq!(e[1].1, b"not really a shared library");
    let xml = String::from_utf8(e[0].1.clone()).unwrap();
    assert!(
        xml.contains(r#"modelIdentifier="sedan_mr_controller""#),
        "{xml}"
    );
    assert!(xml.contains(r#"name="fl.travel_vel""#) && xml.contains(r#"name="rr.command""#));
    // The commands change only in doStep: no direct feedthrough from the inputs.
    assert_eq!(xml.matches(r#"dependencies="""#).count(), 4, "{xml}");
    let unit = String::from_utf8(e[2].1.clone()).unwrap();
    assert!(unit.contains("kind = \"controller\"") && unit.contains("files/0-fuzzy.toml"));
    assert_eq!(
        e[3].1,
        std::fs::read(root().join("studies/fullcar-mr-fuzzy/fuzzy.toml")).unwrap()
    );
    // Same input, same bytes; an existing file needs --force.
    ok(&build("b.fmu", "controller"));
    assert_eq!(
        std::fs::read(d.join("a.fmu")).unwrap(),
        std::fs::read(d.join("b.fmu")).unwrap()
    );
    let o = build("a.fmu", "plant");
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("exists; pass --force"),
        "{}",
        stderr(&o)
    );
    let leftovers: Vec<_> = std::fs::read_dir(&d.0)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn bad_requests_are_refused_with_what_is_allowed_and_leave_nothing() {
    let d = Scratch::new("fmu-refusals");
    let lib = d.join("lib.so");
    std::fs::write(&lib, b"x").unwrap();
    let quarter = root().join("studies/model-comparison/quarter-bump-hole.toml");
    let q = quarter.to_str().unwrap();
    let l = lib.to_str().unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                q.into(),
                "--out".into(),
                d.join("car.zip").to_str().unwrap().into(),
            ],
            "ending in .fmu",
        ),
        (
            vec![
                q.into(),
                "--out".into(),
                d.join("q.fmu").to_str().unwrap().into(),
                "--kind".into(),
                "controller".into(),
            ],
            "control.type: is passive",
        ),
        (
            vec![
                q.into(),
                "--out".into(),
                d.join("q.fmu").to_str().unwrap().into(),
                "--set".into(),
                "vehicle.body.mass=-1".into(),
            ],
            "vehicle.body.mass",
        ),
        (
            vec![
                q.into(),
                "--out".into(),
                d.join("q.fmu").to_str().unwrap().into(),
                "--library".into(),
                d.join("missing.so").to_str().unwrap().into(),
            ],
            "no such file",
        ),
    ];
    for (args, want) in cases {
        let mut a = vec!["fmu".to_string(), "build".to_string()];
        a.extend(args);
        if !a.iter().any(|x| x == "--library") {
            a.extend(["--library".to_string(), l.to_string()]);
        }
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        let o = ridelab(&refs);
        assert!(!o.status.success(), "{a:?} succeeded");
        let e = stderr(&o);
        assert!(e.contains(want), "{a:?}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{e}");
    }
    let files: Vec<_> = std::fs::read_dir(&d.0)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(files, ["lib.so"]);
}
