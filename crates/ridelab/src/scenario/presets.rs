//! Vehicle presets with their sources. A preset is a `[vehicle]` table in scenario
//! syntax; a scenario's own `[vehicle]` keys are merged over it (docs/scenarios.md).

/// Source study 002, Figure 17 (full car). Its inertias are printed as I_yy = 210 000 and
/// I_xx = 18 000 "kg·m³"; taken literally they put the pitch mode near 0.1 Hz, so they are
/// read as 2 100 and 1 800 kg·m² (the `-as-printed` presets keep the printed numbers).
const STUDY002_CORNERS: &str = r#"
[corner_defaults]
unsprung_mass = 50.0
tire = { stiffness = 180000.0, damping = 120.0, lift_off = false }
spring = { stiffness = 18000.0 }
damper = { type = "linear", coefficient = 1200.0 }
"#;

fn study002(topology: &str, mass: f64, pitch: f64, roll: f64, note: &str) -> String {
    format!(
        "topology = \"{topology}\"\nsource = \"{note}\"\n[body]\nmass = {mass:?}\npitch_inertia = {pitch:?}\nroll_inertia = {roll:?}\n[geometry]\na = 1.1\nb = 1.1\ntrack = 1.5\n{STUDY002_CORNERS}"
    )
}

const READ_AS: &str = "source study 002, Figure 17; inertias read as 2100 and 1800 kg m^2 (printed 210000 and 18000 'kg m^3')";
const AS_PRINTED: &str =
    "source study 002, Figure 17, inertias exactly as printed (210000 and 18000, taken as kg m^2)";

/// A documented seat for the 8-DOF model (not from a source study): seat plus occupant
/// 80 kg on 40 kN/m (≈ 3.6 Hz) and 1 kN·s/m (ζ ≈ 0.28), driver side (left), 0.3 m ahead
/// of the CG — typical of the seat models in the ride-comfort literature.
const SEAT: &str =
    "\n[seat]\nmass = 80.0\nstiffness = 40000.0\ndamping = 1000.0\nx = 0.3\ny = 0.375\n";

/// Names of every preset, for error messages.
pub const NAMES: [&str; 11] = [
    "study002-quarter",
    "study002-half-pitch",
    "study002-half-roll",
    "study002-full",
    "study002-full-seat",
    "study002-half-pitch-as-printed",
    "study002-half-roll-as-printed",
    "study002-full-as-printed",
    "ctms-bus-quarter",
    "hong1999-mcpherson-quarter",
    "hong1999-linear-equivalent",
];

/// The preset's `[vehicle]` table as TOML text.
pub fn preset(name: &str) -> Option<String> {
    Some(match name {
        // One quarter of the body mass (300 kg).
        "study002-quarter" => study002("quarter", 300.0, 0.0, 0.0, READ_AS)
            .replace("pitch_inertia = 0.0\nroll_inertia = 0.0\n", ""),
        // One side of the car: half the body mass and half the pitch inertia.
        "study002-half-pitch" => study002("half-pitch", 600.0, 1050.0, 0.0, READ_AS).replace("roll_inertia = 0.0\n", ""),
        // One axle: half the body mass and half the roll inertia.
        "study002-half-roll" => study002("half-roll", 600.0, 0.0, 900.0, READ_AS).replace("pitch_inertia = 0.0\n", ""),
        "study002-full" => study002("full", 1200.0, 2100.0, 1800.0, READ_AS),
        "study002-full-seat" => study002("full-seat", 1200.0, 2100.0, 1800.0, READ_AS) + SEAT,
        "study002-half-pitch-as-printed" => {
            study002("half-pitch", 600.0, 105000.0, 0.0, AS_PRINTED).replace("roll_inertia = 0.0\n", "")
        }
        "study002-half-roll-as-printed" => {
            study002("half-roll", 600.0, 0.0, 9000.0, AS_PRINTED).replace("pitch_inertia = 0.0\n", "")
        }
        "study002-full-as-printed" => study002("full", 1200.0, 210000.0, 18000.0, AS_PRINTED),
        // Control Tutorials for MATLAB and Simulink, "Suspension: System Modeling" (bus):
        // m1 = 2500 kg, m2 = 320 kg, k1 = 80 000 N/m, k2 = 500 000 N/m, b1 = 350 N·s/m,
        // b2 = 15 020 N·s/m (b2 is the tyre damping).
        "ctms-bus-quarter" => r#"topology = "quarter"
source = "Control Tutorials for MATLAB and Simulink (CTMS), Suspension: System Modeling (bus quarter car)"
[body]
mass = 2500.0
[corner_defaults]
unsprung_mass = 320.0
tire = { stiffness = 500000.0, damping = 15020.0, lift_off = false }
spring = { stiffness = 80000.0 }
damper = { type = "linear", coefficient = 350.0 }
"#
        .to_string(),
        // Hong, Jeon & Sohn, "A new modeling of the Macpherson suspension system and its
        // optimal pole-placement control", MED'99 (the set source study 002 ch. 6 uses;
        // docs/models.md §13): m_s 453 kg, m_u 71 kg, strut spring 17 658 N/m and damper
        // 1950 N·s/m, tyre 183 887 N/m, α = 75°, L12 = 0.66 m, L23 = L24 = 0.35 m.
        "hong1999-mcpherson-quarter" => r#"topology = "quarter"
source = "Hong, Jeon and Sohn, A new modeling of the Macpherson suspension system and its optimal pole-placement control, MED'99 (docs/models.md section 13)"
[body]
mass = 453.0
[corner_defaults]
unsprung_mass = 71.0
tire = { stiffness = 183887.0, damping = 0.0, lift_off = false }
spring = { stiffness = 17658.0 }
damper = { type = "linear", coefficient = 1950.0 }
mcpherson = { alpha_deg = 75.0, l12 = 0.66, l23 = 0.35, l24 = 0.35 }
"#
        .to_string(),
        // The linear quarter car with the McPherson model's equivalent wheel rate and
        // damping at static equilibrium (docs/models.md §13): k_w = (k s'² − F_s0 s'')/L24²
        // = 19 422.45 N/m (the static strut force's geometric stiffness adds 3 057 N/m to
        // k·(s'/L24)²), c_w = c s'²/L24² = 1807.24 N·s/m.
        "hong1999-linear-equivalent" => r#"topology = "quarter"
source = "linear quarter car with the equivalent wheel rate of hong1999-mcpherson-quarter at static equilibrium"
[body]
mass = 453.0
[corner_defaults]
unsprung_mass = 71.0
tire = { stiffness = 183887.0, damping = 0.0, lift_off = false }
spring = { stiffness = 19422.45 }
damper = { type = "linear", coefficient = 1807.24 }
"#
        .to_string(),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_parses() {
        for n in NAMES {
            let text = preset(n).expect("listed preset exists");
            let v: toml::Value = toml::from_str(&text).unwrap_or_else(|e| panic!("{n}: {e}"));
            assert!(v.get("topology").is_some(), "{n}");
        }
        assert!(preset("nope").is_none());
    }
}
