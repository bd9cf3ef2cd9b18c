//! Invariants and reductions: topology equivalences, energy balance, static equilibrium,
//! wheelbase delay, integrator convergence order, event location.

// Sample-by-sample energy bookkeeping reads several channels per index.
#![allow(clippy::needless_range_loop)]

mod common;
use common::*;
use ridelab::sim::Plant;

fn run(text: &str) -> ridelab::sim::Recording {
    scenario(text).run().unwrap_or_else(|e| panic!("run: {e}"))
}

const TIGHT: &str = "rtol = 1e-11\natol = 1e-13\n";

#[test]
fn full_car_on_identical_tracks_equals_half_car_in_pitch() {
    let road = format!("[road]\nspeed = 30.0\nprofile = {}\n", bump_hole_a(3.0));
    let sim = format!("[simulation]\nduration = 3.0\noutput_rate = 500.0\n{TIGHT}");
    let full = run(&format!("schema_version = 1\n[vehicle]\npreset = \"study002-full\"\n[vehicle.anti_roll_bar]\nfront = 20000.0\nrear = 10000.0\n{road}{sim}"));
    let half = run(&format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-half-pitch\"\n{road}{sim}"
    ));
    for (f, h) in [
        ("body.heave", "body.heave"),
        ("body.pitch", "body.pitch"),
        ("body.heave_acc", "body.heave_acc"),
        ("body.pitch_acc", "body.pitch_acc"),
        ("fl.travel", "front.travel"),
        ("fr.travel", "front.travel"),
        ("rl.tire_force", "rear.tire_force"),
        ("rr.wheel", "rear.wheel"),
    ] {
        let e = max_abs_diff_rel_peak(
            full.channel(f).expect("full channel"),
            half.channel(h).expect("half channel"),
        );
        assert!(e < 1e-9, "{f} vs {h}: {e:e}");
    }
    let roll = full.channel("body.roll").expect("roll");
    assert!(
        roll.iter().all(|r| r.abs() < 1e-15),
        "no roll on identical tracks"
    );
}

#[test]
fn full_car_with_identical_axles_equals_half_car_in_roll() {
    // Flat road, a roll moment and a heave force: with a = b and identical corners the
    // pitch is not excited, and each axle carries half of the loads.
    let loads = |scale: f64| {
        format!(
            "[loads]\nroll_moment = {{ t = [0.0, 0.2, 0.5, 1.0], value = [0.0, {}, {}, 0.0] }}\nheave_force = {{ t = [0.0, 0.3, 0.6], value = [0.0, {}, 0.0] }}\n",
            2000.0 * scale, -1000.0 * scale, 3000.0 * scale
        )
    };
    let sim = format!("[simulation]\nduration = 2.0\noutput_rate = 500.0\n{TIGHT}");
    let full = run(&format!("schema_version = 1\n[vehicle]\npreset = \"study002-full\"\n[vehicle.anti_roll_bar]\nfront = 15000.0\nrear = 15000.0\n[road]\nspeed = 30.0\n{}{sim}", loads(1.0)));
    let half = run(&format!("schema_version = 1\n[vehicle]\npreset = \"study002-half-roll\"\n[vehicle.anti_roll_bar]\nfront = 15000.0\n[road]\nspeed = 30.0\n{}{sim}", loads(0.5)));
    for (f, h) in [
        ("body.heave", "body.heave"),
        ("body.roll", "body.roll"),
        ("body.roll_acc", "body.roll_acc"),
        ("fl.travel", "left.travel"),
        ("rr.travel", "right.travel"),
        ("fl.arb_force", "left.arb_force"),
        ("rl.tire_force", "left.tire_force"),
    ] {
        let e = max_abs_diff_rel_peak(
            full.channel(f).expect("full"),
            half.channel(h).expect("half"),
        );
        assert!(e < 1e-9, "{f} vs {h}: {e:e}");
    }
    assert!(full
        .channel("body.pitch")
        .expect("pitch")
        .iter()
        .all(|p| p.abs() < 1e-14));
}

