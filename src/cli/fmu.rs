//! `wishbone fmu`: a case of a scene as a co-simulation FMU (FMI 2.0 or 3.0) for Simulink,
//! Modelica tools, fmpy and co-simulation rigs.

use std::ffi::{c_char, CStr, CString};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use wishbone::experiment::cosim::{Causality, Interface};
use wishbone::output::fmu::{self, Fmi, Manifest};
use wishbone::{Error, Result};

/// The shared library that exports the FMI functions, as cargo names it.
pub const LIBRARY: &str = "libwishbone_fmu.so";
/// The environment variable that names the library.
pub const LIBRARY_ENV: &str = "WISHBONE_FMU_LIB";

/// Write a case of a scene as a co-simulation FMU: the road height (and rate) under each wheel
/// and each actuator's force in, every signal out under its CSV name, the model's numbers as
/// fixed and the controller's gains as tunable parameters, the scene's dt as the internal step
/// (a communication step is any multiple of it). The scene and every file it reads go into the
/// FMU's resources/, so it runs with nothing beside it. FMI 2.0 by default (every importer
/// takes it); --fmi 3 for FMI 3.0. The library (libwishbone_fmu.so, built by `cargo build
/// --release -p wishbone-fmu`) is found with --lib, else $WISHBONE_FMU_LIB, else beside this
/// executable.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wishbone fmu scenes/seed002_wishbone_bump.toml --out out/corner.fmu\n  wishbone fmu scenes/seed002_wishbone_bump.toml --case active --fmi 3 --out out/corner3.fmu\n  wishbone fmu scenes/car_bump_one_side.toml --out out/car.fmu"
)]
pub struct Args {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Where to write the FMU.
    #[arg(long, value_name = "FILE.fmu")]
    out: PathBuf,
    /// FMI version: 2 (2.0, the default) or 3 (3.0).
    #[arg(long, default_value = "2", value_parser = ["2", "3"])]
    fmi: String,
    /// The case to export (default the first).
    #[arg(long)]
    case: Option<String>,
    #[command(flatten)]
    set: super::SetArgs,
    /// The FMI library to put in the FMU (default: $WISHBONE_FMU_LIB, else libwishbone_fmu.so
    /// beside this executable).
    #[arg(long, value_name = "FILE.so")]
    lib: Option<PathBuf>,
}

/// The library: `--lib`, else the environment's, else the one beside this executable; the
/// error says how to build it.
fn library(arg: Option<&Path>) -> Result<PathBuf> {
    let (path, from) = match (arg, std::env::var_os(LIBRARY_ENV)) {
        (Some(p), _) => (p.to_path_buf(), "--lib".to_string()),
        (None, Some(p)) => (PathBuf::from(p), format!("${LIBRARY_ENV}")),
        (None, None) => {
            let exe = std::env::current_exe()
                .map_err(|e| Error::usage(format!("cannot find this executable: {e}")))?;
            let dir = exe.parent().unwrap_or(Path::new("."));
            (dir.join(LIBRARY), "beside wishbone".to_string())
        }
    };
    if !path.is_file() {
        return Err(Error::usage(format!(
            "{}: no FMU library there ({from}); build it with `cargo build --release -p \
             wishbone-fmu` (it lands beside the wishbone executable), or name one with --lib or \
             ${LIBRARY_ENV}",
            path.display()
        )));
    }
    Ok(path)
}

/// The common folder of `files` (resolved paths).
fn common_root(files: &[PathBuf]) -> PathBuf {
    let mut root = files[0].parent().map(Path::to_path_buf).unwrap_or_default();
    for f in &files[1..] {
        while !f.starts_with(&root) {
            if !root.pop() {
                break;
            }
        }
    }
    root
}

