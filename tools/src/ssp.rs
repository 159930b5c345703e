//! SSP 1.0 packages of the co-simulations (`nhwmm package` writes them next to the
//! FMUs): `NhwmmVP.ssp` (controller + plant) and `NhwmmHIL.ssp` (controller +
//! gateway with emulated boards + plant), each a zip of `SystemStructure.ssd` and
//! `resources/<Id>.fmu`. The connections are [`Boards::connections`], the ones the
//! Gauss-Seidel master uses.
//!
//! Each system carries OMSimulator's annotation (SSP's extension mechanism, ignored
//! by other tools): its command line needs it to choose a master, a fixed-step one at
//! the communication step [`STEP`].
//!
//! No parameter bindings: the FMUs' defaults are case 1 (dynamic null space,
//! odometry and estimated rates, emulated boards), and fmpy's `simulate_ssp` would
//! ignore bindings anyway; a tool sets other start values itself (README.md).
//!
//! Here, in the CLI's crate, because it is the one crate above both of its sources:
//! the wiring is the studies' ([`crate::coupling`], from nhwmm-studies) and the zip the
//! packager's ([`crate::archive`], from nhwmm-package); in either of those it would make
//! one depend on the other.

use crate::coupling::{Boards, Role};
use crate::error::{bail, Error, Result};
use crate::fmu::{Fmu, Kind};
use crate::scenario::STEP;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

const SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
/// OMSimulator's namespace, as OMSimulator itself writes it into the SSDs it exports.
const OMS: &str =
    "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";
/// OMSimulator's default tolerances (unused by a fixed-step master, but it writes them).
const OMS_TOLERANCE: f64 = 1e-4;

/// Outputs offered as connectors beyond the connected ones, so that an SSP
/// master records the paths and the errors.
fn observed(role: Role) -> &'static [&'static str] {
    match role {
        // the base pose too: in the HIL system no connection carries it
        Role::Plant => &["x_c", "y_c", "phi", "x_e", "y_e", "x_a", "y_a"],
        Role::Controller => &[
            "x_e_d", "y_e_d", "x_a_d", "y_a_d", "x_e_est", "y_e_est", "x_a_est", "y_a_est", "fault",
        ],
        Role::Gateway => &[],
    }
}

#[derive(Serialize)]
#[serde(rename = "ssd:SystemStructureDescription")]
struct Document<'a> {
    #[serde(rename = "@xmlns:ssc")]
    ssc: &'static str,
    #[serde(rename = "@xmlns:ssd")]
    ssd: &'static str,
    #[serde(rename = "@xmlns:oms")]
    oms: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@name")]
    name: &'a str,
    #[serde(rename = "ssd:System")]
    system: System<'a>,
    #[serde(rename = "ssd:DefaultExperiment")]
    default_experiment: DefaultExperiment,
}

#[derive(Serialize)]
struct System<'a> {
    #[serde(rename = "@name")]
    name: &'a str,
    #[serde(rename = "@description")]
    description: &'a str,
    #[serde(rename = "ssd:Elements")]
    elements: Elements,
    #[serde(rename = "ssd:Connections")]
    connections: Connections,
    /// Last in `ssd:System`: the SSP 1.0 schema's sequence (TSystem) ends with it.
    #[serde(rename = "ssd:Annotations")]
    annotations: Annotations,
}

/// `<ssd:Annotations><ssc:Annotation type="org.openmodelica"><oms:Annotations>
/// <oms:SimulationInformation><oms:FixedStepMaster .../>`, OMSimulator's choice of
/// master for a system.
#[derive(Serialize)]
struct Annotations {
    #[serde(rename = "ssc:Annotation")]
    annotation: Annotation,
}

#[derive(Serialize)]
struct Annotation {
    #[serde(rename = "@type")]
    kind: &'static str,
    #[serde(rename = "oms:Annotations")]
    oms: OmsAnnotations,
}

#[derive(Serialize)]
struct OmsAnnotations {
    #[serde(rename = "oms:SimulationInformation")]
    simulation_information: SimulationInformation,
}