/// Undamped full car with anti-roll bars on a two-track bump: the mechanical energy
/// E = T + V (body translation and rotation, wheels, springs, bars, tyres) equals the
/// work done by the road on the tyres, W = ∫ Σ k_t (z_r − z_u) ż_r dt, and stays constant
/// once the road is flat again.
#[test]
fn undamped_full_car_conserves_energy_and_balances_road_work() {
    let text = format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-full\"\n[vehicle.corner_defaults]\ndamper = {{ type = \"linear\", coefficient = 0.0 }}\ntire = {{ stiffness = 180000.0, damping = 0.0 }}\n[vehicle.anti_roll_bar]\nfront = 20000.0\nrear = 8000.0\n[road]\nspeed = 20.0\nleft = {{ type = \"bump\", start = 2.0, length = 1.0, height = 0.05 }}\nright = {{ type = \"bump\", start = 4.0, length = 2.0, height = 0.03 }}\n[simulation]\nduration = 2.0\noutput_rate = 20000.0\n{TIGHT}"
    );
    let s = scenario(&text);
    let rec = s.run().expect("run");
    let v = &s.model.vehicle;
    let ch = |n: &str| rec.channel(n).unwrap_or_else(|| panic!("{n}"));
    let n = rec.t.len();
    let mut energy = vec![0.0; n];
    for k in 0..n {
        let mut e = 0.5 * v.body.mass * ch("body.heave_vel")[k].powi(2)
            + 0.5 * v.body.pitch_inertia * ch("body.pitch_vel")[k].powi(2)
            + 0.5 * v.body.roll_inertia * ch("body.roll_vel")[k].powi(2);
        for c in &v.corners {
            let id = &c.id;
            e += 0.5 * c.unsprung_mass * ch(&format!("{id}.wheel_vel"))[k].powi(2);
            e += 0.5 * c.spring.expect("spring").stiffness * ch(&format!("{id}.travel"))[k].powi(2);
            let dz = ch(&format!("{id}.wheel"))[k] - ch(&format!("{id}.road"))[k];
            e += 0.5 * c.tire.stiffness * dz * dz;
        }
        for b in &v.anti_roll_bars {
            let d = ch(&format!("{}.travel", v.corners[b.left].id))[k]
                - ch(&format!("{}.travel", v.corners[b.right].id))[k];
            e += 0.5 * b.stiffness * d * d;
        }
        energy[k] = e;
    }
    // Work of the road: trapezoidal rule on the 20 kHz samples.
    let mut work = vec![0.0; n];
    let power = |k: usize| -> f64 {
        v.corners
            .iter()
            .map(|c| ch(&format!("{}.tire_force", c.id))[k] * ch(&format!("{}.road_rate", c.id))[k])
            .sum()
    };
    for k in 1..n {
        work[k] = work[k - 1] + 0.5 * (power(k) + power(k - 1)) * (rec.t[k] - rec.t[k - 1]);
    }
    let peak = energy.iter().cloned().fold(0.0, f64::max);
    assert!(peak > 1.0, "the bump must inject energy ({peak} J)");
    for k in 0..n {
        assert!(
            (energy[k] - work[k]).abs() < 1e-5 * peak,
            "t = {}: E = {} J, W = {} J",
            rec.t[k],
            energy[k],
            work[k]
        );
    }
    // Rear right wheel leaves the second bump at t = (6 + 2.2)/20 = 0.41 s.
    let k0 = rec.t.iter().position(|t| *t > 0.45).expect("t");
    for k in k0..n {
        assert!(
            (energy[k] - energy[k0]).abs() < 1e-8 * peak,
            "energy drift at t = {}",
            rec.t[k]
        );
    }
}

#[test]
fn static_loads_balance_weight_and_moments() {
    let s = scenario(
        "schema_version = 1\n[vehicle]\npreset = \"study002-full-seat\"\n[vehicle.geometry]\na = 1.0\nb = 1.6\ntrack_front = 1.5\ntrack_rear = 1.4\n[vehicle.anti_roll_bar]\nfront = 20000.0\n[vehicle.corners.rl]\nspring = { stiffness = 25000.0 }\n[road]\nspeed = 10.0\n[simulation]\nduration = 1.0\n",
    );
    let v = &s.model.vehicle;
    let w = s.model.static_tire_loads();
    let seat = v.seat.expect("seat");
    let total = (v.body.mass + seat.mass + v.corners.iter().map(|c| c.unsprung_mass).sum::<f64>())
        * v.gravity;
    let sum: f64 = w.iter().sum();
    assert!(
        (sum - total).abs() < 1e-9 * total,
        "Σ W = {sum}, weight {total}"
    );
    let my: f64 = v
        .corners
        .iter()
        .zip(w)
        .map(|(c, w)| (w - c.unsprung_mass * v.gravity) * c.x)
        .sum::<f64>()
        - seat.mass * v.gravity * seat.x;
    let mx: f64 = v
        .corners
        .iter()
        .zip(w)
        .map(|(c, w)| (w - c.unsprung_mass * v.gravity) * c.y)
        .sum::<f64>()
        - seat.mass * v.gravity * seat.y;
    assert!(
        my.abs() < 1e-9 * total && mx.abs() < 1e-9 * total,
        "moments {my} {mx}"
    );
    // Half car in pitch: statically determinate, W_f = m_s g b/(a+b) + m_u g.
    let h = scenario("schema_version = 1\n[vehicle]\npreset = \"study002-half-pitch\"\n[vehicle.geometry]\na = 1.0\nb = 1.5\n[road]\nspeed = 10.0\n[simulation]\nduration = 1.0\n");
    let g = h.model.vehicle.gravity;
    let wf = 600.0 * g * 1.5 / 2.5 + 50.0 * g;
    assert!((h.model.static_tire_loads()[0] - wf).abs() < 1e-9 * wf);
    // At equilibrium on a flat road every state derivative is zero.
    let x = h.model.initial_state();
    let mut dx = vec![1.0; x.len()];
    h.model.rhs(0.3, &x, &[], &mut dx);
    assert!(dx.iter().all(|d| d.abs() < 1e-15), "{dx:?}");
}