/// Ask the library what interface it reads from `resources`: its token, or its error.
fn library_token(lib: &Path, resources: &Path) -> Result<String> {
    let bad = |m: String| Error::usage(format!("{}: {m}", lib.display()));
    let cpath = CString::new(lib.as_os_str().as_encoded_bytes()).map_err(|e| bad(e.to_string()))?;
    // SAFETY: dlopen/dlsym/dlerror with valid C strings; the symbol's type is the one the
    // library (fmu/src/lib.rs) exports; the handle stays open for the process's life.
    unsafe {
        let h = libc::dlopen(cpath.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
        if h.is_null() {
            let e = libc::dlerror();
            let why = if e.is_null() {
                "unknown".into()
            } else {
                CStr::from_ptr(e).to_string_lossy().into_owned()
            };
            return Err(bad(format!("cannot load it: {why}")));
        }
        for f in ["fmi2DoStep", "fmi3DoStep"] {
            let name = CString::new(f).expect("no NUL");
            if libc::dlsym(h, name.as_ptr()).is_null() {
                return Err(bad(format!(
                    "it exports no {f}: not a Wishbone FMU library"
                )));
            }
        }
        let name = CString::new("wishbone_fmu_token").expect("no NUL");
        let sym = libc::dlsym(h, name.as_ptr());
        if sym.is_null() {
            return Err(bad("it exports no wishbone_fmu_token: not a Wishbone FMU library \
                            (or one too old); rebuild it with `cargo build --release -p wishbone-fmu`"
                .into()));
        }
        type Token = unsafe extern "C" fn(*const c_char, *mut c_char, usize) -> i32;
        let f: Token = std::mem::transmute::<*mut libc::c_void, Token>(sym);
        let dir = CString::new(resources.as_os_str().as_encoded_bytes())
            .map_err(|e| bad(e.to_string()))?;
        let mut buf = vec![0u8; 4096];
        let rc = f(dir.as_ptr(), buf.as_mut_ptr().cast(), buf.len());
        let text = CStr::from_bytes_until_nul(&buf)
            .map(|c| c.to_string_lossy().into_owned())
            .unwrap_or_default();
        if rc != 0 {
            return Err(bad(format!("it cannot load the FMU's scene: {text}")));
        }
        Ok(text)
    }
}

pub fn run(a: Args) -> Result<ExitCode> {
    super::check_outputs(std::iter::once(&a.out), false)?;
    let fmi = if a.fmi == "3" { Fmi::V3 } else { Fmi::V2 };
    let lib = library(a.lib.as_deref())?;
    let mark = wishbone::inputs::reads();
    let iface = Interface::load(&a.scene, a.case.as_deref(), &a.set.sets)?;
    let files = wishbone::inputs::reads_since(mark);
    if files.is_empty() {
        return Err(Error::usage(format!("{}: read no file", a.scene.display())));
    }
    // The scene's tree: every file it read, under their common folder, and the manifest.
    let root = common_root(&files);
    let scene_abs = std::fs::canonicalize(&a.scene).map_err(|e| Error::output(&a.scene, e))?;
    let rel = |p: &Path| -> String {
        p.strip_prefix(&root)
            .unwrap_or(p)
            .iter()
            .map(|s| s.to_string_lossy())
            .collect::<Vec<_>>()
            .join("/")
    };
    let manifest = Manifest {
        scene: rel(&scene_abs),
        case: iface.case.clone(),
        sets: a.set.sets.clone(),
        token: iface.token.clone(),
    };
    let mut resources: Vec<(String, Vec<u8>)> = Vec::new();
    for f in &files {
        let bytes = std::fs::read(f).map_err(|e| Error::output(f, e))?;
        resources.push((rel(f), bytes));
    }
    let text = toml::to_string(&manifest).map_err(|e| Error::usage(e.to_string()))?;
    resources.push((fmu::MANIFEST.to_string(), text.into_bytes()));
    // Unpacked alone, the resources must give the same interface, reading nothing outside
    // them, here and in the library.
    let tmp = tempfile::tempdir().map_err(|e| Error::output(Path::new("a temporary folder"), e))?;
    let dir = tmp.path().join("resources");
    for (name, bytes) in &resources {
        let p = dir.join(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).map_err(|e| Error::output(parent, e))?;
        }
        std::fs::write(&p, bytes).map_err(|e| Error::output(&p, e))?;
    }
    let here = std::fs::canonicalize(&dir).map_err(|e| Error::output(&dir, e))?;
    let mark = wishbone::inputs::reads();
    let again = Interface::load(
        &dir.join(&manifest.scene),
        Some(&manifest.case),
        &manifest.sets,
    )?;
    if let Some(out) = wishbone::inputs::reads_since(mark)
        .iter()
        .find(|p| !p.starts_with(&here))
    {
        return Err(Error::usage(format!(
            "{}: the scene reads {} by a path outside its own tree (an absolute path?): an FMU \
             carries the files it reads; name it relative to the scene",
            a.scene.display(),
            out.display()
        )));
    }
    if again.token != iface.token {
        return Err(Error::usage(format!(
            "{}: the scene's files copied into the FMU give another interface",
            a.scene.display()
        )));
    }
    let theirs = library_token(&lib, &dir)?;
    if theirs != iface.token {
        return Err(Error::usage(format!(
            "{}: built from another version of wishbone (it reads this scene as token {theirs}, \
             this executable as {}): rebuild it with `cargo build --release -p wishbone-fmu`",
            lib.display(),
            iface.token
        )));
    }
    let library = std::fs::read(&lib).map_err(|e| Error::output(&lib, e))?;
    let id = fmu::model_identifier(&iface.name);
    fmu::write(&a.out, &iface, fmi, &id, &library, &resources)?;
    let count = |c| iface.of_causality(c).count();
    say!(
        "{}: FMI {} co-simulation FMU of '{}', case '{}' ({}): {} outputs, {} inputs, {} \
         parameters, internal step {} s; {} files in resources/",
        a.out.display(),
        if fmi == Fmi::V3 { "3.0" } else { "2.0" },
        iface.name,
        iface.case,
        iface.model,
        count(Causality::Output),
        count(Causality::Input),
        count(Causality::Parameter),
        iface.dt_s,
        resources.len()
    );
    Ok(ExitCode::SUCCESS)
}

