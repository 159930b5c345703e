//! modelDescription.xml through serde + `quick_xml::se`: private mirror structs of the FMI 2.0
//! schema, in schema element order, with `@` fields for attributes. Optional parts that the
//! XSD forbids empty (`UnitDefinitions`, `LogCategories`, `Outputs`, `InitialUnknowns`) are
//! `None` when there is nothing to list.

use serde::Serialize;

use crate::{
    decl::{Start, VarDecl, VarType},
    model::ModelInfo,
    units::UnitDef,
    Error,
};

const XML_DECLARATION: &str = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";

impl ModelInfo {
    /// The FMI 2.0 modelDescription.xml, with the content-derived [`ModelInfo::guid`].
    /// Fails with [`Error::Invalid`] if [`ModelInfo::validate`] does.
    pub fn to_xml(&self) -> Result<String, Error> {
        self.validate().map_err(Error::Invalid)?;
        let guid = self.content_guid()?;
        Ok(self.render(&guid)?)
    }

    /// The XML of a validated description with the given `guid` attribute
    /// (`""` is what the GUID is hashed from).
    pub(crate) fn render(&self, guid: &str) -> Result<String, quick_xml::SeError> {
        let mut out = String::from(XML_DECLARATION);
        let mut ser = quick_xml::se::Serializer::new(&mut out);
        ser.indent(' ', 2);
        Document::new(self, guid).serialize(ser)?;
        out.push('\n');
        Ok(out)
    }
}

/// The project's one float formatter (XML start values, CSV tables, logs): text that
/// parses back to the same `f64` (also as xs:double), Rust's shortest round-trip
/// digits, in exponent form outside the range where plain digits stay short.
/// Non-finite values give `NaN`, `inf`, `-inf`.
pub fn real(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// ModelStructure `dependencies`: 1-based indices, ascending as the standard requires.
fn indices(model: &ModelInfo, names: &[&str]) -> String {
    let mut idx: Vec<u32> = names.iter().filter_map(|n| model.index_of(n)).collect();
    idx.sort_unstable();
    idx.iter().map(u32::to_string).collect::<Vec<_>>().join(" ")
}

fn skip_empty(s: &&str) -> bool {
    s.is_empty()
}

fn nonzero(e: i32) -> Option<i32> {
    (e != 0).then_some(e)
}

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
struct Document<'a> {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'a str,
    #[serde(rename = "@guid")]
    guid: &'a str,
    #[serde(rename = "@description", skip_serializing_if = "skip_empty")]
    description: &'a str,
    #[serde(rename = "@author", skip_serializing_if = "skip_empty")]
    author: &'a str,
    #[serde(rename = "@version", skip_serializing_if = "skip_empty")]
    version: &'a str,
    #[serde(rename = "@generationTool", skip_serializing_if = "skip_empty")]
    generation_tool: &'a str,
    #[serde(rename = "@variableNamingConvention")]
    variable_naming_convention: &'static str,
    #[serde(rename = "@numberOfEventIndicators")]
    number_of_event_indicators: u32,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation<'a>,
    #[serde(rename = "UnitDefinitions", skip_serializing_if = "Option::is_none")]
    unit_definitions: Option<UnitDefinitions<'a>>,
    #[serde(rename = "LogCategories", skip_serializing_if = "Option::is_none")]
    log_categories: Option<LogCategories<'a>>,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables<'a>,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
}

#[derive(Serialize)]
struct CoSimulation<'a> {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'a str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@canInterpolateInputs")]
    can_interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    can_run_asynchronuously: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: bool,
}

#[derive(Serialize)]
struct UnitDefinitions<'a> {
    #[serde(rename = "Unit")]
    units: Vec<Unit<'a>>,
}

#[derive(Serialize)]
struct Unit<'a> {
    #[serde(rename = "@name")]
    name: &'a str,
    #[serde(rename = "BaseUnit")]
    base_unit: BaseUnit,
}

