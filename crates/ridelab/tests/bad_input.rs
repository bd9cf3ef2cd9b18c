#![allow(clippy::unwrap_used)]
mod common;

const BASE: &str = r#"schema_version = 1
[vehicle]
topology = "quarter"
[vehicle.body]
mass = 300.0
[vehicle.corner_defaults]
unsprung_mass = 50.0
tire = { stiffness = 180000.0, damping = 120.0 }
spring = { stiffness = 18000.0 }
damper = { type = "linear", coefficient = 1200.0 }
[road]
speed = 30.0
profile = { type = "bump", start = 3.0, length = 2.0, height = 0.05 }
[simulation]
duration = 1.0
"#;

fn with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from));
    BASE.replace(from, to)
}

#[test]
fn probe() {
    let csv1 = std::env::temp_dir().join("probe1.csv");
    std::fs::write(&csv1, "distance,left,right\n0,0,0\n").unwrap();
    let csv2 = std::env::temp_dir().join("probe2.csv");
    std::fs::write(&csv2, "0,0,0\n1,0,0\n0.5,0,0\n").unwrap();
    let cases = vec![
        with("mass = 300.0", "mas = 300.0"),
        with("schema_version = 1", "schema_version = 1\nfoo = 1"),
        with("duration = 1.0", ""),
        with("mass = 300.0", ""),
        with("schema_version = 1", ""),
        with("schema_version = 1", "schema_version = 2"),
        with("mass = 300.0", "mass = \"heavy\""),
        with("mass = 300.0", "mass = 0.0"),
        with("mass = 300.0", "mass = nan"),
        with("duration = 1.0", "duration = inf"),
        with("duration = 1.0", "duration = -1.0"),
        with("speed = 30.0", "speed = 0.0"),
        with("speed = 30.0", "speed = { t = [0.0, 1.0], value = [30.0, -1.0] }"),
        with("spring = { stiffness = 18000.0 }", "spring = { stiffness = -1.0 }"),
        with("spring = { stiffness = 18000.0 }", "spring = { stiff = 1.0 }"),
        with("coefficient = 1200.0", "coefficient = -1.0"),
        with("stiffness = 180000.0", "stiffness = 0.0"),
        with("unsprung_mass = 50.0", "unsprung_mass = 0.0"),
        with("duration = 1.0", "duration = 1.0\nintegrator = \"rk4\"\nstep = 1e-3\noutput_rate = 2000.0"),
        with("duration = 1.0", "duration = 1.0\nintegrator = \"euler\""),
        with("profile = { type = \"bump\", start = 3.0, length = 2.0, height = 0.05 }", "profile = { type = \"iso8608\", class = \"Z\" }"),
        with("profile = { type = \"bump\", start = 3.0, length = 2.0, height = 0.05 }", &format!("profile = {{ type = \"csv\", file = \"{}\" }}", csv1.display())),
        with("profile = { type = \"bump\", start = 3.0, length = 2.0, height = 0.05 }", &format!("profile = {{ type = \"csv\", file = \"{}\" }}", csv2.display())),
        with("type = \"bump\"", "type = \"bumpy\""),
        with("length = 2.0", "length = -2.0"),
        with("length = 2.0", "length = 2.0, foo = 1"),
        with("topology = \"quarter\"", "topology = \"sixth\""),
        with("topology = \"quarter\"", "preset = \"nope\""),
        with("[road]", "[vehicle.corners.front]\nunsprung_mass = 40.0\n[road]"),
        with("[road]", "[vehicle.seat]\nmass = 80.0\nstiffness = 4e4\ndamping = 1e3\n[road]"),
        with("speed = 30.0", "speed = 30.0\ntracks = \"same\""),
        with("[simulation]", "[control]\ntype = \"open-loop\"\nsample_time = 0.01\ncommands.wheel = { t = [0.0], value = [1.0] }\n[simulation]"),
        with("schema_version = 1", "schema_version = 1\nseed = -1"),
        with("topology = \"quarter\"", "topology = \"half-pitch\"\ngeometry = { a = 1.0, b = 1.0 }"),
        with("topology = \"quarter\"", "topology = \"half-pitch\"\ngeometry = { a = 1.0, b = 1.0 }").replace("mass = 300.0", "mass = 300.0\npitch_inertia = -5.0"),
        with("[road]", "[road]\nfoo = 1"),
        with("profile = { type = \"bump\", start = 3.0, length = 2.0, height = 0.05 }", "[[road.profile]]\ntype = \"bump\"\nstart = 3.0\nlength = -2.0\nheight = 0.05"),
        with("profile = { type = \"bump\", start = 3.0, length = 2.0, height = 0.05 }", "profile = { type = \"bump\", start = 3.0, height = 0.05 }"),
        with("profile = { type = \"bump\", start = 3.0, length = 2.0, height = 0.05 }", "profile = { start = 3.0, height = 0.05 }"),
        with("damper = { type = \"linear\", coefficient = 1200.0 }", "damper = { type = \"linear\", coef = 1200.0 }"),
        with("speed = 30.0", "speed = \"fast\""),
    ];
    for c in cases {
        let e = common::scenario_err(&c);
        println!("{e:?}");
    }
}