#[derive(Serialize)]
struct SimulationInformation {
    #[serde(rename = "oms:FixedStepMaster")]
    master: FixedStepMaster,
}

#[derive(Serialize)]
struct FixedStepMaster {
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@stepSize")]
    step_size: f64,
    #[serde(rename = "@absoluteTolerance")]
    absolute_tolerance: f64,
    #[serde(rename = "@relativeTolerance")]
    relative_tolerance: f64,
}

impl Annotations {
    /// OMSimulator's fixed-step master ("oms-ma") at step `h`.
    fn fixed_step(h: f64) -> Self {
        Self {
            annotation: Annotation {
                kind: "org.openmodelica",
                oms: OmsAnnotations {
                    simulation_information: SimulationInformation {
                        master: FixedStepMaster {
                            description: "oms-ma",
                            step_size: h,
                            absolute_tolerance: OMS_TOLERANCE,
                            relative_tolerance: OMS_TOLERANCE,
                        },
                    },
                },
            },
        }
    }
}

#[derive(Serialize)]
struct Elements {
    #[serde(rename = "ssd:Component")]
    components: Vec<Component>,
}

#[derive(Serialize)]
struct Component {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@type")]
    kind: &'static str,
    #[serde(rename = "@source")]
    source: String,
    #[serde(rename = "ssd:Connectors")]
    connectors: Connectors,
}

#[derive(Serialize)]
struct Connectors {
    #[serde(rename = "ssd:Connector")]
    list: Vec<Connector>,
}

#[derive(Serialize)]
struct Connector {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@kind")]
    kind: &'static str,
    #[serde(rename = "$value")]
    ty: ConnectorType,
}

/// The connector's type element; no `unit`: the FMU variable's unit applies (SSP 1.0).
#[derive(Serialize)]
enum ConnectorType {
    #[serde(rename = "ssc:Real")]
    Real,
    #[serde(rename = "ssc:Boolean")]
    Boolean,
}

#[derive(Serialize)]
struct Connections {
    #[serde(rename = "ssd:Connection")]
    list: Vec<Connection>,
}

#[derive(Serialize)]
struct Connection {
    #[serde(rename = "@startElement")]
    start_element: &'static str,
    #[serde(rename = "@startConnector")]
    start_connector: &'static str,
    #[serde(rename = "@endElement")]
    end_element: &'static str,
    #[serde(rename = "@endConnector")]
    end_connector: &'static str,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start: f64,
    #[serde(rename = "@stopTime")]
    stop: f64,
}

/// An SSP of one topology.
pub struct SystemSpec {
    /// `NhwmmVP`, `NhwmmHIL`
    pub name: &'static str,
    /// the topology (its connections are [`Boards::connections`])
    pub boards: Boards,
    /// the system's description in the `.ssd`
    pub description: &'static str,
}

/// The systems `nhwmm package` writes.
pub const SYSTEMS: [SystemSpec; 2] = [
    SystemSpec {
        name: "NhwmmVP",
        boards: Boards::Ideal,
        description: "Virtual prototype: NhwmmController and NhwmmPlant, encoder angles (and ideal rates and pose) to the controller, torques to the plant; 1 ms communication step; FMU defaults = case 1",
    },
    SystemSpec {
        name: "NhwmmHIL",
        boards: Boards::Emulated,
        description: "HIL in co-simulation: NhwmmController -> NhwmmGateway (emulated encoder, PWM and amplifier boards) -> NhwmmPlant; 1 ms communication step; FMU defaults = case 1",
    },
];

