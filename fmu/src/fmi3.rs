//! The FMI 3.0 functions (fmi3Functions.h, fmi3FunctionTypes.h, fmi3PlatformTypes.h), their
//! types declared here. Every function of the standard is exported (an importer may bind them
//! all); this FMU implements co-simulation, and the model-exchange, scheduled-execution, clock
//! and derivative functions return an error saying so.

use std::ffi::{c_char, c_int, c_void};
use std::path::PathBuf;

use super::{guard, text, Instance, Logger, Mode, Saved, Status};

pub type Fmi3Instance = *mut c_void;
pub type InstanceEnvironment = *mut c_void;
pub type FmuState = *mut c_void;
pub type ValueReference = u32;
/// fmi3Status: OK, Warning, Discard, Error, Fatal.
pub type Fmi3Status = c_int;

/// `fmi3LogMessageCallback`: (environment, status, category, message).
pub type LogMessageCallback =
    unsafe extern "C" fn(InstanceEnvironment, Fmi3Status, *const c_char, *const c_char);

/// `fmi3IntermediateUpdateCallback` (not called: no intermediate updates are provided).
pub type IntermediateUpdateCallback =
    unsafe extern "C" fn(InstanceEnvironment, f64, bool, bool, bool, bool, *mut bool, *mut f64);

const ERROR: Fmi3Status = Status::Error as c_int;

fn st(s: Status) -> Fmi3Status {
    s as c_int
}

/// Run `f` on the instance (an error status for a null one or a panic).
fn with(c: Fmi3Instance, f: impl FnOnce(&mut Instance) -> Status) -> Fmi3Status {
    guard(Some(c as *mut Instance), ERROR, || {
        // SAFETY: `c` is null or a pointer fmi3InstantiateCoSimulation returned and
        // fmi3FreeInstance did not free.
        match unsafe { (c as *mut Instance).as_mut() } {
            Some(i) => st(f(i)),
            None => ERROR,
        }
    })
}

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
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// # Safety
/// The arguments as fmi3InstantiateCoSimulation takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    _instance_name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const ValueReference,
    _n_required_intermediate_variables: usize,
    env: InstanceEnvironment,
    log_message: Option<LogMessageCallback>,
    _intermediate_update: Option<IntermediateUpdateCallback>,
) -> Fmi3Instance {
    guard(None, std::ptr::null_mut(), || {
        let logger = Logger::V3 {
            cb: log_message,
            env,
        };
        let fail = |logger: Logger, msg: String| -> Fmi3Instance {
            logger.log(logging_on, &[], Status::Error, &msg);
            std::ptr::null_mut()
        };
        let Some(dir) = text(resource_path) else {
            return fail(
                logger,
                "no resource path: this FMU steps the scene in its resources/".into(),
            );
        };
        let iface = match super::load(&PathBuf::from(dir)) {
            Ok(i) => i,
            Err(e) => return fail(logger, e),
        };
        let want = text(token).unwrap_or_default();
        if want != iface.token {
            return fail(
                logger,
                format!(
                    "instantiation token {want}: this FMU's is {} (a model description from another FMU)",
                    iface.token
                ),
            );
        }
        let mut i = Box::new(Instance::new(logger, logging_on, iface));
        i.event_mode = event_mode_used;
        Box::into_raw(i) as Fmi3Instance
    })
}

/// # Safety
/// The arguments as fmi3InstantiateModelExchange takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    env: InstanceEnvironment,
    log_message: Option<LogMessageCallback>,
) -> Fmi3Instance {
    guard(None, std::ptr::null_mut(), || {
        Logger::V3 {
            cb: log_message,
            env,
        }
        .log(
            logging_on,
            &[],
            Status::Error,
            "this FMU is for co-simulation only (its internal step is the scene's)",
        );
        std::ptr::null_mut()
    })
}

