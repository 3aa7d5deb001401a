//! `wishbone check`: validate a scene, a car file or a URDF and print a summary.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde_json::json;

use wishbone::experiment::simulate;
use wishbone::scene::Scene;
use wishbone::{Error, Result};

/// Validate a scene (.toml), a car file (.toml with front and rear corners), a URDF (.urdf) or
/// a tyre property file (.tir) and print a summary: a URDF's links, loops and static position,
/// a car's static position, a scene's cases, a tyre's stiffnesses and grip at its nominal load.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wishbone check scenes/seed000_fullcar.toml\n  wishbone check urdf/quarter_car_double_wishbone.urdf\n  wishbone check cars/passenger.toml --json\n  wishbone check tires/205_60R15_mf61.tir"
)]
pub struct Args {
    /// Scene or car file (TOML), URDF file, or tyre property file (.tir).
    file: PathBuf,
    /// Print the summary as JSON instead.
    #[arg(long)]
    json: bool,
}

/// Whether a TOML file is a car file (it names front and rear corners and has no [model]).
fn is_car_file(path: &Path) -> bool {
    let Ok(text) = wishbone::inputs::read_to_string(path) else {
        return false;
    };
    let Ok(t) = text.parse::<toml::Table>() else {
        return false;
    };
    t.contains_key("front") && t.contains_key("rear") && !t.contains_key("model")
}

pub fn run(a: Args) -> Result<ExitCode> {
    let file = a.file;
    let v = if file.extension().is_some_and(|e| e == "urdf") {
        urdf(&file, a.json)?
    } else if file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("tir"))
    {
        tire(&file, a.json)?
    } else if is_car_file(&file) {
        car(&file, a.json)?
    } else {
        scene(&file, a.json)?
    };
    if a.json {
        super::print_json(&v);
    }
    Ok(ExitCode::SUCCESS)
}

fn urdf(file: &Path, json: bool) -> Result<serde_json::Value> {
    let m = wishbone::model::urdf::load(file)?;
    // The static state, where the corner has a tyre and a spring.
    let eq = if m.tire.is_some() && m.coilover.is_some() && m.rig_chassis().is_some() {
        Some(
            wishbone::reduce::equivalent::equivalent(&m, wishbone::model::params::G)
                .map_err(|e| Error::usage(format!("{}: {e}", file.display())))?,
        )
    } else {
        None
    };
    // The file's links and joints; the rig the loader adds is named apart.
    let (file_links, file_joints) = m.written();
    let file_links: Vec<&str> = file_links.iter().map(|l| l.name.as_str()).collect();
    let file_joints = file_joints.len();
    let v = json!({
        "file": file,
        "kind": if m.free_chassis().is_some() { "car_urdf" } else { "corner_urdf" },
        "robot": m.name,
        "links": file_links,
        "joints": file_joints,
        "loader_rig": m.loader_rig,
        "loops": m.loops.len(),
        "dof": m.dof(),
        "tree_dof": m.tree_dof(),
        "tires": m.tires.len().max(usize::from(m.tire.is_some())),
        "antiroll_bars": m.antiroll_bars.len(),
        "elements": m.elements.len(),
        "mass_kg": m.links.iter().map(|l| l.mass).sum::<f64>(),
        "bushings": bushings_json(&m),
        "equivalent": eq,
    });
    if json {
        return Ok(v);
    }
    say!(
        "{}: ok: robot '{}', {} links ({}), {} joints{}, {} loop closures, {} DoF ({} in the tree)",
        file.display(),
        m.name,
        file_links.len(),
        file_links.join(", "),
        file_joints,
        if m.loader_rig {
            ", on the loader's rig (ground and a vertical slide)"
        } else {
            ""
        },
        m.loops.len(),
        m.dof(),
        m.tree_dof()
    );
    if m.free_chassis().is_some() {
        let mass: f64 = m.links.iter().map(|l| l.mass).sum();
        say!(
            "  a car: free chassis, {} tyres, {} anti-roll bars, {} force elements, {mass:.1} kg (simulate it from its car file: [model] type = \"car\")",
            m.tires.len(),
            m.antiroll_bars.len(),
            m.elements.len()
        );
    }
    for line in bushing_lines(&m) {
        say!("{line}");
    }
    if let Some(eq) = eq {
        say!(
            "  static: tyre load {:.1} N, spring force {:.1} N, motion ratio {:.4}, wheel rate {:.1} N/m (effective {:.1}), wheel damping {:.1} N·s/m",
            eq.tire_load_n,
            eq.spring_preload_n,
            eq.motion_ratio,
            eq.wheel_rate_n_per_m,
            eq.effective_wheel_rate_n_per_m,
            eq.wheel_damping_ns_per_m
        );
        let q = &eq.equilibrium;
        say!(
            "  static position: {} wheel travel {:+.2} mm, ride height {:+.2} mm from design; spring '{}' free length {:.4} m, {:.1} N at {:.4} m",
            if q.at_design { "the design (preload solved):" } else { "solved from the free length:" },
            1e3 * q.travel_m,
            1e3 * q.ride_height_change_m,
            q.spring.name,
            q.spring_free_length_m,
            q.spring.force_n,
            q.spring.length_m
        );
        for e in &q.elements {
            say!("    {}: {:.1} N at {:.4} m", e.name, e.force_n, e.length_m);
        }
        if let Some(f) = q.rack_force_n {
            say!("    rack: holds {f:.3} N at rest (along its axis)");
        }
        for n in &eq.notes {
            say!("  {n}");
        }
    }
    Ok(v)
}

