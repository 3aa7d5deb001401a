//! Wishbone as an FMU: the FMI 2.0 and FMI 3.0 co-simulation functions (one shared library
//! exports both sets; their names differ) over the library's co-simulation core,
//! `wishbone::experiment::cosim`. `wishbone fmu SCENE --out X.fmu` packs this library with the
//! scene, its files and a model description.
//!
//! The C layer is ours, written from the standard's headers (fmi2Functions.h,
//! fmi3Functions.h): the types are declared in Rust in [`fmi2`] and [`fmi3`]. Every exported
//! function catches panics (`catch_unwind`) and reports them as an error status with the
//! message through the logger, so nothing unwinds into the importing tool. Instances share no
//! state: two in one process step independently.

use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use wishbone::experiment::cosim::{Causality, CoSim, Interface, Variability};
use wishbone::output::fmu::{Manifest, MANIFEST};

pub mod fmi2;
pub mod fmi3;

/// A status common to both versions (FMI 2's and 3's first five codes are the same).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

/// Where an instance is in FMI's state machine (the co-simulation part).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Instantiated,
    Initialization,
    Step,
    /// FMI 3's Event Mode (an importer that asked for it).
    Event,
    Terminated,
    /// After an error: only a state set back, a reset or freeing.
    Error,
}

/// How an instance reports: the importer's callback and what it asked to see.
enum Logger {
    V2 {
        cb: Option<fmi2::CallbackLogger>,
        env: *mut c_void,
        name: CString,
    },
    V3 {
        cb: Option<fmi3::LogMessageCallback>,
        env: *mut c_void,
    },
}

impl Logger {
    /// Log `msg` with `status` when `on` (and its category is among `categories`, or they are
    /// empty).
    fn log(&self, on: bool, categories: &[String], status: Status, msg: &str) {
        if !on {
            return;
        }
        let category = match status {
            Status::Ok => "logAll",
            Status::Warning => "logStatusWarning",
            Status::Discard => "logStatusDiscard",
            Status::Error => "logStatusError",
            Status::Fatal => "logStatusFatal",
        };
        if !categories.is_empty() && !categories.iter().any(|c| c == category) {
            return;
        }
        let cat = CString::new(category).expect("no NUL");
        let m = CString::new(msg.replace('\0', " ")).expect("NULs replaced");
        match self {
            Logger::V2 {
                cb: Some(cb),
                env,
                name,
            } => {
                // The message is the format itself, its '%' doubled: an importer in C formats
                // it to the message, one in Python (ctypes cannot read variadic arguments)
                // reads it as it is.
                let f =
                    CString::new(msg.replace('\0', " ").replace('%', "%%")).expect("NULs replaced");
                // SAFETY: the importer's fmi2CallbackLogger, with a format that takes no
                // arguments.
                unsafe { cb(*env, name.as_ptr(), status as i32, cat.as_ptr(), f.as_ptr()) }
            }
            Logger::V3 { cb: Some(cb), env } => {
                // SAFETY: the importer's fmi3LogMessageCallback.
                unsafe { cb(*env, status as i32, cat.as_ptr(), m.as_ptr()) }
            }
            _ => {}
        }
    }
}

/// A saved state (FMI's FMU state): the co-simulation and the instance's start time.
pub struct Saved {
    sim: CoSim,
    start_time: f64,
}

/// One instance of the FMU.
pub struct Instance {
    logger: Logger,
    logging_on: bool,
    /// Categories to log (empty: all).
    categories: Vec<String>,
    iface: Arc<Interface>,
    mode: Mode,
    /// Inputs and parameters as set (in the interface's order), before the plant is built.
    inputs: Vec<f64>,
    params: Vec<f64>,
    /// The co-simulation, once built (at the end of initialisation, or when an output is read
    /// during it), and the inputs and parameters it was built with.
    sim: Option<CoSim>,
    built_with: Option<(Vec<f64>, Vec<f64>)>,
    /// The master's time at the start, s (the library's t = 0).
    start_time: f64,
    /// FMI 3.0: the importer asked for Event Mode (initialisation ends in it).
    event_mode: bool,
}