/// # Safety
/// The arguments as fmi3InstantiateScheduledExecution takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    env: InstanceEnvironment,
    log_message: Option<LogMessageCallback>,
    _clock_update: *const c_void,
    _lock_preemption: *const c_void,
    _unlock_preemption: *const c_void,
) -> Fmi3Instance {
    guard(None, std::ptr::null_mut(), || {
        Logger::V3 {
            cb: log_message,
            env,
        }
        .log(
            logging_on,
            &[],
            Status::Error,
            "this FMU is for co-simulation only",
        );
        std::ptr::null_mut()
    })
}

/// # Safety
/// `c` as fmi3FreeInstance takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(c: Fmi3Instance) {
    guard(None, (), || {
        if !c.is_null() {
            drop(Box::from_raw(c as *mut Instance));
        }
    })
}

/// # Safety
/// The arguments as fmi3SetDebugLogging takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: Fmi3Instance,
    logging_on: bool,
    n: usize,
    categories: *const *const c_char,
) -> Fmi3Status {
    let cats: Vec<String> = slice(categories, n)
        .unwrap_or(&[])
        .iter()
        .filter_map(|p| text(*p))
        .collect();
    with(c, |i| i.set_logging(logging_on, cats))
}

/// # Safety
/// `c` as fmi3EnterInitializationMode takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: Fmi3Instance,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> Fmi3Status {
    with(c, |i| i.enter_initialization(start_time))
}

/// # Safety
/// `c` as fmi3ExitInitializationMode takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: Fmi3Instance) -> Fmi3Status {
    with(c, |i| {
        let e = i.event_mode;
        i.exit_initialization(e)
    })
}

/// # Safety
/// `c` as fmi3EnterEventMode takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(c: Fmi3Instance) -> Fmi3Status {
    with(c, |i| {
        if !i.event_mode || !matches!(i.mode, Mode::Step | Mode::Event) {
            return i.error("Event Mode: instantiate with eventModeUsed, after initialisation");
        }
        i.mode = Mode::Event;
        Status::Ok
    })
}

/// # Safety
/// `c` as fmi3EnterStepMode takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(c: Fmi3Instance) -> Fmi3Status {
    with(c, |i| {
        if !matches!(i.mode, Mode::Event | Mode::Step) {
            return i.error(&format!("Step Mode entered from {:?} mode", i.mode));
        }
        i.mode = Mode::Step;
        Status::Ok
    })
}

/// # Safety
/// The arguments as fmi3UpdateDiscreteStates takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    c: Fmi3Instance,
    need_update: *mut bool,
    terminate: *mut bool,
    nominals_changed: *mut bool,
    values_changed: *mut bool,
    next_event_time_defined: *mut bool,
    next_event_time: *mut f64,
) -> Fmi3Status {
    with(c, |i| {
        if i.mode != Mode::Event {
            return i.error("fmi3UpdateDiscreteStates outside Event Mode");
        }
        // A road jump set in Event Mode applies as it is set: nothing is left to update.
        for p in [
            need_update,
            terminate,
            nominals_changed,
            values_changed,
            next_event_time_defined,
        ] {
            if let Some(p) = p.as_mut() {
                *p = false;
            }
        }
        if let Some(t) = next_event_time.as_mut() {
            *t = 0.0;
        }
        Status::Ok
    })
}

/// # Safety
/// `c` as fmi3Terminate takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(c: Fmi3Instance) -> Fmi3Status {
    with(c, |i| i.terminate())
}

/// # Safety
/// `c` as fmi3Reset takes it.
#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(c: Fmi3Instance) -> Fmi3Status {
    with(c, |i| i.reset())
}

/// # Safety
/// The arguments as fmi3GetFloat64 takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    c: Fmi3Instance,
    vr: *const ValueReference,
    nvr: usize,
    values: *mut f64,
    n_values: usize,
) -> Fmi3Status {
    with(c, |i| {
        if n_values != nvr {
            return i.error(&format!(
                "fmi3GetFloat64: {n_values} values for {nvr} scalars (this FMU has no arrays)"
            ));
        }
        match (slice(vr, nvr), slice_mut(values, nvr)) {
            (Some(vr), Some(out)) => i.get(vr, out, true),
            _ => i.error("fmi3GetFloat64: a null array"),
        }
    })
}

