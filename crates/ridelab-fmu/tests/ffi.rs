//! The C API called as a master would, from Rust: a valid sequence steps the quarter
//! car; broken sequences, unknown value references, NaN inputs, a wrong GUID and null
//! pointers return fmi2Error (or NULL) without crashing. FMPy runs the same FMUs in
//! tests/python/test_fmu.py.
#![allow(clippy::unwrap_used)]

use ridelab::cosim::embed::{embed, unit_file_text, UNIT_FILE};
use ridelab::cosim::{Unit, UnitKind};
use ridelab::scenario::Scenario;
use ridelab_fmu::fmi2::*;
use ridelab_fmu::*;
use std::ffi::CString;
use std::path::{Path, PathBuf};

/// An unpacked plant FMU's resources folder for the study 002 quarter car, and its GUID.
fn resources(dir: &Path) -> (PathBuf, String) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../studies/model-comparison/quarter-bump-hole.toml");
    let s = Scenario::from_file(
        &file,
        &[("simulation.duration".into(), toml::Value::Float(1.0))],
    )
    .unwrap();
    let e = embed(&s).unwrap();
    let res = dir.join("resources");
    std::fs::create_dir_all(&res).unwrap();
    std::fs::write(
        res.join(UNIT_FILE),
        unit_file_text(UnitKind::Plant, &s.name, &e.tree).unwrap(),
    )
    .unwrap();
    let guid = Unit::new(UnitKind::Plant, &e.tree, &res, &s.name)
        .unwrap()
        .interface
        .guid;
    (res, guid)
}

fn uri(p: &Path) -> CString {
    let text = p.to_str().unwrap().replace('%', "%25").replace(' ', "%20");
    CString::new(format!("file://{text}")).unwrap()
}

fn instantiate(res: &Path, guid: &str, kind: fmi2Type) -> fmi2Component {
    let name = CString::new("test").unwrap();
    let guid = CString::new(guid).unwrap();
    let location = uri(res);
    // SAFETY: every string is NUL-terminated and outlives the call; no callbacks (null).
    unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            kind,
            guid.as_ptr(),
            location.as_ptr(),
            std::ptr::null(),
            FMI2_FALSE,
            FMI2_FALSE,
        )
    }
}

#[test]
fn a_master_steps_the_fmu_and_bad_calls_are_errors() {
    let dir = std::env::temp_dir().join(format!("ridelab-fmu-ffi {}", std::process::id()));
    let (res, guid) = resources(&dir);
    assert!(instantiate(&res, &guid, FMI2_MODEL_EXCHANGE).is_null());
    assert!(instantiate(&res, "{0}", FMI2_CO_SIMULATION).is_null());
    assert!(instantiate(&dir.join("nowhere"), &guid, FMI2_CO_SIMULATION).is_null());
    let c = instantiate(&res, &guid, FMI2_CO_SIMULATION);
    assert!(!c.is_null());
    let unit = Unit::new(
        UnitKind::Plant,
        &ridelab::cosim::embed::read_unit_file(
            &std::fs::read_to_string(res.join(UNIT_FILE)).unwrap(),
        )
        .unwrap()
        .2,
        &res,
        "q",
    )
    .unwrap();
    let vr = |n: &str| unit.interface.find(n).unwrap().0;
    let (heave, road, embedded) = (
        vr("body.heave"),
        vr("input.wheel.road"),
        vr("road.embedded"),
    );
    // SAFETY: every call below passes `c`, the live instance from fmi2Instantiate, used
    // from this thread only, and array pointers to as many elements as their counts say.
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 1e-3, FMI2_TRUE), FMI2_ERROR);
        let mut y = [0.0];
        assert_eq!(
            fmi2GetReal(c, [heave].as_ptr(), 1, y.as_mut_ptr()),
            FMI2_ERROR
        );
        assert_eq!(
            fmi2SetBoolean(c, [embedded].as_ptr(), 1, [FMI2_TRUE].as_ptr()),
            FMI2_OK
        );
        assert_eq!(
            fmi2SetupExperiment(c, FMI2_FALSE, 0.0, 0.0, FMI2_TRUE, 1.0),
            FMI2_OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        assert_eq!(
            fmi2GetReal(c, [999_999].as_ptr(), 1, y.as_mut_ptr()),
            FMI2_ERROR
        );
        assert_eq!(
            fmi2SetReal(c, [road].as_ptr(), 1, [f64::NAN].as_ptr()),
            FMI2_ERROR
        );
        assert_eq!(
            fmi2GetReal(c, std::ptr::null(), 1, y.as_mut_ptr()),
            FMI2_ERROR
        );
        assert_eq!(fmi2GetReal(c, [heave].as_ptr(), 1, y.as_mut_ptr()), FMI2_OK);
        assert_eq!(fmi2GetFMUstate(c, std::ptr::null_mut()), FMI2_ERROR);
        for k in 0..1000 {
            assert_eq!(fmi2DoStep(c, k as f64 * 1e-3, 1e-3, FMI2_TRUE), FMI2_OK);
        }
        assert_eq!(fmi2GetReal(c, [heave].as_ptr(), 1, y.as_mut_ptr()), FMI2_OK);
        assert!(y[0].is_finite() && y[0] != 0.0, "{}", y[0]);
        let mut t = 0.0;
        assert_eq!(
            fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, &mut t),
            FMI2_OK
        );
        assert!((t - 1.0).abs() < 1e-9, "{t}");
        // The embedded road ends at the stop time.
        assert_eq!(fmi2DoStep(c, 1.0, 1e-3, FMI2_TRUE), FMI2_ERROR);
        // After a failed step: reads only, then reset.
        assert_eq!(fmi2Terminate(c), FMI2_ERROR);
        assert_eq!(fmi2GetReal(c, [heave].as_ptr(), 1, y.as_mut_ptr()), FMI2_OK);
        assert_eq!(fmi2Reset(c), FMI2_OK);
        assert_eq!(
            fmi2SetupExperiment(c, FMI2_TRUE, -1.0, 0.0, FMI2_TRUE, 1.0),
            FMI2_ERROR
        );
        assert_eq!(
            fmi2SetupExperiment(c, FMI2_TRUE, 1e-8, 0.0, FMI2_TRUE, 1.0),
            FMI2_OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.0, 1e-3, FMI2_TRUE), FMI2_OK);
        assert_eq!(fmi2Terminate(c), FMI2_OK);
        fmi2FreeInstance(c);
        assert_eq!(
            fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, FMI2_TRUE),
            FMI2_ERROR
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