/// The panic hook, once per library: a panic's message is kept for the logger instead of
/// printed into the importing tool's stderr.
fn quiet_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let msg = info.to_string();
            PANIC.with(|p| *p.borrow_mut() = Some(msg));
        }));
    });
}

thread_local! {
    static PANIC: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Run `f`, turning a panic into `on_panic` (after logging it when `inst` is known).
fn guard<T>(inst: Option<*mut Instance>, on_panic: T, f: impl FnOnce() -> T) -> T {
    quiet_panics();
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(_) => {
            let msg = PANIC
                .with(|p| p.borrow_mut().take())
                .unwrap_or_else(|| "a panic".into());
            if let Some(i) = inst.filter(|p| !p.is_null()) {
                // SAFETY: a non-null instance pointer comes from our instantiate.
                let i = unsafe { &mut *i };
                i.mode = Mode::Error;
                i.log(
                    Status::Error,
                    &format!("internal error (please report it): {msg}"),
                );
            }
            on_panic
        }
    }
}

/// The file path of a `file:` URI (FMI 2.0's resource location), percent-decoded.
pub(crate) fn uri_path(uri: &str) -> Option<PathBuf> {
    let rest = uri
        .strip_prefix("file://")
        .or_else(|| uri.strip_prefix("file:"))?;
    let rest = rest.strip_prefix("localhost").unwrap_or(rest);
    if !rest.starts_with('/') {
        return None;
    }
    let b = rest.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let Ok(v) = u8::from_str_radix(std::str::from_utf8(&b[i + 1..i + 3]).ok()?, 16) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

/// The manifest and interface of the FMU whose resources are at `resources`.
pub(crate) fn load(resources: &Path) -> Result<Interface, String> {
    let mp = resources.join(MANIFEST);
    let text = std::fs::read_to_string(&mp)
        .map_err(|e| format!("{}: cannot read the FMU's manifest: {e}", mp.display()))?;
    let m: Manifest = toml::from_str(&text).map_err(|e| format!("{}: {e}", mp.display()))?;
    let iface = Interface::load(&resources.join(&m.scene), Some(&m.case), &m.sets)
        .map_err(|e| e.to_string())?;
    if iface.token != m.token {
        return Err(format!(
            "the FMU's scene reads as another interface ({}) than the one it was written with \
             ({}): the library is from another version of wishbone than the FMU",
            iface.token, m.token
        ));
    }
    Ok(iface)
}

/// A C string argument, or None for a null pointer.
///
/// # Safety
/// `p` is null or points to a NUL-terminated string.
pub(crate) unsafe fn text(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        Some(CStr::from_ptr(p).to_string_lossy().into_owned())
    }
}

impl Instance {
    fn new(logger: Logger, logging_on: bool, iface: Interface) -> Instance {
        let (inputs, params) = iface.starts();
        Instance {
            logger,
            logging_on,
            categories: Vec::new(),
            iface: Arc::new(iface),
            mode: Mode::Instantiated,
            inputs,
            params,
            sim: None,
            built_with: None,
            start_time: 0.0,
            event_mode: false,
        }
    }

    /// Log `msg` with `status` when logging is on (and its category is asked for).
    fn log(&self, status: Status, msg: &str) {
        self.logger
            .log(self.logging_on, &self.categories, status, msg);
    }

    /// An error: logged, and the status to return.
    fn error(&self, msg: &str) -> Status {
        self.log(Status::Error, msg);
        Status::Error
    }

    fn set_logging(&mut self, on: bool, categories: Vec<String>) -> Status {
        self.logging_on = on;
        self.categories = categories;
        Status::Ok
    }

    fn enter_initialization(&mut self, start_time: f64) -> Status {
        if self.mode != Mode::Instantiated {
            return self.error(&format!(
                "initialisation entered in {:?} mode (only after instantiation or a reset)",
                self.mode
            ));
        }
        if !start_time.is_finite() {
            return self.error(&format!("start time {start_time}: not finite"));
        }
        self.start_time = start_time;
        self.mode = Mode::Initialization;
        Status::Ok
    }

