//! SSP 1.0 packages of the co-simulations (`nhwmm package` writes them next to the
//! FMUs): `NhwmmVP.ssp` (controller + plant) and `NhwmmHIL.ssp` (controller +
//! gateway with emulated boards + plant), each a zip of `SystemStructure.ssd` and
//! `resources/<Id>.fmu`. The connections are [`Boards::connections`], the ones the
//! Gauss-Seidel master uses.
//!
//! Each system carries OMSimulator's annotation (SSP's extension mechanism, ignored
//! by other tools): its command line needs it to choose a master, a fixed-step one at
//! the communication step [`STEP`]; the default experiment carries OMSimulator's
//! result annotation (without it OMSimulator warns on every load). Every system name
//! is an identifier, as OMSimulator requires ([`SystemSpec::name`]).
//!
//! No parameter bindings: the FMUs' defaults are case 1 (dynamic null space,
//! odometry and estimated rates, emulated boards), i.e. `nhwmm run --case 1
//! --null-space dynamic --sensing encoders` (said in the virtual prototypes'
//! descriptions, whose connections also carry the plant's rates and pose), and
//! fmpy's `simulate_ssp` would ignore bindings anyway; a tool sets other start
//! values itself (README.md).
//!
//! Here, in the CLI's crate, because it is the one crate above both of its sources:
//! the wiring is the studies' ([`crate::coupling`], from nhwmm-studies) and the zip the
//! packager's ([`crate::archive`], from nhwmm-package); in either of those it would make
//! one depend on the other.

use crate::coupling::{Boards, Plant, Role};
use crate::error::{bail, Error, Result};
use crate::fmu::{Fmu, Kind};
use crate::scenario::{Case, STEP};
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
/// OMSimulator's default result buffer (steps held before a write).
const OMS_BUFFER_SIZE: u32 = 10;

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
    annotations: Annotations<SystemInformation>,
}

/// `<ssd:Annotations><ssc:Annotation type="org.openmodelica"><oms:Annotations>
/// <oms:SimulationInformation ...>`: OMSimulator's annotation, of a system
/// ([`SystemInformation`]: its master) or of the default experiment
/// ([`ResultInformation`]: its result file), as OMSimulator writes them itself.
#[derive(Serialize)]
struct Annotations<T> {
    #[serde(rename = "ssc:Annotation")]
    annotation: Annotation<T>,
}

#[derive(Serialize)]
struct Annotation<T> {
    #[serde(rename = "@type")]
    kind: &'static str,
    #[serde(rename = "oms:Annotations")]
    oms: OmsAnnotations<T>,
}

#[derive(Serialize)]
struct OmsAnnotations<T> {
    #[serde(rename = "oms:SimulationInformation")]
    simulation_information: T,
}