#[derive(Serialize)]
struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "Option::is_none")]
    kg: Option<i32>,
    #[serde(rename = "@m", skip_serializing_if = "Option::is_none")]
    m: Option<i32>,
    #[serde(rename = "@s", skip_serializing_if = "Option::is_none")]
    s: Option<i32>,
    #[serde(rename = "@A", skip_serializing_if = "Option::is_none")]
    a: Option<i32>,
    #[serde(rename = "@rad", skip_serializing_if = "Option::is_none")]
    rad: Option<i32>,
    #[serde(rename = "@factor", skip_serializing_if = "Option::is_none")]
    factor: Option<String>,
}

#[derive(Serialize)]
struct LogCategories<'a> {
    #[serde(rename = "Category")]
    categories: Vec<Category<'a>>,
}

#[derive(Serialize)]
struct Category<'a> {
    #[serde(rename = "@name")]
    name: &'a str,
    #[serde(rename = "@description", skip_serializing_if = "skip_empty")]
    description: &'a str,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: String,
    #[serde(rename = "@stopTime")]
    stop_time: String,
    #[serde(rename = "@tolerance", skip_serializing_if = "Option::is_none")]
    tolerance: Option<String>,
    #[serde(rename = "@stepSize")]
    step_size: String,
}

#[derive(Serialize)]
struct ModelVariables<'a> {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<ScalarVariable<'a>>,
}

#[derive(Serialize)]
struct ScalarVariable<'a> {
    #[serde(rename = "@name")]
    name: &'a str,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@description", skip_serializing_if = "skip_empty")]
    description: &'a str,
    #[serde(rename = "@causality")]
    causality: &'static str,
    #[serde(rename = "@variability")]
    variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<&'static str>,
    #[serde(rename = "Real", skip_serializing_if = "Option::is_none")]
    real: Option<RealAttrs<'a>>,
    #[serde(rename = "Integer", skip_serializing_if = "Option::is_none")]
    integer: Option<IntegerAttrs>,
    #[serde(rename = "Boolean", skip_serializing_if = "Option::is_none")]
    boolean: Option<StartOnly<bool>>,
    #[serde(rename = "String", skip_serializing_if = "Option::is_none")]
    string: Option<StartOnly<&'a str>>,
}

#[derive(Serialize)]
struct RealAttrs<'a> {
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'a str>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<String>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<String>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

#[derive(Serialize)]
struct IntegerAttrs {
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<i32>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<i32>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<i32>,
}

#[derive(Serialize)]
struct StartOnly<T> {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<T>,
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs", skip_serializing_if = "Option::is_none")]
    outputs: Option<Unknowns>,
    #[serde(rename = "InitialUnknowns", skip_serializing_if = "Option::is_none")]
    initial_unknowns: Option<Unknowns>,
}

#[derive(Serialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<Unknown>,
}

impl Unknowns {
    fn non_empty(unknowns: Vec<Unknown>) -> Option<Self> {
        (!unknowns.is_empty()).then_some(Self { unknowns })
    }
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: u32,
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
}