    /// The co-simulation with the inputs and parameters set so far.
    fn build(&mut self) -> Result<(), String> {
        let want = (self.params.clone(), self.inputs.clone());
        if self.sim.is_some() && self.built_with.as_ref() == Some(&want) {
            return Ok(());
        }
        self.sim = Some(CoSim::start(
            self.iface.clone(),
            &self.params,
            &self.inputs,
        )?);
        self.built_with = Some(want);
        Ok(())
    }

    fn exit_initialization(&mut self, event_mode: bool) -> Status {
        if self.mode != Mode::Initialization {
            return self.error(&format!(
                "initialisation left in {:?} mode (enter it first)",
                self.mode
            ));
        }
        if let Err(e) = self.build() {
            self.mode = Mode::Error;
            return self.error(&format!("the plant cannot be built: {e}"));
        }
        self.mode = if event_mode { Mode::Event } else { Mode::Step };
        Status::Ok
    }

    fn terminate(&mut self) -> Status {
        self.mode = Mode::Terminated;
        Status::Ok
    }

    fn reset(&mut self) -> Status {
        let (inputs, params) = self.iface.starts();
        self.inputs = inputs;
        self.params = params;
        self.sim = None;
        self.built_with = None;
        self.start_time = 0.0;
        self.mode = Mode::Instantiated;
        Status::Ok
    }

