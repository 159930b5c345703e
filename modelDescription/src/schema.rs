//! The one serde model of the FMI 2.0 `modelDescription.xml` (the part this workspace
//! writes, plus `TypeDefinitions` to read other tools' FMUs): the writer
//! ([`crate::ModelInfo::to_xml`]) serializes it, and every reader (the packager's
//! checks, nhwmm-cosim's units, this crate's tests) deserializes it
//! ([`Document::from_xml`]), so the writer and the readers cannot drift apart.
//!
//! Fields are in schema element order (serialization follows it), `@` names are
//! attributes. Values are kept as the text of the XML (`unit`, `min`, `max`, `start`
//! of every type as strings), which rust-fmi's `fmi-schema` does not all keep. What
//! FMI 2.0 makes optional is `Option` or `#[serde(default)]`, and reading is lenient
//! (the header attributes default too: `fmi-schema` is the strict check), so that a
//! description from another tool, or a fragment, reads too. Optional parts that the
//! XSD forbids empty (`UnitDefinitions`, `LogCategories`, `Outputs`,
//! `InitialUnknowns`) are `None` when there is nothing to list.

use serde::{Deserialize, Serialize};

/// `fmiModelDescription`, the document.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "fmiModelDescription")]
pub struct Document {
    /// `fmiVersion`: `2.0`.
    #[serde(rename = "@fmiVersion", default)]
    pub fmi_version: String,
    /// `modelName`.
    #[serde(rename = "@modelName", default)]
    pub model_name: String,
    /// `guid`: `{...}`, the content hash (docs/conventions.md).
    #[serde(rename = "@guid", default)]
    pub guid: String,
    /// `description`.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    /// `author`.
    #[serde(rename = "@author", default, skip_serializing_if = "Option::is_none")]
    pub author: Option<String>,
    /// `version`.
    #[serde(rename = "@version", default, skip_serializing_if = "Option::is_none")]
    pub version: Option<String>,
    /// `generationTool`.
    #[serde(
        rename = "@generationTool",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub generation_tool: Option<String>,
    /// `variableNamingConvention` (`flat` when absent).
    #[serde(
        rename = "@variableNamingConvention",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variable_naming_convention: Option<String>,
    /// `numberOfEventIndicators`.
    #[serde(
        rename = "@numberOfEventIndicators",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub number_of_event_indicators: Option<u32>,
    /// `ModelExchange` (NhwmmPlant): FMI 2.0 §3.
    #[serde(
        rename = "ModelExchange",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub model_exchange: Option<ModelExchange>,
    /// `CoSimulation`: the interface the FMUs of this workspace implement.
    #[serde(
        rename = "CoSimulation",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub co_simulation: Option<CoSimulation>,
    /// `UnitDefinitions`.
    #[serde(
        rename = "UnitDefinitions",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub unit_definitions: Option<UnitDefinitions>,
    /// `TypeDefinitions` (not written here; read for units declared on a type).
    #[serde(
        rename = "TypeDefinitions",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub type_definitions: Option<TypeDefinitions>,
    /// `LogCategories`.
    #[serde(
        rename = "LogCategories",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub log_categories: Option<LogCategories>,
    /// `DefaultExperiment`.
    #[serde(
        rename = "DefaultExperiment",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub default_experiment: Option<DefaultExperiment>,
    /// `ModelVariables`.
    #[serde(rename = "ModelVariables", default)]
    pub model_variables: ModelVariables,
    /// `ModelStructure`.
    #[serde(rename = "ModelStructure", default)]
    pub model_structure: ModelStructure,
}

