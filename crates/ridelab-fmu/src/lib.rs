//! ridelab's FMI 2.0 co-simulation FMU: the C API every FMU written by `ridelab fmu
//! build` exports, around a [`ridelab::cosim::Unit`] (docs/fmi.md).
//!
//! This file is the crate's only FFI surface. Each exported function checks its
//! pointers, runs its body under `catch_unwind` (a panic never crosses into the master:
//! it becomes fmi2Error with a log line) and translates the unit's typed errors into
//! fmi2Error with the message sent to the master's logger. Every `unsafe` block says why
//! it is sound. Standard: FMI 2.0.4 (Modelica Association, 2022), chapters 2 and 4.
#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)]

mod callbacks;
pub mod fmi2;
mod instance;
pub mod uri;

use callbacks::Logger;
use fmi2::*;
use instance::Instance;
use ridelab::cosim::ValueType;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The instance behind a component pointer, or `None` for null.
///
/// # Safety
/// `c` is null or a pointer returned by [`fmi2Instantiate`] and not yet passed to
/// [`fmi2FreeInstance`]; the master calls one instance from one thread at a time
/// (FMI 2.0.4 §2.1.4), so the exclusive borrow is not aliased.
unsafe fn instance<'a>(c: fmi2Component) -> Option<&'a mut Instance> {
    // SAFETY: by the function's contract, c is null or a live, unaliased Box<Instance>.
    unsafe { c.cast::<Instance>().as_mut() }
}