/// A Magic Formula tyre at its nominal load: slip stiffnesses, grip and relaxation lengths.
fn tire(file: &Path, json: bool) -> Result<serde_json::Value> {
    use wishbone::plant::tire::magic_formula::{evaluate, MfInput};
    let p = wishbone::model::tire::read_tir(file)?;
    let fz = p.fnomin * p.lfzo;
    let at = |kappa: f64, alpha: f64| {
        evaluate(
            &p,
            &MfInput {
                fz,
                kappa,
                alpha,
                gamma: 0.0,
                vcx: 20.0,
                vc: 20.0,
            },
        )
    };
    let o = at(0.0, 0.0);
    // The peaks over pure slip: 0.1 % steps of κ to ±1, 0.01° steps of α to ±30°.
    let peak_fx = (-1000..=1000)
        .map(|i| at(i as f64 * 1e-3, 0.0).fx.abs())
        .fold(0.0, f64::max);
    let peak_fy = (-3000..=3000)
        .map(|i| at(0.0, (i as f64 * 0.01).to_radians()).fy.abs())
        .fold(0.0, f64::max);
    let v = json!({
        "file": file,
        "kind": "tir",
        "model": "MF 6.1",
        "unloaded_radius_m": p.unloaded_radius,
        "nominal_load_n": fz,
        "measured_left": p.measured_left,
        "longitudinal_stiffness_n": o.kxk,
        "cornering_stiffness_n_per_rad": o.kya,
        "peak_fx_n": peak_fx,
        "peak_fy_n": peak_fy,
        "relaxation_length_kappa_m": o.sigma_kappa,
        "relaxation_length_alpha_m": o.sigma_alpha,
    });
    if !json {
        say!(
            "{}: ok: Magic Formula 6.1, unloaded radius {} m, measured on the {}; at its nominal load {fz:.0} N: cornering stiffness {:.0} N/rad ({:.0} N/deg), longitudinal stiffness {:.0} N, peak forces {:.0} N (μ {:.3}) and {:.0} N (μ {:.3}), relaxation lengths {:.3} m (κ) and {:.3} m (α)",
            file.display(),
            p.unloaded_radius,
            if p.measured_left { "left" } else { "right" },
            o.kya,
            o.kya.to_radians(),
            o.kxk,
            peak_fx,
            peak_fx / fz,
            peak_fy,
            peak_fy / fz,
            o.sigma_kappa,
            o.sigma_alpha
        );
    }
    Ok(v)
}

fn car(file: &Path, json: bool) -> Result<serde_json::Value> {
    let r = wishbone::experiment::assemble::Report::of(file)?;
    if !json {
        super::assemble::say(&r, None);
    }
    Ok(r.json(file))
}

