//! A damper model that exists only in the test build, registered exactly as a real one
//! (`scenario::schema::damper_types!`): the test below runs it from a scenario file, so
//! the registration path itself is tested, not merely the models that use it.

use super::{DamperElement, DamperParams, ElementInput};
use crate::error::{require_non_negative, Result};
use std::sync::Arc;

/// F_body = −c₂ |Δ̇| Δ̇ (N), c₂ in N·s²/m²: a quadratic (orifice) damper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadraticDamper {
    pub c2: f64,
}

impl DamperElement for QuadraticDamper {
    fn model_name(&self) -> &'static str {
        "test-quadratic"
    }
    fn validate(&self, path: &str) -> Result<()> {
        require_non_negative(&format!("{path}.c2"), self.c2).map(|_| ())
    }
    fn force(&self, input: &ElementInput, _states: &[f64]) -> f64 {
        -self.c2 * input.travel_vel.abs() * input.travel_vel
    }
}

/// `type = "test-quadratic"`: `c2` ≥ 0 (N·s²/m²).
#[derive(Debug, Clone, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct QuadraticParams {
    pub c2: f64,
}

impl DamperParams for QuadraticParams {
    fn build(&self, path: &str) -> Result<Arc<dyn DamperElement>> {
        let d = QuadraticDamper { c2: self.c2 };
        d.validate(path)?;
        Ok(Arc::new(d))
    }
}

#[cfg(test)]
mod tests {
    use crate::scenario::Scenario;

    /// A quarter car whose damper is `test-quadratic`, over a bump: the recorded damper
    /// force is −c₂|Δ̇|Δ̇ of the recorded travel rate at every sample, and a bad value
    /// is refused with its key path.
    #[test]
    fn a_registered_test_element_runs_from_a_scenario_file() {
        let text = |c2: &str| {
            format!(
                "schema_version = 1\n[vehicle]\npreset = \"study002-quarter\"\n\
                 [vehicle.corner_defaults.damper]\ntype = \"test-quadratic\"\nc2 = {c2}\n\
                 [road]\nspeed = 10.0\nprofile = {{ type = \"bump\", start = 2.0, length = 2.0, height = 0.05 }}\n\
                 [simulation]\nduration = 1.5\noutput_rate = 200.0\n"
            )
        };
        let tree = crate::scenario::parse_text(&text("3000.0")).expect("toml");
        let s =
            Scenario::from_tree(tree, std::path::Path::new("."), "t", &[], 0).expect("scenario");
        let rec = s.run().expect("run");
        let (f, v) = (
            rec.channel("wheel.damper_force").expect("force"),
            rec.channel("wheel.travel_vel").expect("rate"),
        );
        let mut moved = false;
        for (fk, vk) in f.iter().zip(v) {
            assert!((fk + 3000.0 * vk.abs() * vk).abs() <= 1e-9 * (1.0 + fk.abs()));
            moved |= vk.abs() > 0.01;
        }
        assert!(moved, "the bump did not move the damper");
        let bad = crate::scenario::parse_text(&text("-1.0")).expect("toml");
        let e = Scenario::from_tree(bad, std::path::Path::new("."), "t", &[], 0)
            .err()
            .expect("negative c2 accepted");
        assert_eq!(
            e.to_string(),
            "vehicle.corner_defaults.damper.c2: must be a finite number >= 0, got -1 (at corner `wheel`)"
        );
    }
}