impl<'a> Document<'a> {
    fn new(m: &'a ModelInfo, guid: &'a str) -> Self {
        let c = &m.capabilities;
        let de = &m.default_experiment;
        // `pick` leaves a variable out (`None`) or lists it with its declared dependencies.
        let unknowns = |pick: fn(&VarDecl) -> Option<Option<&'static [&'static str]>>| {
            let list = (1u32..)
                .zip(&m.variables)
                .filter_map(|(index, v)| {
                    pick(v).map(|deps| Unknown {
                        index,
                        dependencies: deps.map(|d| indices(m, d)),
                    })
                })
                .collect();
            Unknowns::non_empty(list)
        };
        Self {
            fmi_version: "2.0",
            model_name: m.model_name,
            guid,
            description: m.description,
            author: m.author,
            version: m.version,
            generation_tool: m.generation_tool,
            variable_naming_convention: "structured",
            number_of_event_indicators: 0,
            co_simulation: CoSimulation {
                model_identifier: m.model_identifier,
                needs_execution_tool: c.needs_execution_tool,
                can_handle_variable_communication_step_size: c
                    .can_handle_variable_communication_step_size,
                can_interpolate_inputs: c.can_interpolate_inputs,
                max_output_derivative_order: c.max_output_derivative_order,
                can_run_asynchronuously: c.can_run_asynchronuously,
                can_be_instantiated_only_once_per_process: c
                    .can_be_instantiated_only_once_per_process,
                can_not_use_memory_management_functions: c.can_not_use_memory_management_functions,
                can_get_and_set_fmu_state: c.can_get_and_set_fmu_state,
                can_serialize_fmu_state: c.can_serialize_fmu_state,
                provides_directional_derivative: c.provides_directional_derivative,
            },
            unit_definitions: (!m.units.is_empty()).then(|| UnitDefinitions {
                units: m.units.iter().map(Unit::from).collect(),
            }),
            log_categories: (!m.log_categories.is_empty()).then(|| LogCategories {
                categories: m
                    .log_categories
                    .iter()
                    .map(|&(name, description)| Category { name, description })
                    .collect(),
            }),
            default_experiment: DefaultExperiment {
                start_time: real(de.start_time),
                stop_time: real(de.stop_time),
                tolerance: de.tolerance.map(real),
                step_size: real(de.step_size),
            },
            model_variables: ModelVariables {
                variables: m.variables.iter().map(ScalarVariable::from).collect(),
            },
            model_structure: ModelStructure {
                outputs: unknowns(|v| {
                    (v.causality == crate::Causality::Output).then_some(v.output_deps)
                }),
                initial_unknowns: unknowns(|v| v.is_initial_unknown().then_some(v.initial_deps)),
            },
        }
    }
}

impl<'a> From<&'a UnitDef> for Unit<'a> {
    fn from(u: &'a UnitDef) -> Self {
        Self {
            name: u.name,
            base_unit: BaseUnit {
                kg: nonzero(u.kg),
                m: nonzero(u.m),
                s: nonzero(u.s),
                a: nonzero(u.a),
                rad: nonzero(u.rad),
                factor: (u.factor != 1.0).then(|| real(u.factor)),
            },
        }
    }
}

impl<'a> From<&'a VarDecl> for ScalarVariable<'a> {
    fn from(v: &'a VarDecl) -> Self {
        // Validated: the start matches `ty`, Integer bounds are integral and in range.
        let (mut start_real, mut start_int, mut start_bool, mut start_str) =
            (None, None, None, None);
        match v.start {
            Some(Start::Real(x)) => start_real = Some(real(x)),
            Some(Start::Integer(i)) => start_int = Some(i),
            Some(Start::Boolean(b)) => start_bool = Some(b),
            Some(Start::String(s)) => start_str = Some(s),
            None => {}
        }
        let int_bound = |b: Option<f64>| b.map(|x| x as i32);
        let real_attrs = (v.ty == VarType::Real).then(|| RealAttrs {
            unit: v.unit,
            min: v.min.map(real),
            max: v.max.map(real),
            start: start_real,
        });
        let integer = (v.ty == VarType::Integer).then(|| IntegerAttrs {
            min: int_bound(v.min),
            max: int_bound(v.max),
            start: start_int,
        });
        let boolean = (v.ty == VarType::Boolean).then_some(StartOnly { start: start_bool });
        let string = (v.ty == VarType::String).then_some(StartOnly { start: start_str });
        Self {
            name: v.name,
            value_reference: v.vr,
            description: v.description,
            causality: v.causality.as_str(),
            variability: v.variability.as_str(),
            initial: v.initial.map(|i| i.as_str()),
            real: real_attrs,
            integer,
            boolean,
            string,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::real;

    #[test]
    fn reals_round_trip_exactly() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.1,
            0.159,
            -2.114,
            1e-9,
            1.0 / 3.0,
            6.02214076e23,
            f64::MIN_POSITIVE,
            f64::MAX,
            -1e-300,
            123_456_789.123_456_79,
            0.1 + 0.2,
        ] {
            let s = real(x);
            assert_eq!(
                s.parse::<f64>().unwrap().to_bits(),
                x.to_bits(),
                "{x} -> {s}"
            );
            assert!(s.len() <= 24, "{s} is not short");
        }
        assert_eq!(real(0.0), "0");
    }
}
