//! An FMU: the zip archive a co-simulation master imports (FMI 2.0 or 3.0), holding the
//! `modelDescription.xml` written from an [`Interface`], the shared library that exports the
//! FMI functions (`binaries/<platform>/<modelIdentifier>.so`) and the scene with every file it
//! reads (`resources/`), so that it runs with nothing beside it. Written atomically.

use std::io::Write;
use std::path::Path;

use crate::error::Result;
use crate::experiment::cosim::{Causality, Interface, Variability};

/// The FMI version of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fmi {
    V2,
    V3,
}

impl Fmi {
    /// The platform folder under `binaries/` for 64-bit Linux.
    pub fn platform(self) -> &'static str {
        match self {
            Fmi::V2 => "linux64",
            Fmi::V3 => "x86_64-linux",
        }
    }
}

/// The name of the manifest in `resources/` that tells the library which scene, case and
/// overrides it steps, and the interface's token.
pub const MANIFEST: &str = "wishbone-fmu.toml";

/// What the library reads from [`MANIFEST`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The scene, relative to `resources/`.
    pub scene: String,
    pub case: String,
    /// `KEY=VALUE` overrides the scene is loaded with.
    pub sets: Vec<String>,
    /// The interface's token (the modelDescription's `instantiationToken` / `guid`).
    pub token: String,
}

/// A C identifier from a scene's name: the FMU's `modelIdentifier` (the library's file name).
pub fn model_identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert_str(0, "wb_");
    }
    s
}

fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// A number as XML writes it: the shortest text that reads back to the same f64.
fn num(x: f64) -> String {
    format!("{x:?}")
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Output => "output",
        Causality::Input => "input",
        Causality::Parameter => "parameter",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Continuous => "continuous",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
    }
}

/// The `<UnitDefinitions>` of the interface's units.
fn units(iface: &Interface) -> String {
    let mut x = String::from("  <UnitDefinitions>\n");
    let mut us = iface.units();
    if !us.iter().any(|u| u.name == "s") {
        if let Some(s) = crate::experiment::cosim::unit_of("time_s") {
            us.push(s);
        }
    }
    for u in us {
        let mut base = String::new();
        for (k, e) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)] {
            if e != 0 {
                base.push_str(&format!(" {k}=\"{e}\""));
            }
        }
        if u.factor != 1.0 {
            base.push_str(&format!(" factor=\"{}\"", num(u.factor)));
        }
        x.push_str(&format!(
            "    <Unit name=\"{}\">\n      <BaseUnit{base}/>\n    </Unit>\n",
            esc(u.name)
        ));
    }
    x.push_str("  </UnitDefinitions>\n");
    x
}

/// The log categories the library reports under.
const CATEGORIES: [(&str, &str); 2] = [
    (
        "logStatusError",
        "Errors: bad inputs, a diverged run (with its time and likely cause), calls out of order",
    ),
    ("logStatusWarning", "Warnings"),
];

fn header(iface: &Interface, fmi: Fmi) -> String {
    let (version, token) = match fmi {
        Fmi::V2 => ("2.0", "guid"),
        Fmi::V3 => ("3.0", "instantiationToken"),
    };
    let description = format!(
        "{} (case '{}', the {} model): the road under each wheel and each actuator's force in, \
         every signal out; internal step {} s",
        if iface.description.is_empty() {
            &iface.name
        } else {
            &iface.description
        },
        iface.case,
        iface.model,
        num(iface.dt_s)
    );
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"{version}\" \
         modelName=\"{}\" {token}=\"{}\" description=\"{}\" author=\"Wishbone\" \
         version=\"{}\" license=\"MIT OR Apache-2.0\" generationTool=\"wishbone {}\" \
         variableNamingConvention=\"structured\"{}>\n",
        esc(&iface.name),
        esc(&iface.token),
        esc(&description),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
        if fmi == Fmi::V2 {
            " numberOfEventIndicators=\"0\""
        } else {
            ""
        }
    )
}

fn log_categories() -> String {
    let mut x = String::from("  <LogCategories>\n");
    for (n, d) in CATEGORIES {
        x.push_str(&format!(
            "    <Category name=\"{n}\" description=\"{}\"/>\n",
            esc(d)
        ));
    }
    x.push_str("  </LogCategories>\n");
    x
}

fn default_experiment(iface: &Interface) -> String {
    format!(
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"{}\" stepSize=\"{}\"/>\n",
        num(iface.duration_s),
        num(iface.dt_s)
    )
}