/// # Safety
/// The arguments as fmi3SetFloat64 takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    c: Fmi3Instance,
    vr: *const ValueReference,
    nvr: usize,
    values: *const f64,
    n_values: usize,
) -> Fmi3Status {
    with(c, |i| {
        if n_values != nvr {
            return i.error(&format!(
                "fmi3SetFloat64: {n_values} values for {nvr} scalars (this FMU has no arrays)"
            ));
        }
        match (slice(vr, nvr), slice(values, nvr)) {
            (Some(vr), Some(v)) => i.set(vr, v, true),
            _ => i.error("fmi3SetFloat64: a null array"),
        }
    })
}

/// A typed access to variables this FMU does not have.
fn none_of(i: &mut Instance, kind: &str, vr: *const ValueReference, nvr: usize) -> Status {
    if nvr == 0 {
        return Status::Ok;
    }
    // SAFETY: the importer passes nvr value references.
    let first = unsafe { slice(vr, nvr) }.and_then(|v| v.first().copied());
    i.error(&format!(
        "no {kind} variable has value reference {}: every variable of this FMU is Float64",
        first.map_or("?".into(), |v| v.to_string())
    ))
}

/// Getters and setters of the types this FMU has no variable of.
macro_rules! no_variables {
    ($($get:ident, $set:ident, $t:ty, $kind:literal;)*) => {$(
        /// # Safety
        /// The arguments as the standard's function of this name takes them.
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            c: Fmi3Instance,
            vr: *const ValueReference,
            nvr: usize,
            _values: *mut $t,
            _n_values: usize,
        ) -> Fmi3Status {
            with(c, |i| none_of(i, $kind, vr, nvr))
        }

        /// # Safety
        /// The arguments as the standard's function of this name takes them.
        #[no_mangle]
        pub unsafe extern "C" fn $set(
            c: Fmi3Instance,
            vr: *const ValueReference,
            nvr: usize,
            _values: *const $t,
            _n_values: usize,
        ) -> Fmi3Status {
            with(c, |i| none_of(i, $kind, vr, nvr))
        }
    )*};
}

no_variables! {
    fmi3GetFloat32, fmi3SetFloat32, f32, "Float32";
    fmi3GetInt8, fmi3SetInt8, i8, "Int8";
    fmi3GetUInt8, fmi3SetUInt8, u8, "UInt8";
    fmi3GetInt16, fmi3SetInt16, i16, "Int16";
    fmi3GetUInt16, fmi3SetUInt16, u16, "UInt16";
    fmi3GetInt32, fmi3SetInt32, i32, "Int32";
    fmi3GetUInt32, fmi3SetUInt32, u32, "UInt32";
    fmi3GetInt64, fmi3SetInt64, i64, "Int64";
    fmi3GetUInt64, fmi3SetUInt64, u64, "UInt64";
    fmi3GetBoolean, fmi3SetBoolean, bool, "Boolean";
    fmi3GetString, fmi3SetString, *const c_char, "String";
}

/// # Safety
/// The arguments as fmi3GetBinary takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    c: Fmi3Instance,
    vr: *const ValueReference,
    nvr: usize,
    _sizes: *mut usize,
    _values: *mut *const u8,
    _n_values: usize,
) -> Fmi3Status {
    with(c, |i| none_of(i, "Binary", vr, nvr))
}

/// # Safety
/// The arguments as fmi3SetBinary takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    c: Fmi3Instance,
    vr: *const ValueReference,
    nvr: usize,
    _sizes: *const usize,
    _values: *const *const u8,
    _n_values: usize,
) -> Fmi3Status {
    with(c, |i| none_of(i, "Binary", vr, nvr))
}

/// # Safety
/// The arguments as fmi3GetClock takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetClock(
    c: Fmi3Instance,
    vr: *const ValueReference,
    nvr: usize,
    _values: *mut bool,
) -> Fmi3Status {
    with(c, |i| none_of(i, "Clock", vr, nvr))
}