#[test]
fn rear_wheels_see_the_front_input_delayed_by_wheelbase_over_speed() {
    let rec = run(&format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-half-pitch\"\n[road]\nspeed = 22.0\nprofile = {}\n[simulation]\nduration = 2.0\noutput_rate = 1000.0\n",
        bump_hole_a(1.0)
    ));
    let (f, r) = (
        rec.channel("front.road").expect("f"),
        rec.channel("rear.road").expect("r"),
    );
    // τ = 2.2 m / 22 m/s = 0.1 s = 100 samples.
    for k in 100..rec.t.len() {
        assert!((r[k] - f[k - 100]).abs() < 1e-12, "t = {}", rec.t[k]);
    }
    assert!(f.iter().any(|v| v.abs() > 0.09));
}

/// Error of the state at t = 1 s against a tight reference, for a smooth input (a sine
/// that started long before, so no breakpoint is inside the run).
fn end_error(sim: &str) -> f64 {
    let base = "schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[road]\nspeed = 20.0\nprofile = { type = \"sine\", start = -1000.0, amplitude = 0.02, wavelength = 5.0 }\n";
    let refr = run(&format!(
        "{base}[simulation]\nduration = 1.0\noutput_rate = 10.0\nrtol = 1e-13\natol = 1e-15\n"
    ));
    let rec = run(&format!(
        "{base}[simulation]\nduration = 1.0\noutput_rate = 10.0\n{sim}"
    ));
    [
        "body.heave",
        "wheel.wheel",
        "body.heave_vel",
        "wheel.wheel_vel",
    ]
    .iter()
    .map(|c| {
        let (a, b) = (rec.channel(c).expect("c"), refr.channel(c).expect("c"));
        let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        (a[a.len() - 1] - b[b.len() - 1]).abs() / peak
    })
    .fold(0.0, f64::max)
}

#[test]
fn rk4_converges_with_order_four() {
    let hs = [4e-3, 2e-3, 1e-3];
    let e: Vec<f64> = hs
        .iter()
        .map(|h| end_error(&format!("integrator = \"rk4\"\nstep = {h:e}\n")))
        .collect();
    for k in 1..e.len() {
        let order = (e[k - 1] / e[k]).log2();
        assert!(
            (order - 4.0).abs() < 0.3,
            "observed order {order} (errors {e:?})"
        );
    }
}

#[test]
fn dopri5_converges_with_order_five_at_fixed_step() {
    // With huge tolerances every step is accepted and the step stays at max_step.
    let hs = [8e-3, 4e-3, 2e-3];
    let e: Vec<f64> = hs
        .iter()
        .map(|h| end_error(&format!("rtol = 1e6\natol = 1e6\nmax_step = {h:e}\n")))
        .collect();
    for k in 1..e.len() {
        let order = (e[k - 1] / e[k]).log2();
        assert!(
            (order - 5.0).abs() < 0.4,
            "observed order {order} (errors {e:?})"
        );
    }
}

#[test]
fn rosenbrock_converges_with_order_three_at_fixed_step() {
    let hs = [8e-3, 4e-3, 2e-3];
    let e: Vec<f64> = hs
        .iter()
        .map(|h| {
            end_error(&format!(
                "integrator = \"rosenbrock\"\nrtol = 1e6\natol = 1e6\nmax_step = {h:e}\n"
            ))
        })
        .collect();
    for k in 1..e.len() {
        let order = (e[k - 1] / e[k]).log2();
        assert!(
            (order - 3.0).abs() < 0.4,
            "observed order {order} (errors {e:?})"
        );
    }
}