/// The SystemStructure.ssd of `spec` over the given (loaded) FMUs.
pub fn system_structure(spec: &SystemSpec, fmus: &[(Role, &Fmu)]) -> Result<String> {
    let connections = spec.boards.connections();
    let mut components = vec![];
    for &role in spec.boards.step_order() {
        let fmu = fmus
            .iter()
            .find(|(r, _)| *r == role)
            .map(|(_, f)| *f)
            .ok_or_else(|| Error::Invalid(format!("{} is needed for {}", role.id(), spec.name)))?;
        let mut names: Vec<(&str, &'static str)> = vec![];
        for c in &connections {
            if c.to == role {
                names.push((c.input, "input"));
            }
            if c.from == role && !names.contains(&(c.output, "output")) {
                names.push((c.output, "output"));
            }
        }
        for n in observed(role) {
            if !names.iter().any(|(m, _)| m == n) {
                names.push((n, "output"));
            }
        }
        let mut list = vec![];
        for (name, kind) in names {
            let v = fmu.variable(name)?;
            let ty = match v.kind {
                Kind::Real => ConnectorType::Real,
                Kind::Boolean => ConnectorType::Boolean,
                k => bail!("{}.{name} is a {k:?}: no connector type for it", role.id()),
            };
            list.push(Connector {
                name: name.to_owned(),
                kind,
                ty,
            });
        }
        components.push(Component {
            name: role.id(),
            kind: "application/x-fmu-sharedlibrary",
            source: format!("resources/{}.fmu", role.id()),
            connectors: Connectors { list },
        });
    }
    let doc = Document {
        ssc: SSC,
        ssd: SSD,
        oms: OMS,
        version: "1.0",
        name: spec.name,
        system: System {
            name: spec.name,
            description: spec.description,
            elements: Elements { components },
            connections: Connections {
                list: connections
                    .iter()
                    .map(|c| Connection {
                        start_element: c.from.id(),
                        start_connector: c.output,
                        end_element: c.to.id(),
                        end_connector: c.input,
                    })
                    .collect(),
            },
            annotations: Annotations::fixed_step(STEP),
        },
        default_experiment: DefaultExperiment {
            start: 0.0,
            stop: 20.0,
        },
    };
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let mut ser = quick_xml::se::Serializer::new(&mut out);
    ser.indent(' ', 2);
    doc.serialize(ser).map_err(Error::Xml)?;
    out.push('\n');
    Ok(out)
}

/// Writes `<dir>/<name>.ssp` for every system whose FMUs are in `dir`; returns the
/// paths written.
pub fn write_all(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut written = vec![];
    for spec in &SYSTEMS {
        let roles = spec.boards.step_order();
        let paths: Vec<(Role, PathBuf)> = roles
            .iter()
            .map(|r| (*r, dir.join(format!("{}.fmu", r.id()))))
            .collect();
        if !paths.iter().any(|(_, p)| p.exists()) {
            continue; // e.g. a directory of benchmark-only FMUs
        }
        if let Some((_, p)) = paths.iter().find(|(_, p)| !p.exists()) {
            eprintln!(
                "nhwmm package: not writing {}.ssp: {} is missing",
                spec.name,
                p.display()
            );
            continue;
        }
        let fmus: Vec<(Role, Fmu)> = paths
            .iter()
            .map(|(r, p)| Ok((*r, Fmu::load(p)?)))
            .collect::<Result<_>>()?;
        let refs: Vec<(Role, &Fmu)> = fmus.iter().map(|(r, f)| (*r, f)).collect();
        let ssd = system_structure(spec, &refs)?;
        let path = dir.join(format!("{}.ssp", spec.name));
        write_archive(&path, &ssd, &paths)?;
        written.push(path);
    }
    Ok(written)
}

/// The zip: `SystemStructure.ssd`, then `resources/<Id>.fmu`; deterministic like the
/// FMUs (fixed order, timestamps and permissions); written through a temporary file.
fn write_archive(path: &Path, ssd: &str, fmus: &[(Role, PathBuf)]) -> Result<()> {
    use crate::archive::{dir_options, file_options, write_zip};
    write_zip(path, |zip| {
        zip.start_file("SystemStructure.ssd", file_options())?;
        zip.write_all(ssd.as_bytes())?;
        zip.add_directory("resources/", dir_options())?;
        for (role, p) in fmus {
            let bytes =
                std::fs::read(p).map_err(Error::io(format!("cannot read {}", p.display())))?;
            // the .fmu is itself a deflated zip: store it
            let stored = file_options().compression_method(zip::CompressionMethod::Stored);
            zip.start_file(format!("resources/{}.fmu", role.id()), stored)?;
            zip.write_all(&bytes)?;
        }
        Ok(())
    })
}