/// The `modelDescription.xml` of the interface for FMI `fmi`, its library named `id`.
pub fn model_description(iface: &Interface, fmi: Fmi, id: &str) -> String {
    match fmi {
        Fmi::V2 => model_description_2(iface, id),
        Fmi::V3 => model_description_3(iface, id),
    }
}

fn model_description_3(iface: &Interface, id: &str) -> String {
    let mut x = header(iface, Fmi::V3);
    x.push_str(&format!(
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" \
         fixedInternalStepSize=\"{}\" canGetAndSetFMUState=\"true\" \
         canSerializeFMUState=\"true\" hasEventMode=\"false\" \
         canReturnEarlyAfterIntermediateUpdate=\"false\" providesIntermediateUpdate=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\"/>\n",
        esc(id),
        num(iface.dt_s)
    ));
    x.push_str(&units(iface));
    x.push_str(&log_categories());
    x.push_str(&default_experiment(iface));
    x.push_str("  <ModelVariables>\n");
    x.push_str(
        "    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" \
         variability=\"continuous\" description=\"Time since the start (t = 0 at the static \
         position)\" unit=\"s\"/>\n",
    );
    for v in &iface.variables {
        let mut a = format!(
            "name=\"{}\" valueReference=\"{}\" causality=\"{}\" variability=\"{}\" \
             description=\"{}\"",
            esc(&v.name),
            v.value_reference,
            causality(v.causality),
            variability(v.variability),
            esc(&v.description)
        );
        if let Some(u) = v.unit {
            a.push_str(&format!(" unit=\"{}\"", esc(u)));
        }
        if let Some(s) = v.start {
            a.push_str(&format!(" start=\"{}\"", num(s)));
        }
        x.push_str(&format!("    <Float64 {a}/>\n"));
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    for v in iface.of_causality(Causality::Output) {
        x.push_str(&format!(
            "    <Output valueReference=\"{}\"/>\n",
            v.value_reference
        ));
    }
    for v in iface.of_causality(Causality::Output) {
        x.push_str(&format!(
            "    <InitialUnknown valueReference=\"{}\"/>\n",
            v.value_reference
        ));
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

fn model_description_2(iface: &Interface, id: &str) -> String {
    let mut x = header(iface, Fmi::V2);
    x.push_str(&format!(
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" \
         canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" \
         canNotUseMemoryManagementFunctions=\"true\" canBeInstantiatedOnlyOncePerProcess=\"false\" \
         canInterpolateInputs=\"false\"/>\n",
        esc(id)
    ));
    x.push_str(&units(iface));
    x.push_str(&log_categories());
    x.push_str(&default_experiment(iface));
    x.push_str("  <ModelVariables>\n");
    for v in &iface.variables {
        let initial = match v.causality {
            Causality::Output => " initial=\"calculated\"",
            Causality::Parameter => " initial=\"exact\"",
            Causality::Input => "",
        };
        let mut real = String::new();
        if let Some(s) = v.start {
            real.push_str(&format!(" start=\"{}\"", num(s)));
        }
        if let Some(u) = v.unit {
            real.push_str(&format!(" unit=\"{}\"", esc(u)));
        }
        x.push_str(&format!(
            "    <ScalarVariable name=\"{}\" valueReference=\"{}\" causality=\"{}\" \
             variability=\"{}\"{initial} description=\"{}\">\n      <Real{real}/>\n    \
             </ScalarVariable>\n",
            esc(&v.name),
            v.value_reference,
            causality(v.causality),
            variability(v.variability),
            esc(&v.description)
        ));
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    // FMI 2.0 names a variable by its position in <ModelVariables>, from 1: here its value
    // reference.
    for v in iface.of_causality(Causality::Output) {
        x.push_str(&format!(
            "      <Unknown index=\"{}\"/>\n",
            v.value_reference
        ));
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for v in iface.of_causality(Causality::Output) {
        x.push_str(&format!(
            "      <Unknown index=\"{}\"/>\n",
            v.value_reference
        ));
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// A zip archive written entry by entry (deflated), for an FMU.
struct Zip<W: Write> {
    w: W,
    at: u64,
    central: Vec<u8>,
    count: u16,
}

impl<W: Write> Zip<W> {
    fn new(w: W) -> Self {
        Zip {
            w,
            at: 0,
            central: Vec::new(),
            count: 0,
        }
    }

    fn put(&mut self, b: &[u8]) -> std::io::Result<()> {
        self.w.write_all(b)?;
        self.at += b.len() as u64;
        Ok(())
    }

    /// Add `name` (a path with `/`) holding `data`.
    fn add(&mut self, name: &str, data: &[u8]) -> std::io::Result<()> {
        let too_big = || std::io::Error::other("an FMU entry over 4 GiB (zip64 is not written)");
        let crc = crc32fast::hash(data);
        let mut enc =
            flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::default());
        enc.write_all(data)?;
        let packed = enc.finish()?;
        let (size, csize) = (
            u32::try_from(data.len()).map_err(|_| too_big())?,
            u32::try_from(packed.len()).map_err(|_| too_big())?,
        );
        let offset = u32::try_from(self.at).map_err(|_| too_big())?;
        let n = name.as_bytes();
        // 1980-01-01 00:00, so that the same inputs give the same bytes.
        let (time, date) = (0u16, (1u16 << 5) | 1);
        let mut local = Vec::new();
        local.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        local.extend_from_slice(&20u16.to_le_bytes()); // version needed: 2.0 (deflate)
        local.extend_from_slice(&0x0800u16.to_le_bytes()); // flags: UTF-8 names
        local.extend_from_slice(&8u16.to_le_bytes()); // deflate
        local.extend_from_slice(&time.to_le_bytes());
        local.extend_from_slice(&date.to_le_bytes());
        local.extend_from_slice(&crc.to_le_bytes());
        local.extend_from_slice(&csize.to_le_bytes());
        local.extend_from_slice(&size.to_le_bytes());
        local.extend_from_slice(&(n.len() as u16).to_le_bytes());
        local.extend_from_slice(&0u16.to_le_bytes());
        local.extend_from_slice(n);
        self.put(&local)?;
        self.put(&packed)?;
        let c = &mut self.central;
        c.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        c.extend_from_slice(&((3u16 << 8) | 20).to_le_bytes()); // made by: Unix, 2.0
        c.extend_from_slice(&20u16.to_le_bytes());
        c.extend_from_slice(&0x0800u16.to_le_bytes());
        c.extend_from_slice(&8u16.to_le_bytes());
        c.extend_from_slice(&time.to_le_bytes());
        c.extend_from_slice(&date.to_le_bytes());
        c.extend_from_slice(&crc.to_le_bytes());
        c.extend_from_slice(&csize.to_le_bytes());
        c.extend_from_slice(&size.to_le_bytes());
        c.extend_from_slice(&(n.len() as u16).to_le_bytes());
        c.extend_from_slice(&[0; 8]); // extra, comment, disk, internal attributes
        let mode: u32 = if name.ends_with(".so") {
            0o100755
        } else {
            0o100644
        };
        c.extend_from_slice(&(mode << 16).to_le_bytes());
        c.extend_from_slice(&offset.to_le_bytes());
        c.extend_from_slice(n);
        self.count = self
            .count
            .checked_add(1)
            .ok_or_else(|| std::io::Error::other("an FMU of more than 65535 files"))?;
        Ok(())
    }

    fn finish(mut self) -> std::io::Result<()> {
        let start = u32::try_from(self.at).map_err(|_| std::io::Error::other("over 4 GiB"))?;
        let central = std::mem::take(&mut self.central);
        self.put(&central)?;
        let mut end = Vec::new();
        end.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        end.extend_from_slice(&[0; 4]); // this disk, the disk of the directory
        end.extend_from_slice(&self.count.to_le_bytes());
        end.extend_from_slice(&self.count.to_le_bytes());
        end.extend_from_slice(&(central.len() as u32).to_le_bytes());
        end.extend_from_slice(&start.to_le_bytes());
        end.extend_from_slice(&0u16.to_le_bytes());
        self.put(&end)?;
        self.w.flush()
    }
}

/// Write the FMU `path` (atomically): the model description of `iface` for `fmi`, the shared
/// library `library` (its bytes) as `binaries/<platform>/<id>.so`, and `resources` (paths
/// under `resources/`, with `/`, and their bytes), the manifest among them.
pub fn write(
    path: &Path,
    iface: &Interface,
    fmi: Fmi,
    id: &str,
    library: &[u8],
    resources: &[(String, Vec<u8>)],
) -> Result<()> {
    let md = model_description(iface, fmi, id);
    super::write_atomic(path, |w| {
        let mut z = Zip::new(w);
        z.add("modelDescription.xml", md.as_bytes())?;
        z.add(&format!("binaries/{}/{id}.so", fmi.platform()), library)?;
        for (name, bytes) in resources {
            z.add(&format!("resources/{name}"), bytes)?;
        }
        z.finish()
    })
}