/// # Safety
/// The arguments as fmi3SetClock takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetClock(
    c: Fmi3Instance,
    vr: *const ValueReference,
    nvr: usize,
    _values: *const bool,
) -> Fmi3Status {
    with(c, |i| none_of(i, "Clock", vr, nvr))
}

/// # Safety
/// The arguments as fmi3GetNumberOfVariableDependencies takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
    c: Fmi3Instance,
    _vr: ValueReference,
    _n: *mut usize,
) -> Fmi3Status {
    with(c, |i| {
        i.error("variable dependencies are not given (each output depends on every input)")
    })
}

/// # Safety
/// The arguments as fmi3GetVariableDependencies takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetVariableDependencies(
    c: Fmi3Instance,
    _dependent: ValueReference,
    _element_indices_of_dependent: *mut usize,
    _independents: *mut ValueReference,
    _element_indices_of_independents: *mut usize,
    _dependency_kinds: *mut c_int,
    _n: usize,
) -> Fmi3Status {
    with(c, |i| {
        i.error("variable dependencies are not given (each output depends on every input)")
    })
}

/// # Safety
/// The arguments as fmi3GetFMUState takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(c: Fmi3Instance, state: *mut FmuState) -> Fmi3Status {
    with(c, |i| {
        if state.is_null() {
            return i.error("fmi3GetFMUState: a null pointer");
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
/// The arguments as fmi3SetFMUState takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(c: Fmi3Instance, state: FmuState) -> Fmi3Status {
    with(c, |i| match (state as *const Saved).as_ref() {
        Some(s) => match i.restore(s) {
            Ok(()) => Status::Ok,
            Err(e) => i.error(&e),
        },
        None => i.error("fmi3SetFMUState: a null state"),
    })
}

/// # Safety
/// The arguments as fmi3FreeFMUState takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(c: Fmi3Instance, state: *mut FmuState) -> Fmi3Status {
    with(c, |_| {
        if !state.is_null() && !(*state).is_null() {
            drop(Box::from_raw(*state as *mut Saved));
            *state = std::ptr::null_mut();
        }
        Status::Ok
    })
}

/// # Safety
/// The arguments as fmi3SerializedFMUStateSize takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    c: Fmi3Instance,
    state: FmuState,
    size: *mut usize,
) -> Fmi3Status {
    with(c, |i| {
        match ((state as *const Saved).as_ref(), size.as_mut()) {
            (Some(s), Some(size)) => {
                *size = i.serialize(s).len();
                Status::Ok
            }
            _ => i.error("fmi3SerializedFMUStateSize: a null pointer"),
        }
    })
}

/// # Safety
/// The arguments as fmi3SerializeFMUState takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    c: Fmi3Instance,
    state: FmuState,
    bytes: *mut u8,
    size: usize,
) -> Fmi3Status {
    with(c, |i| match (state as *const Saved).as_ref() {
        Some(s) => {
            let b = i.serialize(s);
            if b.len() != size || bytes.is_null() {
                return i.error(&format!(
                    "fmi3SerializeFMUState: {size} bytes given; the state takes {}",
                    b.len()
                ));
            }
            std::ptr::copy_nonoverlapping(b.as_ptr(), bytes, size);
            Status::Ok
        }
        None => i.error("fmi3SerializeFMUState: a null state"),
    })
}

