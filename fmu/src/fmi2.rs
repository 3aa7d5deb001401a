//! The FMI 2.0 co-simulation functions (fmi2Functions.h, fmi2FunctionTypes.h,
//! fmi2TypesPlatform.h), their types declared here. A co-simulation FMU need not export the
//! model-exchange functions, so these are the common and co-simulation ones.

use std::ffi::{c_char, c_int, c_void};

use super::{guard, text, Instance, Logger, Saved, Status};

pub type Component = *mut c_void;
pub type ComponentEnvironment = *mut c_void;
pub type FmuState = *mut c_void;
pub type ValueReference = u32;
pub type Boolean = c_int;
/// fmi2Status: OK, Warning, Discard, Error, Fatal, Pending.
pub type Fmi2Status = c_int;

/// `fmi2CallbackLogger`: (environment, instance name, status, category, message format, …).
pub type CallbackLogger = unsafe extern "C" fn(
    ComponentEnvironment,
    *const c_char,
    Fmi2Status,
    *const c_char,
    *const c_char,
    ...
);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<CallbackLogger>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(ComponentEnvironment, Fmi2Status)>,
    pub component_environment: ComponentEnvironment,
}

const CO_SIMULATION: c_int = 1;
const ERROR: Fmi2Status = Status::Error as c_int;

fn st(s: Status) -> Fmi2Status {
    s as c_int
}

/// The instance behind `c`, or None for a null pointer.
///
/// # Safety
/// `c` is null or a pointer fmi2Instantiate returned and fmi2FreeInstance did not free.
unsafe fn inst<'a>(c: Component) -> Option<&'a mut Instance> {
    (c as *mut Instance).as_mut()
}

/// Run `f` on the instance (an error status for a null one or a panic).
fn with(c: Component, f: impl FnOnce(&mut Instance) -> Status) -> Fmi2Status {
    guard(Some(c as *mut Instance), ERROR, || {
        // SAFETY: see `inst`.
        match unsafe { inst(c) } {
            Some(i) => st(f(i)),
            None => ERROR,
        }
    })
}

/// `nvr` value references and values as slices (empty for n = 0).
///
/// # Safety
/// Non-null pointers point to `n` elements.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
    }
}

/// # Safety
/// Non-null pointers point to `n` writable elements.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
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

/// # Safety
/// The arguments as fmi2Instantiate takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging_on: Boolean,
) -> Component {
    guard(None, std::ptr::null_mut(), || {
        let name = text(instance_name).unwrap_or_default();
        let (cb, env) = match functions.as_ref() {
            Some(f) => (f.logger, f.component_environment),
            None => (None, std::ptr::null_mut()),
        };
        let logger = Logger::V2 {
            cb,
            env,
            name: std::ffi::CString::new(name.replace('\0', " ")).expect("NULs replaced"),
        };
        // Errors before an instance exists still reach the logger.
        let fail = |logger: Logger, msg: String| -> Component {
            logger.log(logging_on != 0, &[], Status::Error, &msg);
            std::ptr::null_mut()
        };
        if fmu_type != CO_SIMULATION {
            return fail(
                logger,
                "this FMU is for co-simulation only (fmi2CoSimulation)".into(),
            );
        }
        let Some(dir) = text(resource_location).as_deref().and_then(super::uri_path) else {
            return fail(
                logger,
                format!(
                    "resource location {:?}: not a file: URI of the FMU's resources folder",
                    text(resource_location)
                ),
            );
        };
        let iface = match super::load(&dir) {
            Ok(i) => i,
            Err(e) => return fail(logger, e),
        };
        let want = text(guid).unwrap_or_default();
        if want != iface.token {
            return fail(
                logger,
                format!(
                    "GUID {want}: this FMU's is {} (a model description from another FMU)",
                    iface.token
                ),
            );
        }
        let i = Box::new(Instance::new(logger, logging_on != 0, iface));
        Box::into_raw(i) as Component
    })
}

/// # Safety
/// `c` as fmi2FreeInstance takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Component) {
    guard(None, (), || {
        if !c.is_null() {
            drop(Box::from_raw(c as *mut Instance));
        }
    })
}

/// # Safety
/// The arguments as fmi2SetDebugLogging takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Component,
    logging_on: Boolean,
    n: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
    let cats: Vec<String> = slice(categories, n)
        .unwrap_or(&[])
        .iter()
        .filter_map(|p| text(*p))
        .collect();
    with(c, |i| i.set_logging(logging_on != 0, cats))
}

/// # Safety
/// `c` as fmi2SetupExperiment takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Component,
    _tolerance_defined: Boolean,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: Boolean,
    _stop_time: f64,
) -> Fmi2Status {
    with(c, |i| {
        if i.mode != super::Mode::Instantiated {
            return i.error("fmi2SetupExperiment after initialisation began");
        }
        if !start_time.is_finite() {
            return i.error(&format!("start time {start_time}: not finite"));
        }
        i.start_time = start_time;
        Status::Ok
    })
}