/// A system's: `<oms:FixedStepMaster .../>`.
#[derive(Serialize)]
struct SystemInformation {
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

/// The default experiment's: where OMSimulator writes its results (without it,
/// every load warns "Wrong/deprecated content detected").
#[derive(Serialize)]
struct ResultInformation {
    #[serde(rename = "@resultFile")]
    result_file: String,
    /// 0: every communication point
    #[serde(rename = "@loggingInterval")]
    logging_interval: f64,
    #[serde(rename = "@bufferSize")]
    buffer_size: u32,
    /// every signal
    #[serde(rename = "@signalFilter")]
    signal_filter: &'static str,
}

impl<T> Annotations<T> {
    fn openmodelica(simulation_information: T) -> Self {
        Self {
            annotation: Annotation {
                kind: "org.openmodelica",
                oms: OmsAnnotations {
                    simulation_information,
                },
            },
        }
    }
}

impl Annotations<SystemInformation> {
    /// OMSimulator's fixed-step master ("oms-ma") at step `h`.
    fn fixed_step(h: f64) -> Self {
        Self::openmodelica(SystemInformation {
            master: FixedStepMaster {
                description: "oms-ma",
                step_size: h,
                absolute_tolerance: OMS_TOLERANCE,
                relative_tolerance: OMS_TOLERANCE,
            },
        })
    }
}

impl Annotations<ResultInformation> {
    /// Every signal at every communication point into `<system>_res.mat`
    /// (OMSimulator's own default name).
    fn results(system: &str) -> Self {
        Self::openmodelica(ResultInformation {
            result_file: format!("{system}_res.mat"),
            logging_interval: 0.0,
            buffer_size: OMS_BUFFER_SIZE,
            signal_filter: ".*",
        })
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
    /// the only element of `ssd:DefaultExperiment` in SSP 1.0 (TDefaultExperiment)
    #[serde(rename = "ssd:Annotations")]
    annotations: Annotations<ResultInformation>,
}

/// An SSP of one topology.
pub struct SystemSpec {
    /// The system's name (and the SSD's): an identifier `^[a-zA-Z][a-zA-Z0-9_]*$`,
    /// as OMSimulator requires of every name (it aborts on others):
    /// `NhwmmVP`, `NhwmmHIL`, `NhwmmVP_contact`, `NhwmmHIL_contact`.
    pub name: &'static str,
    /// The archive's file stem, `<file>.ssp`: the system's name, but for the contact
    /// variants, whose archives keep the names they shipped with
    /// (`NhwmmVP-contact.ssp`, `NhwmmHIL-contact.ssp`).
    pub file: &'static str,
    /// the topology (its connections are [`Boards::connections`])
    pub boards: Boards,
    /// the plant FMU (the contact variants: NhwmmContactPlant, same connections)
    pub plant: Plant,
    /// the system's description in the `.ssd`
    pub description: &'static str,
}

impl SystemSpec {
    /// The model identifier of `role`'s FMU: its component name and its
    /// `resources/<Id>.fmu`.
    pub fn id(&self, role: Role) -> &'static str {
        role.id(self.plant)
    }
}

/// What the virtual prototypes' controller senses, said in their descriptions: the
/// connections carry the plant's rates and pose, but the controller's defaults
/// (`pose_source = rate_source = 0`) use odometry and estimated rates, like the HIL
/// systems; `nhwmm run --case 1` (ideal boards) senses ideally unless given
/// `--sensing encoders`.
macro_rules! vp_sensing {
    () => {
        "the plant's encoder angles, rates and pose are connected to the controller, whose defaults (pose_source = rate_source = 0) use the angles alone (odometry, estimated rates: nhwmm run --case 1 --sensing encoders); set NhwmmController.pose_source = rate_source = 1 for the plant's rates and pose (nhwmm run --case 1, ideal sensing)"
    };
}
const VP_DESCRIPTION: &str = concat!(
    "Virtual prototype: NhwmmController and NhwmmPlant, torques to the plant; ",
    vp_sensing!(),
    "; 1 ms communication step; FMU defaults = case 1"
);
const VP_CONTACT_DESCRIPTION: &str = concat!(
    "Virtual prototype on the contact plant: NhwmmController and NhwmmContactPlant (MuJoCo, frictional wheel contacts), torques to the plant; ",
    vp_sensing!(),
    "; 1 ms communication step; FMU defaults = case 1"
);

/// The systems `nhwmm package` writes (each only if its FMUs are there).
pub const SYSTEMS: [SystemSpec; 4] = [
    SystemSpec {
        name: "NhwmmVP",
        file: "NhwmmVP",
        boards: Boards::Ideal,
        plant: Plant::Ideal,
        description: VP_DESCRIPTION,
    },
    SystemSpec {
        name: "NhwmmHIL",
        file: "NhwmmHIL",
        boards: Boards::Emulated,
        plant: Plant::Ideal,
        description: "HIL in co-simulation: NhwmmController -> NhwmmGateway (emulated encoder, PWM and amplifier boards) -> NhwmmPlant; 1 ms communication step; FMU defaults = case 1",
    },
    SystemSpec {
        name: "NhwmmVP_contact",
        file: "NhwmmVP-contact",
        boards: Boards::Ideal,
        plant: Plant::Contact,
        description: VP_CONTACT_DESCRIPTION,
    },
    SystemSpec {
        name: "NhwmmHIL_contact",
        file: "NhwmmHIL-contact",
        boards: Boards::Emulated,
        plant: Plant::Contact,
        description: "HIL in co-simulation on the contact plant: NhwmmController -> NhwmmGateway (emulated boards) -> NhwmmContactPlant (MuJoCo, frictional wheel contacts); 1 ms communication step; FMU defaults = case 1",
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
            .ok_or_else(|| {
                Error::Invalid(format!("{} is needed for {}", spec.id(role), spec.name))
            })?;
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
                k => bail!(
                    "{}.{name} is a {k:?}: no connector type for it",
                    spec.id(role)
                ),
            };
            list.push(Connector {
                name: name.to_owned(),
                kind,
                ty,
            });
        }
        components.push(Component {
            name: spec.id(role),
            kind: "application/x-fmu-sharedlibrary",
            source: format!("resources/{}.fmu", spec.id(role)),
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
                        start_element: spec.id(c.from),
                        start_connector: c.output,
                        end_element: spec.id(c.to),
                        end_connector: c.input,
                    })
                    .collect(),
            },
            annotations: Annotations::fixed_step(STEP),
        },
        default_experiment: DefaultExperiment {
            start: 0.0,
            stop: Case::of(1)?.stop(),
            annotations: Annotations::results(spec.name),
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
            .map(|r| (*r, dir.join(format!("{}.fmu", spec.id(*r)))))
            .collect();
        if !paths.iter().any(|(_, p)| p.exists()) {
            continue; // e.g. a directory of benchmark-only FMUs
        }
        if spec.plant != Plant::Ideal && !dir.join(format!("{}.fmu", spec.plant.id())).exists() {
            continue; // the contact variants, when only the other FMUs were packaged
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
        let path = dir.join(format!("{}.ssp", spec.file));
        let named: Vec<(&str, PathBuf)> = paths.into_iter().map(|(r, p)| (spec.id(r), p)).collect();
        write_archive(&path, &ssd, &named)?;
        written.push(path);
    }
    Ok(written)
}