/// `CoSimulation`: the binary's name and its capability flags (FMI 2.0 section 4.3.1).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CoSimulation {
    /// `modelIdentifier`: the binary's file name without extension.
    #[serde(rename = "@modelIdentifier", default)]
    pub model_identifier: String,
    /// `needsExecutionTool`.
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    /// `canHandleVariableCommunicationStepSize`.
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
    /// `canInterpolateInputs`.
    #[serde(rename = "@canInterpolateInputs", default)]
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`.
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    pub max_output_derivative_order: u32,
    /// `canRunAsynchronuously` (sic, the standard's spelling).
    #[serde(rename = "@canRunAsynchronuously", default)]
    pub can_run_asynchronuously: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canNotUseMemoryManagementFunctions`.
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate`.
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
}

/// `ModelExchange`: the attributes of FMI 2.0 §3.3.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ModelExchange {
    /// `modelIdentifier`: the binary's name (the same as CoSimulation's here)
    #[serde(rename = "@modelIdentifier", default)]
    pub model_identifier: String,
    /// `needsExecutionTool`
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    /// `completedIntegratorStepNotNeeded`
    #[serde(rename = "@completedIntegratorStepNotNeeded", default)]
    pub completed_integrator_step_not_needed: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canNotUseMemoryManagementFunctions`
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate`
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
}

/// `UnitDefinitions`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct UnitDefinitions {
    /// The `Unit` elements.
    #[serde(rename = "Unit", default)]
    pub units: Vec<Unit>,
}

/// One `Unit`: its name and SI base-unit exponents.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Unit {
    /// `name`, as variables' `unit` attributes name it.
    #[serde(rename = "@name")]
    pub name: String,
    /// `BaseUnit`.
    #[serde(rename = "BaseUnit", default, skip_serializing_if = "Option::is_none")]
    pub base_unit: Option<BaseUnit>,
}

/// `BaseUnit`: the exponents of the SI base units (absent = 0) and the factor.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BaseUnit {
    /// kilogram exponent
    #[serde(rename = "@kg", default, skip_serializing_if = "Option::is_none")]
    pub kg: Option<i32>,
    /// metre exponent
    #[serde(rename = "@m", default, skip_serializing_if = "Option::is_none")]
    pub m: Option<i32>,
    /// second exponent
    #[serde(rename = "@s", default, skip_serializing_if = "Option::is_none")]
    pub s: Option<i32>,
    /// ampere exponent
    #[serde(rename = "@A", default, skip_serializing_if = "Option::is_none")]
    pub a: Option<i32>,
    /// radian exponent
    #[serde(rename = "@rad", default, skip_serializing_if = "Option::is_none")]
    pub rad: Option<i32>,
    /// `factor` (absent = 1), as text
    #[serde(rename = "@factor", default, skip_serializing_if = "Option::is_none")]
    pub factor: Option<String>,
}

/// `TypeDefinitions`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TypeDefinitions {
    /// The `SimpleType` elements.
    #[serde(rename = "SimpleType", default)]
    pub types: Vec<SimpleType>,
}

/// One `SimpleType`: its name and, for a Real type, its attributes (the unit).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SimpleType {
    /// `name`, as variables' `declaredType` attributes name it.
    #[serde(rename = "@name")]
    pub name: String,
    /// `Real`.
    #[serde(rename = "Real", default, skip_serializing_if = "Option::is_none")]
    pub real: Option<TypeAttributes>,
}

/// `LogCategories`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LogCategories {
    /// The `Category` elements.
    #[serde(rename = "Category", default)]
    pub categories: Vec<Category>,
}

/// One `Category`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Category {
    /// `name`, as `fmi2SetDebugLogging` takes it.
    #[serde(rename = "@name")]
    pub name: String,
    /// `description`.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
}

/// `DefaultExperiment`; the numbers as text (the writer's shortest round-trip form).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DefaultExperiment {
    /// `startTime`
    #[serde(
        rename = "@startTime",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub start_time: Option<String>,
    /// `stopTime`
    #[serde(rename = "@stopTime", default, skip_serializing_if = "Option::is_none")]
    pub stop_time: Option<String>,
    /// `tolerance`
    #[serde(
        rename = "@tolerance",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub tolerance: Option<String>,
    /// `stepSize`: the preferred communication step
    #[serde(rename = "@stepSize", default, skip_serializing_if = "Option::is_none")]
    pub step_size: Option<String>,
}

/// `ModelVariables`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ModelVariables {
    /// The `ScalarVariable` elements, in index order (index = position + 1).
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

/// One `ScalarVariable`: its attributes and its type element (exactly one of `real`,
/// `integer`, `boolean`, `string` in a valid description).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ScalarVariable {
    /// `name`
    #[serde(rename = "@name")]
    pub name: String,
    /// `valueReference`
    #[serde(rename = "@valueReference", default)]
    pub value_reference: u32,
    /// `description`
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    /// `causality` (`local` when absent)
    #[serde(
        rename = "@causality",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub causality: Option<String>,
    /// `variability` (`continuous` when absent)
    #[serde(
        rename = "@variability",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variability: Option<String>,
    /// `initial`
    #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<String>,
    /// `Real`
    #[serde(rename = "Real", default, skip_serializing_if = "Option::is_none")]
    pub real: Option<TypeAttributes>,
    /// `Integer`
    #[serde(rename = "Integer", default, skip_serializing_if = "Option::is_none")]
    pub integer: Option<TypeAttributes>,
    /// `Boolean`
    #[serde(rename = "Boolean", default, skip_serializing_if = "Option::is_none")]
    pub boolean: Option<TypeAttributes>,
    /// `String`
    #[serde(rename = "String", default, skip_serializing_if = "Option::is_none")]
    pub string: Option<TypeAttributes>,
}

/// The attributes of a `Real`, `Integer`, `Boolean` or `String` element (of a
/// variable or a `SimpleType`), as text; each type uses those the schema gives it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TypeAttributes {
    /// `declaredType`: a [`SimpleType`] name
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    /// `unit` (Real)
    #[serde(rename = "@unit", default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// `min` (Real, Integer)
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<String>,
    /// `max` (Real, Integer)
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<String>,
    /// `start`
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
    /// `derivative` (Real): the 1-based index of the state this is the derivative of
    #[serde(
        rename = "@derivative",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivative: Option<u32>,
}

/// `ModelStructure`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ModelStructure {
    /// `Outputs`
    #[serde(rename = "Outputs", default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Unknowns>,
    /// `Derivatives`: the state derivatives, in the order of the continuous states
    #[serde(
        rename = "Derivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivatives: Option<Unknowns>,
    /// `InitialUnknowns`
    #[serde(
        rename = "InitialUnknowns",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub initial_unknowns: Option<Unknowns>,
}

/// `Outputs` or `InitialUnknowns`: a non-empty list of `Unknown`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Unknowns {
    /// The `Unknown` elements.
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

impl Unknowns {
    /// `None` for an empty list (the XSD forbids an empty `Outputs`).
    pub fn non_empty(unknowns: Vec<Unknown>) -> Option<Self> {
        (!unknowns.is_empty()).then_some(Self { unknowns })
    }
}

/// One `Unknown`: the 1-based `index` of a variable and what it depends on.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Unknown {
    /// `index`: 1-based, into `ModelVariables`
    #[serde(rename = "@index")]
    pub index: u32,
    /// `dependencies`: 1-based indices, space separated; absent = depends on all,
    /// empty = on none (FMI 2.0 section 2.2.8)
    #[serde(
        rename = "@dependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies: Option<String>,
}

impl Document {
    /// Parses a `modelDescription.xml` (unknown elements and attributes are ignored).
    pub fn from_xml(xml: &str) -> Result<Self, quick_xml::DeError> {
        quick_xml::de::from_str(xml)
    }
}
