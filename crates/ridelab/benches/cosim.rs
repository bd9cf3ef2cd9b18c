//! Criterion benches of co-simulation units (docs/performance.md, "Co-simulation"): the
//! cost of stepping study 001's MR sedan as a plant unit at 1 ms communication steps,
//! against the native run of the same scenario (whose 1 ms controller restarts the
//! integrator as often), and study 001's closed loop as a plant unit plus a controller
//! unit. The units are what the FMU library runs; the FFI layer adds a function call per
//! value.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use ridelab::cosim::{Connection, Unit, UnitKind, ValueType};
use ridelab::scenario::Scenario;
use std::hint::black_box;
use std::path::Path;

const FUZZY: &str = r#"control = { type = "semi-active", sample_time = 0.001, command = "clipped-optimal", law = { type = "fuzzy", file = "fuzzy.toml", inputs = { deflection = "travel", velocity = "travel_vel" }, input_gains = { deflection = 0.1, velocity = 0.25 }, output_gain = 0.5 } }"#;

fn sedan(fuzzy: bool) -> Scenario {
    let p =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../studies/fullcar-mr-fuzzy/sedan-mr.toml");
    let mut o = vec![("simulation.duration".to_string(), toml::Value::Float(4.5))];
    if fuzzy {
        let t: toml::Table = match FUZZY.parse() {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        o.push(("control".into(), t["control"].clone()));
    }
    match Scenario::from_file(&p, &o) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn started(s: &Scenario, kind: UnitKind) -> Unit {
    let mut u = match Unit::new(kind, &s.tree, &s.base_dir, &s.name) {
        Ok(u) => u,
        Err(e) => panic!("{e}"),
    };
    if kind == UnitKind::Plant {
        let (vr, _) = u.interface.find("road.embedded").expect("road.embedded");
        u.set(vr, ValueType::Boolean, 1.0).expect("embedded");
    }
    u.setup_experiment(0.0, Some(4.5), None).expect("setup");
    u.enter_initialization().expect("init");
    u.exit_initialization().expect("exit");
    u
}

fn vr(u: &Unit, name: &str) -> u32 {
    u.interface.find(name).map(|(v, _)| v).expect(name)
}

fn cosim(c: &mut Criterion) {
    let mut g = c.benchmark_group("cosim");
    g.sample_size(10);
    let s = sedan(false);
    g.bench_function("sedan_native_4.5s", |b| {
        b.iter(|| black_box(s.run().expect("run")))
    });
    g.bench_function("sedan_plant_unit_4.5s_1ms", |b| {
        b.iter_batched(
            || started(&s, UnitKind::Plant),
            |mut u| {
                let commands: Vec<u32> = ["fl", "fr", "rl", "rr"]
                    .iter()
                    .map(|c| vr(&u, &format!("input.{c}.command")))
                    .collect();
                let out = vr(&u, "body.heave_acc");
                for k in 0..4500 {
                    for &c in &commands {
                        u.set(c, ValueType::Real, 1.0).expect("set");
                    }
                    black_box(u.get(out, ValueType::Real).expect("get"));
                    u.do_step(k as f64 * 1e-3, 1e-3).expect("step");
                }
                u
            },
            BatchSize::LargeInput,
        )
    });
    let f = sedan(true);
    g.bench_function("sedan_fuzzy_native_4.5s", |b| {
        b.iter(|| black_box(f.run().expect("run")))
    });
    g.bench_function("sedan_fuzzy_cosim_units_4.5s_1ms", |b| {
        b.iter_batched(
            || {
                (
                    started(&f, UnitKind::Plant),
                    started(&f, UnitKind::Controller),
                )
            },
            |(mut plant, mut ctrl)| {
                let link = Connection::by_name(&plant, &ctrl).expect("connect");
                for k in 0..4500 {
                    let t = k as f64 * 1e-3;
                    link.exchange(&mut plant, &mut ctrl, t, 1e-3)
                        .expect("exchange");
                    plant.do_step(t, 1e-3).expect("step");
                }
                (plant, ctrl)
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, cosim);
criterion_main!(benches);