#[test]
fn dopri5_error_tracks_tolerance() {
    let e6 = end_error("rtol = 1e-6\natol = 1e-9\n");
    let e9 = end_error("rtol = 1e-9\natol = 1e-12\n");
    assert!(
        e6 < 1e-4 && e9 < 1e-7 && e9 < e6 / 50.0,
        "errors {e6:e} (1e-6), {e9:e} (1e-9)"
    );
}

#[test]
fn outputs_do_not_depend_on_output_rate() {
    let base = format!("schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[road]\nspeed = 30.0\nprofile = {}\n", bump_hole_a(3.0));
    let fast = run(&format!(
        "{base}[simulation]\nduration = 2.0\noutput_rate = 1000.0\n{TIGHT}"
    ));
    let slow = run(&format!(
        "{base}[simulation]\nduration = 2.0\noutput_rate = 100.0\n{TIGHT}"
    ));
    assert_eq!(slow.t.len(), 201);
    let (a, b) = (
        fast.channel("body.heave_acc").expect("a"),
        slow.channel("body.heave_acc").expect("b"),
    );
    for k in 0..slow.t.len() {
        assert!((a[10 * k] - b[k]).abs() < 1e-7 * 20.0, "t = {}", slow.t[k]);
    }
}

#[test]
fn tyre_lift_off_is_located_and_contact_never_pulls() {
    let base = format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[vehicle.corner_defaults.tire]\nlift_off = true\n[road]\nspeed = 30.0\nprofile = {}\n",
        bump_hole_a(3.0)
    );
    let s = scenario(&format!(
        "{base}[simulation]\nduration = 3.0\noutput_rate = 1000.0\nrtol = 1e-10\natol = 1e-12\n"
    ));
    let w = s.model.static_tire_loads()[0];
    let rec = s.run().expect("run");
    let f = rec.channel("wheel.tire_force").expect("tf");
    assert!(
        f.iter().all(|v| *v >= -w * (1.0 + 1e-12)),
        "contact force must not pull"
    );
    let airborne = f.iter().filter(|v| (**v + w).abs() < 1e-9 * w).count();
    assert!(
        airborne > 10,
        "the wheel leaves the ground on this road ({airborne} samples)"
    );
    assert!(
        rec.stats.events >= 2,
        "lift-off and touch-down located ({} events)",
        rec.stats.events
    );
    // RK4 with a small step, landing on the same events, agrees.
    let rk = scenario(&format!("{base}[simulation]\nduration = 3.0\noutput_rate = 1000.0\nintegrator = \"rk4\"\nstep = 1e-4\n")).run().expect("rk4");
    let e = max_abs_diff_rel_peak(
        rk.channel("body.heave").expect("a"),
        rec.channel("body.heave").expect("b"),
    );
    assert!(e < 1e-6, "RK4 vs DOPRI5 with lift-off: {e:e}");
}

#[test]
fn bilinear_damper_switch_is_located_and_dissipates() {
    let s = scenario(&format!(
        "schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n[vehicle.corner_defaults]\ndamper = {{ type = \"bilinear\", bump = 800.0, rebound = 2400.0 }}\n[road]\nspeed = 30.0\nprofile = {}\n[simulation]\nduration = 3.0\noutput_rate = 1000.0\nrtol = 1e-10\natol = 1e-12\n",
        bump_hole_a(3.0)
    ));
    let rec = s.run().expect("run");
    assert!(rec.stats.events > 3, "velocity reversals located");
    let f = rec.channel("wheel.damper_force").expect("f");
    let v = rec.channel("wheel.travel_vel").expect("v");
    for k in 0..f.len() {
        // Passivity: the damper always dissipates (F·Δ̇ ≤ 0) with the right coefficient.
        assert!(f[k] * v[k] <= 1e-12);
        let c = if v[k] < 0.0 { 800.0 } else { 2400.0 };
        assert!((f[k] + c * v[k]).abs() < 1e-9 * (1.0 + f[k].abs()));
    }
}

#[test]
fn random_roads_fade_in_so_runs_start_at_equilibrium() {
    let text = "schema_version = 1\nseed = 7\n[vehicle]\npreset = \"study002-full\"\n[road]\nspeed = 20.0\ntracks = \"independent\"\nprofile = { type = \"iso8608\", class = \"D\" }\n[simulation]\nduration = 2.0\noutput_rate = 100.0\n";
    let rec = run(text);
    for c in ["fl", "fr", "rl", "rr"] {
        let r = rec.channel(&format!("{c}.road")).expect("road");
        assert_eq!(r[0], 0.0, "{c} starts on a flat road");
    }
    // After the 10 m fade-in (0.5 s at 20 m/s) the two tracks differ: independent.
    let (l, r) = (
        rec.channel("fl.road").expect("l"),
        rec.channel("fr.road").expect("r"),
    );
    assert!(l.iter().zip(r).skip(60).any(|(a, b)| (a - b).abs() > 1e-3));
    // Same seed, same road; another seed, another road.
    let again = run(text);
    assert_eq!(again.channel("fl.road"), rec.channel("fl.road"));
    let other = run(&text.replace("seed = 7", "seed = 8"));
    assert_ne!(other.channel("fl.road"), rec.channel("fl.road"));
}