/// A C array of `n` elements as a slice (`None` for a null pointer with n > 0).
///
/// # Safety
/// `p` is null or points to `n` initialised elements valid for the call.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: non-null and, by the contract, n valid elements.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// A writable C array of `n` elements as a slice.
///
/// # Safety
/// `p` is null or points to `n` elements writable for the call, not aliased.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: non-null and, by the contract, n writable unaliased elements.
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A C string as UTF-8 text (lossy), or `None` for null.
///
/// # Safety
/// `s` is null or a NUL-terminated string valid for the call.
unsafe fn text(s: fmi2String) -> Option<String> {
    if s.is_null() {
        return None;
    }
    // SAFETY: non-null and NUL-terminated by the contract.
    Some(unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `body` on the instance behind `c`: fmi2Error for a null component, and a panic
/// inside `body` becomes fmi2Error with a log line instead of unwinding into C.
fn with_instance(
    c: fmi2Component,
    call: &str,
    body: impl FnOnce(&mut Instance) -> fmi2Status,
) -> fmi2Status {
    // SAFETY: the master passes what fmi2Instantiate returned (the FMI contract of every
    // function taking an fmi2Component); null is checked.
    let Some(inst) = (unsafe { instance(c) }) else {
        return FMI2_ERROR;
    };
    match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        Ok(status) => status,
        Err(p) => {
            // The unit's state may be half-updated: only reads and reset from here on.
            inst.unit.fail();
            inst.error(call, &format!("internal error: {}", panic_text(p.as_ref())))
        }
    }
}

/// The unit's result as a status: errors logged.
fn status(inst: &Instance, call: &str, r: ridelab::Result<()>) -> fmi2Status {
    match r {
        Ok(()) => FMI2_OK,
        Err(e) => inst.error(call, &e.to_string()),
    }
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    _n_categories: usize,
    _categories: *const fmi2String,
) -> fmi2Status {
    with_instance(c, "fmi2SetDebugLogging", |inst| {
        inst.logging_on = logging_on != FMI2_FALSE;
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    // SAFETY: FMI 2.0.4 §2.1.5: `functions` is null or points to the master's callbacks,
    // valid during the call; they are copied.
    let functions = unsafe { functions.as_ref() }.copied();
    let logger = Logger::new(functions.as_ref());
    // SAFETY: the three strings are null or NUL-terminated, valid during the call.
    let (name, guid, resources) = unsafe {
        (
            text(instance_name).unwrap_or_else(|| "ridelab".into()),
            text(fmu_guid),
            text(fmu_resource_location),
        )
    };
    let cname = std::ffi::CString::new(name.replace('\0', " ")).unwrap_or_default();
    let fail = |message: &str| {
        logger.log(
            &cname,
            FMI2_ERROR,
            "logStatusError",
            &format!("fmi2Instantiate: {message}"),
        );
        std::ptr::null_mut()
    };
    if fmu_type != FMI2_CO_SIMULATION {
        return fail("this FMU implements co-simulation only (fmuType = fmi2CoSimulation)");
    }
    let (Some(guid), Some(resources)) = (guid, resources) else {
        return fail("fmuGUID and fmuResourceLocation are required");
    };
    let loaded = catch_unwind(AssertUnwindSafe(|| {
        let dir = uri::file_uri_to_path(&resources)?;
        Instance::load(
            &name,
            &guid,
            &dir,
            Logger::new(functions.as_ref()),
            logging_on != FMI2_FALSE,
        )
    }));
    match loaded {
        Ok(Ok(inst)) => Box::into_raw(Box::new(inst)).cast(),
        Ok(Err(message)) => fail(&message),
        Err(p) => fail(&format!("internal error: {}", panic_text(p.as_ref()))),
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: c came from Box::into_raw in fmi2Instantiate and the master frees it once
    // (FMI 2.0.4 §2.1.6); the instance is not used afterwards.
    let inst = unsafe { Box::from_raw(c.cast::<Instance>()) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(inst)));
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    with_instance(c, "fmi2SetupExperiment", |inst| {
        let stop = (stop_time_defined != FMI2_FALSE).then_some(stop_time);
        let tol = (tolerance_defined != FMI2_FALSE).then_some(tolerance);
        let r = inst.unit.setup_experiment(start_time, stop, tol);
        status(inst, "fmi2SetupExperiment", r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2EnterInitializationMode", |inst| {
        let r = inst.unit.enter_initialization();
        status(inst, "fmi2EnterInitializationMode", r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2ExitInitializationMode", |inst| {
        let r = inst.unit.exit_initialization();
        status(inst, "fmi2ExitInitializationMode", r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2Terminate", |inst| {
        let r = inst.unit.terminate();
        status(inst, "fmi2Terminate", r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2Reset", |inst| {
        inst.unit.reset();
        inst.last_step = FMI2_OK;
        FMI2_OK
    })
}

/// Reads `nvr` values of type `ty` into `out` through `put`.
fn get_values<T>(
    inst: &mut Instance,
    call: &str,
    ty: ValueType,
    vr: Option<&[fmi2ValueReference]>,
    out: Option<&mut [T]>,
    put: impl Fn(f64) -> T,
) -> fmi2Status {
    let (Some(vr), Some(out)) = (vr, out) else {
        return inst.error(call, "null array");
    };
    for (o, &r) in out.iter_mut().zip(vr) {
        match inst.unit.get(r, ty) {
            Ok(v) => *o = put(v),
            Err(e) => return inst.error(call, &e.to_string()),
        }
    }
    FMI2_OK
}

/// Sets `nvr` values of type `ty` from `values`.
fn set_values<T: Copy>(
    inst: &mut Instance,
    call: &str,
    ty: ValueType,
    vr: Option<&[fmi2ValueReference]>,
    values: Option<&[T]>,
    take: impl Fn(T) -> f64,
) -> fmi2Status {
    let (Some(vr), Some(values)) = (vr, values) else {
        return inst.error(call, "null array");
    };
    for (&v, &r) in values.iter().zip(vr) {
        if let Err(e) = inst.unit.set(r, ty, take(v)) {
            return inst.error(call, &e.to_string());
        }
    }
    FMI2_OK
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    with_instance(c, "fmi2GetReal", |inst| {
        // SAFETY: FMI 2.0.4 §2.1.7: vr and value hold nvr elements, valid for the call.
        let (vr, out) = unsafe { (slice(vr, nvr), slice_mut(value, nvr)) };
        get_values(inst, "fmi2GetReal", ValueType::Real, vr, out, |v| v)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    with_instance(c, "fmi2GetInteger", |inst| {
        // SAFETY: as in fmi2GetReal.
        let (vr, out) = unsafe { (slice(vr, nvr), slice_mut(value, nvr)) };
        get_values(inst, "fmi2GetInteger", ValueType::Integer, vr, out, |v| {
            v as fmi2Integer
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with_instance(c, "fmi2GetBoolean", |inst| {
        // SAFETY: as in fmi2GetReal.
        let (vr, out) = unsafe { (slice(vr, nvr), slice_mut(value, nvr)) };
        get_values(inst, "fmi2GetBoolean", ValueType::Boolean, vr, out, |v| {
            if v != 0.0 {
                FMI2_TRUE
            } else {
                FMI2_FALSE
            }
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *mut fmi2String,
) -> fmi2Status {
    with_instance(c, "fmi2GetString", |inst| {
        if nvr == 0 {
            FMI2_OK
        } else {
            inst.error("fmi2GetString", "this unit has no String variables")
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    with_instance(c, "fmi2SetReal", |inst| {
        // SAFETY: FMI 2.0.4 §2.1.7: vr and value hold nvr elements, valid for the call.
        let (vr, values) = unsafe { (slice(vr, nvr), slice(value, nvr)) };
        set_values(inst, "fmi2SetReal", ValueType::Real, vr, values, |v| v)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    with_instance(c, "fmi2SetInteger", |inst| {
        // SAFETY: as in fmi2SetReal.
        let (vr, values) = unsafe { (slice(vr, nvr), slice(value, nvr)) };
        set_values(
            inst,
            "fmi2SetInteger",
            ValueType::Integer,
            vr,
            values,
            f64::from,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    with_instance(c, "fmi2SetBoolean", |inst| {
        // SAFETY: as in fmi2SetReal.
        let (vr, values) = unsafe { (slice(vr, nvr), slice(value, nvr)) };
        set_values(
            inst,
            "fmi2SetBoolean",
            ValueType::Boolean,
            vr,
            values,
            |v| {
                if v != FMI2_FALSE {
                    1.0
                } else {
                    0.0
                }
            },
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *const fmi2String,
) -> fmi2Status {
    with_instance(c, "fmi2SetString", |inst| {
        if nvr == 0 {
            FMI2_OK
        } else {
            inst.error("fmi2SetString", "this unit has no String variables")
        }
    })
}

/// The FMU-state and derivative functions this FMU does not provide
/// (canGetAndSetFMUstate, canSerializeFMUstate, providesDirectionalDerivative and
/// maxOutputDerivativeOrder say so in modelDescription.xml).
fn unsupported(c: fmi2Component, call: &str) -> fmi2Status {
    with_instance(c, call, |inst| {
        inst.error(call, "not supported by this FMU (see modelDescription.xml)")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, _s: *mut fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2GetFMUstate")
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, _s: fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2SetFMUstate")
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, _s: *mut fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2FreeFMUstate")
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    _s: fmi2FMUstate,
    _size: *mut usize,
) -> fmi2Status {
    unsupported(c, "fmi2SerializedFMUstateSize")
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    _s: fmi2FMUstate,
    _bytes: *mut fmi2Byte,
    _size: usize,
) -> fmi2Status {
    unsupported(c, "fmi2SerializeFMUstate")
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    _bytes: *const fmi2Byte,
    _size: usize,
    _s: *mut fmi2FMUstate,
) -> fmi2Status {
    unsupported(c, "fmi2DeSerializeFMUstate")
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _unknown: *const fmi2ValueReference,
    _n_unknown: usize,
    _known: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    unsupported(c, "fmi2GetDirectionalDerivative")
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    with_instance(c, "fmi2SetRealInputDerivatives", |inst| {
        // SAFETY: FMI 2.0.4 §4.2.1: vr, order and value hold nvr elements each.
        let (vr, order, value) = unsafe { (slice(vr, nvr), slice(order, nvr), slice(value, nvr)) };
        let (Some(vr), Some(order), Some(value)) = (vr, order, value) else {
            return inst.error("fmi2SetRealInputDerivatives", "null array");
        };
        for ((&r, &o), &v) in vr.iter().zip(order).zip(value) {
            if let Err(e) = inst.unit.set_input_derivative(r, o, v) {
                return inst.error("fmi2SetRealInputDerivatives", &e.to_string());
            }
        }
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    unsupported(c, "fmi2GetRealOutputDerivatives")
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    with_instance(c, "fmi2DoStep", |inst| {
        let r = inst
            .unit
            .do_step(current_communication_point, communication_step_size);
        let s = status(inst, "fmi2DoStep", r);
        inst.last_step = s;
        s
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2CancelStep", |inst| {
        inst.error(
            "fmi2CancelStep",
            "doStep always completes before returning: there is no step to cancel",
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    with_instance(c, "fmi2GetStatus", |inst| {
        // SAFETY: FMI 2.0.4 §4.2.3: value is null or points to one writable fmi2Status.
        let Some(out) = (unsafe { value.as_mut() }) else {
            return inst.error("fmi2GetStatus", "null value");
        };
        match kind {
            FMI2_DO_STEP_STATUS => {
                *out = inst.last_step;
                FMI2_OK
            }
            FMI2_PENDING_STATUS => inst.error("fmi2GetStatus", "no step is ever pending"),
            _ => FMI2_DISCARD,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    with_instance(c, "fmi2GetRealStatus", |inst| {
        // SAFETY: value is null or points to one writable fmi2Real.
        let Some(out) = (unsafe { value.as_mut() }) else {
            return inst.error("fmi2GetRealStatus", "null value");
        };
        if kind == FMI2_LAST_SUCCESSFUL_TIME {
            *out = inst.unit.time();
            FMI2_OK
        } else {
            FMI2_DISCARD
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    _kind: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    with_instance(c, "fmi2GetIntegerStatus", |_| FMI2_DISCARD)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with_instance(c, "fmi2GetBooleanStatus", |inst| {
        // SAFETY: value is null or points to one writable fmi2Boolean.
        let Some(out) = (unsafe { value.as_mut() }) else {
            return inst.error("fmi2GetBooleanStatus", "null value");
        };
        if kind == FMI2_TERMINATED {
            // The unit never asks the master to stop.
            *out = FMI2_FALSE;
            FMI2_OK
        } else {
            FMI2_DISCARD
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    _kind: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    with_instance(c, "fmi2GetStringStatus", |_| FMI2_DISCARD)
}
