//! MR damper presets with their sources, as damper tables in scenario syntax. A damper
//! table with `preset = "NAME"` gets the preset merged under it (its own keys win).

/// Names of every damper preset, for error messages.
pub const NAMES: [&str; 2] = ["spencer1997", "study001"];

/// The preset's damper table as TOML text.
pub fn preset(name: &str) -> Option<&'static str> {
    Some(match name {
        // Spencer, Dyke, Sain & Carlson, "Phenomenological model for magnetorheological
        // dampers", J. Eng. Mech. 123(3):230–238, 1997: the identified parameters as widely
        // reproduced (e.g. Dyke, Spencer, Sain & Carlson 1996, Smart Mater. Struct. 5:565), converted from N, cm, s to SI (N·s/cm × 100
        // = N·s/m, N/cm × 100 = N/m, cm⁻² × 10⁴ = m⁻², cm × 0.01 = m). Command: voltage
        // 0–2.25 V (Dyke et al. 1996 used V_max = 2.25 V), filter η = 190 s⁻¹.
        "spencer1997" => {
            r#"type = "mr-spencer"
source = "Spencer, Dyke, Sain and Carlson 1997, J. Eng. Mech. 123(3):230-238; converted to SI"
command_unit = "V"
command_min = 0.0
command_max = 2.25
eta = 190.0
c0 = { a = 2100.0, b = 350.0 }
c1 = { a = 28300.0, b = 295.0 }
alpha = { a = 14000.0, b = 69500.0 }
k0 = 4690.0
k1 = 500.0
x0 = 0.143
gamma = 3.63e6
beta = 3.63e6
a = 301.0
n = 2.0
"#
        }
        // Source study 001, Table 1 (a current-driven modified Bouc-Wen fit; its source [5]
        // is unidentified). The printed units are inconsistent; every entry is read in the
        // unit printed for C0 (N, mm, s) and converted to SI: C0 1333 N·s/mm = 1.333e6
        // N·s/m, c1a 8.168 N·s/mm = 8168 N·s/m, c1b 2.725 N·s/(mm·A) = 2725 N·s/(m·A),
        // α_b 1.723 N/(mm·A) = 1723 N/(m·A), k0 0.01072 N/mm = 10.72 N/m, k1 0.134 N/mm =
        // 134 N/m, x0 114.9 mm = 0.1149 m, γ = β = 0.07 mm⁻² = 7e4 m⁻², A = 300, n = 2.
        // With c0 ≫ c1 the internal displacement follows the piston and f ≈ c1(i)·ẋ: at
        // 5 Hz / 10 mm (0.31 m/s) the peak force is 2.6–4.4 kN over 0–2 A, the range of
        // automotive MR dampers (docs/models.md §3). The current range 0–2 A and the
        // coil lag η = 190 s⁻¹ are not in the table: documented substitutes.
        "study001" => {
            r#"type = "mr-spencer"
source = "source study 001, Table 1, read in N-mm-s units and converted to SI (docs/models.md)"
command_unit = "A"
command_min = 0.0
command_max = 2.0
eta = 190.0
c0 = { a = 1.333e6, b = 0.0 }
c1 = { a = 8168.0, b = 2725.0 }
alpha = { a = 0.0, b = 1723.0 }
k0 = 10.72
k1 = 134.0
x0 = 0.1149
gamma = 7.0e4
beta = 7.0e4
a = 300.0
n = 2.0
"#
        }
        _ => return None,
    })
}