/// The zip: `SystemStructure.ssd`, then `resources/<Id>.fmu`; deterministic like the
/// FMUs (fixed order, timestamps and permissions); written through a temporary file.
fn write_archive(path: &Path, ssd: &str, fmus: &[(&str, PathBuf)]) -> Result<()> {
    use crate::archive::{dir_options, file_options, write_zip};
    write_zip(path, |zip| {
        zip.start_file("SystemStructure.ssd", file_options())?;
        zip.write_all(ssd.as_bytes())?;
        zip.add_directory("resources/", dir_options())?;
        for (id, p) in fmus {
            let bytes =
                std::fs::read(p).map_err(Error::io(format!("cannot read {}", p.display())))?;
            // the .fmu is itself a deflated zip: store it
            let stored = file_options().compression_method(zip::CompressionMethod::Stored);
            zip.start_file(format!("resources/{id}.fmu"), stored)?;
            zip.write_all(&bytes)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// OMSimulator's rule for names (`^[a-zA-Z][a-zA-Z0-9_]*$`): it aborts on others.
    fn is_identifier(s: &str) -> bool {
        let mut c = s.chars();
        c.next().is_some_and(|f| f.is_ascii_alphabetic())
            && c.all(|x| x.is_ascii_alphanumeric() || x == '_')
    }

    #[test]
    fn system_names_are_identifiers_and_archives_are_distinct() {
        assert!(is_identifier("NhwmmVP_contact"));
        assert!(!is_identifier("NhwmmVP-contact"));
        assert!(!is_identifier("_x") && !is_identifier(""));
        for (i, s) in SYSTEMS.iter().enumerate() {
            assert!(is_identifier(s.name), "{}", s.name);
            for r in s.boards.step_order() {
                assert!(is_identifier(s.id(*r)), "{}", s.id(*r));
            }
            for t in &SYSTEMS[i + 1..] {
                assert!(s.name != t.name && s.file != t.file);
            }
        }
    }

    #[test]
    fn the_default_experiment_carries_omsimulators_result_annotation() {
        let mut out = String::new();
        let e = DefaultExperiment {
            start: 0.0,
            stop: 20.0,
            annotations: Annotations::results("NhwmmVP"),
        };
        let mut ser =
            quick_xml::se::Serializer::with_root(&mut out, Some("ssd:DefaultExperiment")).unwrap();
        ser.indent(' ', 0);
        e.serialize(ser).unwrap();
        let flat: String = out.split('\n').map(str::trim).collect();
        assert_eq!(
            flat,
            concat!(
                r#"<ssd:DefaultExperiment startTime="0" stopTime="20"><ssd:Annotations>"#,
                r#"<ssc:Annotation type="org.openmodelica"><oms:Annotations>"#,
                r#"<oms:SimulationInformation resultFile="NhwmmVP_res.mat" loggingInterval="0" bufferSize="10" signalFilter=".*"/>"#,
                r#"</oms:Annotations></ssc:Annotation></ssd:Annotations></ssd:DefaultExperiment>"#
            )
        );
    }
}