#[test]
fn fade_in_zero_keeps_the_raw_profile_and_csv_tracks_read_their_own_columns() {
    let text = "schema_version = 1\nseed = 7\n[vehicle]\npreset = \"study002-full\"\n[road]\nspeed = 20.0\nprofile = { type = \"iso8608\", class = \"D\", fade_in = 0.0 }\n[simulation]\nduration = 0.5\noutput_rate = 100.0\n";
    let rec = run(text);
    assert_ne!(
        rec.channel("fl.road").expect("road")[0],
        0.0,
        "no fade: the road starts at its random height"
    );
    assert_eq!(
        rec.channel("fl.road"),
        rec.channel("fr.road"),
        "identical tracks"
    );
    // A CSV road under road.profile: the left track reads column 2, the right column 3,
    // while a random part added to both stays identical on both tracks.
    let file = std::env::temp_dir().join(format!("ridelab-two-col-{}.csv", std::process::id()));
    std::fs::write(
        &file,
        "# measured\ndistance,left,right\n-30,0,0\n0,0,0\n10,0.01,-0.02\n20,0,0\n",
    )
    .expect("write");
    let rec = run(&format!(
        "schema_version = 1\nseed = 3\n[vehicle]\npreset = \"study002-half-roll\"\n[road]\nspeed = 10.0\n[[road.profile]]\ntype = \"csv\"\nfile = \"{}\"\n[[road.profile]]\ntype = \"iso8608\"\nclass = \"A\"\n[simulation]\nduration = 2.0\noutput_rate = 10.0\n",
        file.display()
    ));
    let (l, r) = (
        rec.channel("left.road").expect("l"),
        rec.channel("right.road").expect("r"),
    );
    // At t = 1 s the axle is at s = 10 m: CSV 0.01 left, −0.02 right, same random part.
    assert!(
        ((l[10] - r[10]) - 0.03).abs() < 1e-12,
        "left {} right {}",
        l[10],
        r[10]
    );
    let _ = std::fs::remove_file(&file);
}

/// `VehicleModel::travel_at` (what the T-S premises read at every right-hand side) is
/// the travel and travel rate the whole model computes, bit for bit, on every shipped
/// scenario at scattered states; `None` exactly for the McPherson corner.
#[test]
fn the_travel_shortcut_is_the_models_travel_bit_for_bit() {
    let mut files = Vec::new();
    tomls(&repo_root().join("studies"), &mut files);
    let mut checked = 0;
    for f in &files {
        let Ok(s) = ridelab::scenario::Scenario::from_file(f, &[]) else {
            continue;
        };
        let m = &s.model;
        let n = m.state_names().len();
        let names: Vec<&str> = m.channels().iter().map(|c| c.name.as_str()).collect();
        for k in 0..5u32 {
            // Deterministic scattered states (centimetres, and units for rates).
            let x: Vec<f64> = (0..n)
                .map(|j| ((j as f64 + 1.0) * (f64::from(k) + 0.37)).sin() * 0.03)
                .collect();
            let u = vec![0.0; m.n_commands()];
            let mut y = vec![0.0; names.len()];
            m.outputs(0.0, &x, &u, &mut y);
            for (i, c) in m.vehicle.corners.iter().enumerate() {
                let at = |suffix: &str| {
                    let p = names
                        .iter()
                        .position(|c2| *c2 == format!("{}.{suffix}", c.id));
                    p.map(|p| y[p])
                };
                match m.travel_at(i, &x) {
                    Some((d, dv)) => {
                        assert_eq!(
                            Some(d.to_bits()),
                            at("travel").map(f64::to_bits),
                            "{}",
                            f.display()
                        );
                        assert_eq!(
                            Some(dv.to_bits()),
                            at("travel_vel").map(f64::to_bits),
                            "{}",
                            f.display()
                        );
                    }
                    None => assert!(
                        names.iter().any(|c| c.ends_with(".camber")),
                        "{}",
                        f.display()
                    ),
                }
            }
        }
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} scenarios");
}