/// The FMU library found as `wishbone fmu` finds it, if it is there.
pub fn find_library() -> Option<PathBuf> {
    library(None).ok()
}

/// The bench row of the FMU through its FMI 3.0 C functions: the library at `lib` loaded
/// (dlopen), the co-simulation benchmark's corner (`bench::cosim_scene`) instantiated from
/// resources of its own, and per 1 ms communication step fmi3SetFloat64 (the road),
/// fmi3DoStep and fmi3GetFloat64 (every output); 10 s, best of `reps` (at most 2). Its ratio
/// column is its time per step over `library_step_s` (the library loop's, measured beside it).
pub fn bench_library(
    lib: &Path,
    reps: usize,
    library_step_s: f64,
) -> Result<wishbone::experiment::bench::BenchResult> {
    use std::ffi::c_void;
    let tmp = tempfile::tempdir().map_err(|e| Error::usage(e.to_string()))?;
    let dir = tmp.path().join("resources");
    let scene = wishbone::experiment::bench::cosim_scene(&dir)?;
    let iface = Interface::load(&scene, None, &[])?;
    let manifest = Manifest {
        scene: "cosim_bench.toml".into(),
        case: iface.case.clone(),
        sets: vec![],
        token: iface.token.clone(),
    };
    let text = toml::to_string(&manifest).map_err(|e| Error::usage(e.to_string()))?;
    std::fs::write(dir.join(fmu::MANIFEST), text).map_err(|e| Error::output(&dir, e))?;
    let road = iface
        .variables
        .iter()
        .find(|v| v.name == "in.road_z_m")
        .map(|v| v.value_reference)
        .ok_or_else(|| Error::usage("bench: the corner has no road input"))?;
    let outs: Vec<u32> = (1..=iface.n_outputs as u32).collect();
    let bad = |m: String| Error::usage(format!("bench: {}: {m}", lib.display()));
    type Instantiate = unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        bool,
        bool,
        bool,
        bool,
        *const u32,
        usize,
        *mut c_void,
        *const c_void,
        *const c_void,
    ) -> *mut c_void;
    type Init = unsafe extern "C" fn(*mut c_void, bool, f64, f64, bool, f64) -> i32;
    type One = unsafe extern "C" fn(*mut c_void) -> i32;
    type Free = unsafe extern "C" fn(*mut c_void);
    type SetF = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64, usize) -> i32;
    type GetF = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64, usize) -> i32;
    type Step = unsafe extern "C" fn(
        *mut c_void,
        f64,
        f64,
        bool,
        *mut bool,
        *mut bool,
        *mut bool,
        *mut f64,
    ) -> i32;
    let cpath = CString::new(lib.as_os_str().as_encoded_bytes()).map_err(|e| bad(e.to_string()))?;
    // SAFETY: the FMI 3.0 functions, called with the standard's signatures and arguments;
    // the instance is freed before the library's handle is dropped (never: it stays open).
    unsafe {
        let h = libc::dlopen(cpath.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
        if h.is_null() {
            return Err(bad("cannot load it".into()));
        }
        let sym = |n: &str| -> Result<*mut c_void> {
            let c = CString::new(n).expect("no NUL");
            let p = libc::dlsym(h, c.as_ptr());
            if p.is_null() {
                Err(bad(format!("no {n}")))
            } else {
                Ok(p)
            }
        };
        let instantiate: Instantiate = std::mem::transmute(sym("fmi3InstantiateCoSimulation")?);
        let init: Init = std::mem::transmute(sym("fmi3EnterInitializationMode")?);
        let exit: One = std::mem::transmute(sym("fmi3ExitInitializationMode")?);
        let free: Free = std::mem::transmute(sym("fmi3FreeInstance")?);
        let set: SetF = std::mem::transmute(sym("fmi3SetFloat64")?);
        let get: GetF = std::mem::transmute(sym("fmi3GetFloat64")?);
        let step: Step = std::mem::transmute(sym("fmi3DoStep")?);
        let (name, token) = (
            CString::new("bench").expect("no NUL"),
            CString::new(iface.token.clone()).expect("no NUL"),
        );
        let res = CString::new(format!("{}/", dir.display())).map_err(|e| bad(e.to_string()))?;
        let (n, dt) = (10_000usize, iface.dt_s);
        let mut values = vec![0.0; outs.len()];
        let mut best = f64::INFINITY;
        for _ in 0..reps.clamp(1, 2) {
            let inst = instantiate(
                name.as_ptr(),
                token.as_ptr(),
                res.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                std::ptr::null(),
                std::ptr::null(),
            );
            if inst.is_null() {
                return Err(bad("fmi3InstantiateCoSimulation failed".into()));
            }
            if init(inst, false, 0.0, 0.0, false, 0.0) != 0 || exit(inst) != 0 {
                free(inst);
                return Err(bad("initialisation failed".into()));
            }
            let (mut a, mut b, mut c, mut last) = (false, false, false, 0.0);
            let t0 = std::time::Instant::now();
            for k in 0..n {
                let z = if k >= 1000 { 0.02 } else { 0.0 };
                let ok = set(inst, &road, 1, &z, 1) == 0
                    && step(
                        inst,
                        k as f64 * dt,
                        dt,
                        true,
                        &mut a,
                        &mut b,
                        &mut c,
                        &mut last,
                    ) == 0
                    && get(
                        inst,
                        outs.as_ptr(),
                        outs.len(),
                        values.as_mut_ptr(),
                        outs.len(),
                    ) == 0;
                if !ok {
                    free(inst);
                    return Err(bad(format!("a step failed at {} s", k as f64 * dt)));
                }
            }
            best = best.min(t0.elapsed().as_secs_f64());
            std::hint::black_box(&values);
            free(inst);
        }
        Ok(wishbone::experiment::bench::BenchResult {
            name: "fmu_corner_reference".into(),
            steps_per_s: n as f64 / best,
            run_10s_s: best,
            s_per_sim_s: best / 10.0,
            ratio_to_quarter_car_rk4: (best / n as f64) / library_step_s,
        })
    }
}