/// # Safety
/// `c` as fmi2EnterInitializationMode takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Component) -> Fmi2Status {
    with(c, |i| {
        let t = i.start_time;
        i.enter_initialization(t)
    })
}

/// # Safety
/// `c` as fmi2ExitInitializationMode takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Component) -> Fmi2Status {
    with(c, |i| i.exit_initialization(false))
}

/// # Safety
/// `c` as fmi2Terminate takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Component) -> Fmi2Status {
    with(c, |i| i.terminate())
}

/// # Safety
/// `c` as fmi2Reset takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Component) -> Fmi2Status {
    with(c, |i| i.reset())
}

/// # Safety
/// The arguments as fmi2GetReal takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    value: *mut f64,
) -> Fmi2Status {
    with(c, |i| match (slice(vr, nvr), slice_mut(value, nvr)) {
        (Some(vr), Some(out)) => i.get(vr, out, false),
        _ => i.error("fmi2GetReal: a null array"),
    })
}

/// # Safety
/// The arguments as fmi2SetReal takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    value: *const f64,
) -> Fmi2Status {
    with(c, |i| match (slice(vr, nvr), slice(value, nvr)) {
        (Some(vr), Some(v)) => i.set(vr, v, false),
        _ => i.error("fmi2SetReal: a null array"),
    })
}

/// Integer, Boolean and String variables: this FMU has none.
fn none_of(i: &mut Instance, kind: &str, vr: *const ValueReference, nvr: usize) -> Status {
    if nvr == 0 {
        return Status::Ok;
    }
    // SAFETY: the importer passes nvr value references.
    let first = unsafe { slice(vr, nvr) }.and_then(|v| v.first().copied());
    i.error(&format!(
        "no {kind} variable has value reference {}: every variable of this FMU is Real",
        first.map_or("?".into(), |v| v.to_string())
    ))
}

/// # Safety
/// The arguments as fmi2GetInteger takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    _value: *mut c_int,
) -> Fmi2Status {
    with(c, |i| none_of(i, "Integer", vr, nvr))
}

/// # Safety
/// The arguments as fmi2GetBoolean takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    _value: *mut Boolean,
) -> Fmi2Status {
    with(c, |i| none_of(i, "Boolean", vr, nvr))
}

/// # Safety
/// The arguments as fmi2GetString takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    _value: *mut *const c_char,
) -> Fmi2Status {
    with(c, |i| none_of(i, "String", vr, nvr))
}

/// # Safety
/// The arguments as fmi2SetInteger takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    _value: *const c_int,
) -> Fmi2Status {
    with(c, |i| none_of(i, "Integer", vr, nvr))
}

/// # Safety
/// The arguments as fmi2SetBoolean takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    _value: *const Boolean,
) -> Fmi2Status {
    with(c, |i| none_of(i, "Boolean", vr, nvr))
}

/// # Safety
/// The arguments as fmi2SetString takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    _value: *const *const c_char,
) -> Fmi2Status {
    with(c, |i| none_of(i, "String", vr, nvr))
}

/// # Safety
/// The arguments as fmi2GetFMUstate takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, state: *mut FmuState) -> Fmi2Status {
    with(c, |i| {
        if state.is_null() {
            return i.error("fmi2GetFMUstate: a null pointer");
        }
        match i.save() {
            Ok(s) => {
                if !(*state).is_null() {
                    drop(Box::from_raw(*state as *mut Saved));
                }
                *state = Box::into_raw(s) as FmuState;
                Status::Ok
            }
            Err(e) => i.error(&e),
        }
    })
}

/// # Safety
/// The arguments as fmi2SetFMUstate takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Component, state: FmuState) -> Fmi2Status {
    with(c, |i| match (state as *const Saved).as_ref() {
        Some(s) => match i.restore(s) {
            Ok(()) => Status::Ok,
            Err(e) => i.error(&e),
        },
        None => i.error("fmi2SetFMUstate: a null state"),
    })
}

/// # Safety
/// The arguments as fmi2FreeFMUstate takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, state: *mut FmuState) -> Fmi2Status {
    with(c, |_| {
        if !state.is_null() && !(*state).is_null() {
            drop(Box::from_raw(*state as *mut Saved));
            *state = std::ptr::null_mut();
        }
        Status::Ok
    })
}

/// # Safety
/// The arguments as fmi2SerializedFMUstateSize takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Component,
    state: FmuState,
    size: *mut usize,
) -> Fmi2Status {
    with(c, |i| {
        match ((state as *const Saved).as_ref(), size.as_mut()) {
            (Some(s), Some(size)) => {
                *size = i.serialize(s).len();
                Status::Ok
            }
            _ => i.error("fmi2SerializedFMUstateSize: a null pointer"),
        }
    })
}