fn scene(file: &Path, json: bool) -> Result<serde_json::Value> {
    let sc = Scene::load(file, &[])?;
    simulate::validate(&sc)?;
    let c0 = &sc.cases[0];
    let cases: Vec<&str> = sc.cases.iter().map(|c| c.name.as_str()).collect();
    if !json {
        say!(
            "{}: ok: scene '{}', model {}, {} case(s), {} s at dt {} s, {} expectation(s)",
            file.display(),
            sc.name,
            c0.model.type_name(),
            sc.cases.len(),
            c0.sim.duration_s,
            c0.sim.dt_s,
            sc.expects.len()
        );
    }
    Ok(json!({
        "file": file,
        "kind": "scene",
        "name": sc.name,
        "model": c0.model.type_name(),
        "cases": cases,
        "duration_s": c0.sim.duration_s,
        "dt_s": c0.sim.dt_s,
        "expectations": sc.expects.len(),
        "sweep": sc.sweep.is_some(),
        "optimize": sc.optimize.is_some(),
    }))
}

/// What a bushing joins and at what rates, a line each.
fn bushing_lines(m: &wishbone::model::mechanism::Mechanism) -> Vec<String> {
    use wishbone::model::bushing::{Bushed, Direction};
    m.bushings
        .iter()
        .map(|b| {
            let at = match b.at {
                Bushed::Joint(j) => format!("joint '{}'", m.joints[j].name),
                Bushed::Loop(l) => format!("loop '{}'", m.loops[l].name),
            };
            let rates: Vec<String> = Direction::ALL
                .iter()
                .map(|&d| {
                    let rate = match &b.rates[d.index()] {
                        None => "free".to_string(),
                        Some(wishbone::model::curve::Curve::Rate(k)) => {
                            format!("{k:.4e} {}", d.unit())
                        }
                        Some(c) => format!("table, {:.4e} {} at rest", c.slope(0.0), d.unit()),
                    };
                    let c = b.damping[d.index()];
                    if c > 0.0 {
                        format!("{} {rate} ({c} {})", d.name(), d.damping_unit())
                    } else {
                        format!("{} {rate}", d.name())
                    }
                })
                .collect();
            format!(
                "  bushing '{}' on {at} ({} to {}) at ({:.3}, {:.3}, {:.3}) m, axis ({:.4}, {:.4}, {:.4}): {}",
                b.name,
                m.links[b.link1].name,
                m.links[b.link2].name,
                b.point.x,
                b.point.y,
                b.point.z,
                b.axis.x,
                b.axis.y,
                b.axis.z,
                rates.join(", ")
            )
        })
        .collect()
}

/// The bushings for `check --json`: each one's joint, links, centre, axis, rates (N/m,
/// N·m/rad at rest; null when free), whether a table gives them, and damping.
fn bushings_json(m: &wishbone::model::mechanism::Mechanism) -> serde_json::Value {
    use wishbone::model::bushing::{Bushed, Direction};
    serde_json::Value::Array(
        m.bushings
            .iter()
            .map(|b| {
                let mut o = serde_json::Map::new();
                o.insert("name".into(), json!(b.name));
                o.insert(
                    "joint".into(),
                    json!(match b.at {
                        Bushed::Joint(j) => &m.joints[j].name,
                        Bushed::Loop(l) => &m.loops[l].name,
                    }),
                );
                o.insert("link1".into(), json!(m.links[b.link1].name));
                o.insert("link2".into(), json!(m.links[b.link2].name));
                o.insert("xyz".into(), json!([b.point.x, b.point.y, b.point.z]));
                o.insert("axis".into(), json!([b.axis.x, b.axis.y, b.axis.z]));
                for d in Direction::ALL {
                    let c = &b.rates[d.index()];
                    let unit = if d.unit() == "N/m" {
                        "n_per_m"
                    } else {
                        "nm_per_rad"
                    };
                    o.insert(
                        format!("{}_{unit}", d.name()),
                        json!(c.as_ref().map(|c| c.slope(0.0))),
                    );
                    o.insert(
                        format!("{}_table", d.name()),
                        json!(matches!(c, Some(wishbone::model::curve::Curve::Table(_)))),
                    );
                    o.insert(format!("{}_damping", d.name()), json!(b.damping[d.index()]));
                }
                serde_json::Value::Object(o)
            })
            .collect(),
    )
}