    /// Read `vr` into `out` (value reference 0 is time under FMI 3.0).
    fn get(&mut self, vrs: &[u32], out: &mut [f64], time_vr: bool) -> Status {
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            match self.get_one(*vr, time_vr) {
                Ok(v) => *o = v,
                Err(e) => return self.error(&e),
            }
        }
        Status::Ok
    }

    fn get_one(&mut self, vr: u32, time_vr: bool) -> Result<f64, String> {
        if time_vr && vr == 0 {
            return Ok(self.start_time + self.sim.as_ref().map_or(0.0, |s| s.time_s()));
        }
        let v = self
            .iface
            .variable(vr)
            .ok_or_else(|| format!("no variable has value reference {vr}"))?;
        match v.causality {
            Causality::Output => {
                if self.mode == Mode::Instantiated {
                    return Err(format!(
                        "{} is an output: it has a value from initialisation on",
                        v.name
                    ));
                }
                if self.sim.is_none() || matches!(self.mode, Mode::Initialization) {
                    self.build()?;
                }
                self.sim.as_mut().expect("built").get(vr)
            }
            _ => match &mut self.sim {
                Some(sim) if !matches!(self.mode, Mode::Instantiated | Mode::Initialization) => {
                    sim.get(vr)
                }
                _ => {
                    let i = vr as usize - 1;
                    let first = self.iface.n_outputs;
                    let np = self.inputs.len();
                    Ok(if i < first + np {
                        self.inputs[i - first]
                    } else {
                        self.params[i - first - np]
                    })
                }
            },
        }
    }

    fn set(&mut self, vrs: &[u32], values: &[f64], time_vr: bool) -> Status {
        for (vr, x) in vrs.iter().zip(values) {
            if let Err(e) = self.set_one(*vr, *x, time_vr) {
                return self.error(&e);
            }
        }
        Status::Ok
    }

    fn set_one(&mut self, vr: u32, x: f64, time_vr: bool) -> Result<(), String> {
        if time_vr && vr == 0 {
            return Err("time is the independent variable: it cannot be set".into());
        }
        let v = self
            .iface
            .variable(vr)
            .ok_or_else(|| format!("no variable has value reference {vr}"))?;
        if !x.is_finite() {
            return Err(format!("{} = {x}: not a finite number", v.name));
        }
        match self.mode {
            Mode::Instantiated | Mode::Initialization => {
                let i = vr as usize - 1;
                let first = self.iface.n_outputs;
                let np = self.inputs.len();
                match v.causality {
                    Causality::Output => Err(format!("{} is an output: it cannot be set", v.name)),
                    Causality::Input => {
                        self.inputs[i - first] = x;
                        Ok(())
                    }
                    Causality::Parameter => {
                        self.params[i - first - np] = x;
                        Ok(())
                    }
                }
            }
            Mode::Step | Mode::Event => {
                if v.causality == Causality::Parameter && v.variability == Variability::Fixed {
                    return Err(format!(
                        "{} is a fixed parameter: set it before initialisation ends (it \
                         rebuilds the plant and its static position)",
                        v.name
                    ));
                }
                self.sim.as_mut().expect("built in step mode").set(vr, x)
            }
            Mode::Terminated | Mode::Error => Err(format!(
                "{} set in {:?} mode (reset the instance or set a state back)",
                v.name, self.mode
            )),
        }
    }

    fn do_step(&mut self, t: f64, h: f64) -> Status {
        if self.mode != Mode::Step {
            return self.error(&format!(
                "a step asked for in {:?} mode (step mode is after initialisation)",
                self.mode
            ));
        }
        let sim = self.sim.as_mut().expect("built in step mode");
        match sim.do_step(t - self.start_time, h) {
            Ok(()) => Status::Ok,
            Err(e) => {
                let diverged = e.starts_with("diverged");
                let s = self.error(&e);
                if diverged {
                    self.mode = Mode::Error;
                }
                s
            }
        }
    }

    fn save(&mut self) -> Result<Box<Saved>, String> {
        match (&self.sim, self.mode) {
            (Some(sim), Mode::Step | Mode::Event | Mode::Error | Mode::Terminated) => {
                Ok(Box::new(Saved {
                    sim: sim.save()?,
                    start_time: self.start_time,
                }))
            }
            _ => Err(format!(
                "a state asked for in {:?} mode: states exist from the end of initialisation",
                self.mode
            )),
        }
    }

    fn restore(&mut self, s: &Saved) -> Result<(), String> {
        if matches!(self.mode, Mode::Instantiated | Mode::Initialization) {
            return Err(format!(
                "a state set in {:?} mode: states are set from the end of initialisation",
                self.mode
            ));
        }
        self.sim = Some(s.sim.save()?);
        self.start_time = s.start_time;
        self.mode = Mode::Step;
        Ok(())
    }

    fn serialize(&self, s: &Saved) -> Vec<u8> {
        let mut b = s.start_time.to_le_bytes().to_vec();
        b.extend(s.sim.serialize());
        b
    }

    fn deserialize(&self, bytes: &[u8]) -> Result<Box<Saved>, String> {
        if bytes.len() < 8 {
            return Err("a serialised state cut short".into());
        }
        let start_time = f64::from_le_bytes(bytes[..8].try_into().expect("eight bytes"));
        let sim = CoSim::deserialize(self.iface.clone(), &bytes[8..])?;
        Ok(Box::new(Saved { sim, start_time }))
    }
}

/// Write `msg` into the C buffer `out` of `len` bytes (cut short, NUL-terminated).
///
/// # Safety
/// `out` is null or points to `len` writable bytes.
unsafe fn write_text(msg: &str, out: *mut c_char, len: usize) {
    if out.is_null() || len == 0 {
        return;
    }
    let b = msg.as_bytes();
    let n = b.len().min(len - 1);
    std::ptr::copy_nonoverlapping(b.as_ptr(), out.cast::<u8>(), n);
    *out.add(n) = 0;
}

/// The interface token this library reads from the FMU resources at `resources` (a folder),
/// written into `out` (`len` bytes); 0 on success, else 1 with the error written instead.
/// `wishbone fmu` asks it to check that the library and the executable agree.
///
/// # Safety
/// `resources` is a NUL-terminated path; `out` points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn wishbone_fmu_token(
    resources: *const c_char,
    out: *mut c_char,
    len: usize,
) -> i32 {
    guard(None, 2, || {
        let Some(dir) = text(resources) else {
            write_text("no folder given", out, len);
            return 1;
        };
        match load(Path::new(&dir)) {
            Ok(iface) => {
                write_text(&iface.token, out, len);
                0
            }
            Err(e) => {
                write_text(&e, out, len);
                1
            }
        }
    })
}