/// # Safety
/// The arguments as fmi2SerializeFMUstate takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Component,
    state: FmuState,
    bytes: *mut c_char,
    size: usize,
) -> Fmi2Status {
    with(c, |i| match (state as *const Saved).as_ref() {
        Some(s) => {
            let b = i.serialize(s);
            if b.len() != size || bytes.is_null() {
                return i.error(&format!(
                    "fmi2SerializeFMUstate: {size} bytes given; the state takes {}",
                    b.len()
                ));
            }
            std::ptr::copy_nonoverlapping(b.as_ptr(), bytes.cast::<u8>(), size);
            Status::Ok
        }
        None => i.error("fmi2SerializeFMUstate: a null state"),
    })
}

/// # Safety
/// The arguments as fmi2DeSerializeFMUstate takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Component,
    bytes: *const c_char,
    size: usize,
    state: *mut FmuState,
) -> Fmi2Status {
    with(c, |i| {
        let (Some(b), false) = (slice(bytes.cast::<u8>(), size), state.is_null()) else {
            return i.error("fmi2DeSerializeFMUstate: a null pointer");
        };
        match i.deserialize(b) {
            Ok(s) => {
                if !(*state).is_null() {
                    drop(Box::from_raw(*state as *mut Saved));
                }
                *state = Box::into_raw(s) as FmuState;
                Status::Ok
            }
            Err(e) => i.error(&e),
        }
    })
}

/// # Safety
/// The arguments as fmi2GetDirectionalDerivative takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Component,
    _unknowns: *const ValueReference,
    _n_unknowns: usize,
    _knowns: *const ValueReference,
    _n_knowns: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> Fmi2Status {
    with(c, |i| {
        i.error("directional derivatives are not provided (providesDirectionalDerivative is false)")
    })
}

/// # Safety
/// The arguments as fmi2SetRealInputDerivatives takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Component,
    _vr: *const ValueReference,
    _nvr: usize,
    _order: *const c_int,
    _value: *const f64,
) -> Fmi2Status {
    with(c, |i| {
        i.error("input derivatives are not taken (canInterpolateInputs is false): give the road's rate as its own input")
    })
}

/// # Safety
/// The arguments as fmi2GetRealOutputDerivatives takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Component,
    _vr: *const ValueReference,
    _nvr: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Fmi2Status {
    with(c, |i| {
        i.error("output derivatives are not provided (maxOutputDerivativeOrder is 0)")
    })
}

/// # Safety
/// `c` as fmi2DoStep takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: Boolean,
) -> Fmi2Status {
    with(c, |i| {
        i.do_step(current_communication_point, communication_step_size)
    })
}

/// # Safety
/// `c` as fmi2CancelStep takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Component) -> Fmi2Status {
    with(c, |i| {
        i.error("fmi2CancelStep: steps are never pending (doStep returns when done)")
    })
}

/// # Safety
/// The arguments as fmi2GetStatus takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Component,
    _kind: c_int,
    _value: *mut Fmi2Status,
) -> Fmi2Status {
    with(c, |i| {
        i.error("fmi2GetStatus: steps are never asynchronous")
    })
}

/// # Safety
/// The arguments as fmi2GetRealStatus takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Component,
    kind: c_int,
    value: *mut f64,
) -> Fmi2Status {
    with(c, |i| {
        // fmi2LastSuccessfulTime.
        if kind == 2 && !value.is_null() {
            *value = i.start_time + i.sim.as_ref().map_or(0.0, |s| s.time_s());
            return Status::Ok;
        }
        i.error("fmi2GetRealStatus: only fmi2LastSuccessfulTime is provided")
    })
}

/// # Safety
/// The arguments as fmi2GetIntegerStatus takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Component,
    _kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    with(c, |i| {
        i.error("fmi2GetIntegerStatus: no integer status is provided")
    })
}

/// # Safety
/// The arguments as fmi2GetBooleanStatus takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Component,
    kind: c_int,
    value: *mut Boolean,
) -> Fmi2Status {
    with(c, |i| {
        // fmi2Terminated: the run stopped (diverged).
        if kind == 3 && !value.is_null() {
            *value = (i.mode == super::Mode::Error) as Boolean;
            return Status::Ok;
        }
        i.error("fmi2GetBooleanStatus: only fmi2Terminated is provided")
    })
}

/// # Safety
/// The arguments as fmi2GetStringStatus takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Component,
    _kind: c_int,
    _value: *mut *const c_char,
) -> Fmi2Status {
    with(c, |i| {
        i.error("fmi2GetStringStatus: no string status is provided")
    })
}