/// # Safety
/// The arguments as fmi3DeserializeFMUState takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    c: Fmi3Instance,
    bytes: *const u8,
    size: usize,
    state: *mut FmuState,
) -> Fmi3Status {
    with(c, |i| {
        let (Some(b), false) = (slice(bytes, size), state.is_null()) else {
            return i.error("fmi3DeserializeFMUState: a null pointer");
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

/// Functions of interfaces and capabilities this FMU does not provide: an error saying so.
macro_rules! not_provided {
    ($($name:ident($($arg:ident: $t:ty),*) => $why:literal;)*) => {$(
        /// # Safety
        /// The arguments as the standard's function of this name takes them.
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi3Instance, $($arg: $t),*) -> Fmi3Status {
            $(let _ = $arg;)*
            with(c, |i| i.error(concat!(stringify!($name), ": ", $why)))
        }
    )*};
}

not_provided! {
    fmi3GetDirectionalDerivative(unknowns: *const ValueReference, n_unknowns: usize, knowns: *const ValueReference, n_knowns: usize, seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize) => "directional derivatives are not provided";
    fmi3GetAdjointDerivative(unknowns: *const ValueReference, n_unknowns: usize, knowns: *const ValueReference, n_knowns: usize, seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize) => "adjoint derivatives are not provided";
    fmi3EnterConfigurationMode() => "this FMU has no structural parameters";
    fmi3ExitConfigurationMode() => "this FMU has no structural parameters";
    fmi3GetIntervalDecimal(vr: *const ValueReference, nvr: usize, intervals: *mut f64, qualifiers: *mut c_int) => "this FMU has no clocks";
    fmi3GetIntervalFraction(vr: *const ValueReference, nvr: usize, counters: *mut u64, resolutions: *mut u64, qualifiers: *mut c_int) => "this FMU has no clocks";
    fmi3GetShiftDecimal(vr: *const ValueReference, nvr: usize, shifts: *mut f64) => "this FMU has no clocks";
    fmi3GetShiftFraction(vr: *const ValueReference, nvr: usize, counters: *mut u64, resolutions: *mut u64) => "this FMU has no clocks";
    fmi3SetIntervalDecimal(vr: *const ValueReference, nvr: usize, intervals: *const f64) => "this FMU has no clocks";
    fmi3SetIntervalFraction(vr: *const ValueReference, nvr: usize, counters: *const u64, resolutions: *const u64) => "this FMU has no clocks";
    fmi3SetShiftDecimal(vr: *const ValueReference, nvr: usize, shifts: *const f64) => "this FMU has no clocks";
    fmi3SetShiftFraction(vr: *const ValueReference, nvr: usize, counters: *const u64, resolutions: *const u64) => "this FMU has no clocks";
    fmi3EvaluateDiscreteStates() => "this FMU has no discrete states";
    fmi3EnterContinuousTimeMode() => "this FMU is for co-simulation only";
    fmi3CompletedIntegratorStep(no_set_state: bool, enter_event_mode: *mut bool, terminate: *mut bool) => "this FMU is for co-simulation only";
    fmi3SetTime(time: f64) => "this FMU is for co-simulation only";
    fmi3SetContinuousStates(x: *const f64, n: usize) => "this FMU is for co-simulation only";
    fmi3GetContinuousStateDerivatives(dx: *mut f64, n: usize) => "this FMU is for co-simulation only";
    fmi3GetEventIndicators(z: *mut f64, n: usize) => "this FMU is for co-simulation only";
    fmi3GetContinuousStates(x: *mut f64, n: usize) => "this FMU is for co-simulation only";
    fmi3GetNominalsOfContinuousStates(x: *mut f64, n: usize) => "this FMU is for co-simulation only";
    fmi3GetNumberOfEventIndicators(n: *mut usize) => "this FMU is for co-simulation only";
    fmi3GetNumberOfContinuousStates(n: *mut usize) => "this FMU is for co-simulation only";
    fmi3GetOutputDerivatives(vr: *const ValueReference, nvr: usize, orders: *const c_int, values: *mut f64, n_values: usize) => "output derivatives are not provided (maxOutputDerivativeOrder is 0)";
    fmi3ActivateModelPartition(clock: ValueReference, time: f64) => "this FMU is for co-simulation only";
}

/// # Safety
/// The arguments as fmi3DoStep takes them.
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    c: Fmi3Instance,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    with(c, |i| {
        let s = i.do_step(current_communication_point, communication_step_size);
        for p in [event_handling_needed, terminate_simulation, early_return] {
            if let Some(p) = p.as_mut() {
                *p = false;
            }
        }
        if let Some(t) = last_successful_time.as_mut() {
            *t = i.start_time + i.sim.as_ref().map_or(0.0, |s| s.time_s());
        }
        s
    })
}
