//! Reading back what rust-fmi's `fmi-schema` drops from a modelDescription.xml: the
//! `unit`, `min`, `max` and String `start` attributes, and whether a ModelStructure
//! `dependencies` is absent or empty. One serde mirror of that part of the FMI 2.0
//! schema, shared by the packager's checks (`nhwmm-tools`) and this crate's tests.

use serde::Deserialize;

/// The parts of `fmiModelDescription` read here.
#[derive(Debug, Clone, Deserialize)]
pub struct Raw {
    #[serde(rename = "ModelVariables")]
    pub vars: RawVars,
    #[serde(rename = "ModelStructure", default)]
    pub structure: RawStructure,
}

/// `ModelVariables`.
#[derive(Debug, Clone, Deserialize)]
pub struct RawVars {
    #[serde(rename = "ScalarVariable", default)]
    pub vars: Vec<RawVar>,
}

/// One `ScalarVariable`: its name and the attributes of its type element.
#[derive(Debug, Clone, Deserialize)]
pub struct RawVar {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "Real")]
    pub real: Option<RawTyped>,
    #[serde(rename = "Integer")]
    pub integer: Option<RawTyped>,
    #[serde(rename = "Boolean")]
    pub boolean: Option<RawTyped>,
    #[serde(rename = "String")]
    pub string: Option<RawTyped>,
}

/// The attributes of a `Real`, `Integer`, `Boolean` or `String` element, as text.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct RawTyped {
    #[serde(rename = "@unit")]
    pub unit: Option<String>,
    #[serde(rename = "@start")]
    pub start: Option<String>,
    #[serde(rename = "@min")]
    pub min: Option<String>,
    #[serde(rename = "@max")]
    pub max: Option<String>,
}

/// `ModelStructure`.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct RawStructure {
    #[serde(rename = "Outputs")]
    pub outputs: Option<RawUnknowns>,
    #[serde(rename = "InitialUnknowns")]
    pub initial_unknowns: Option<RawUnknowns>,
}

/// `Outputs` or `InitialUnknowns`.
#[derive(Debug, Clone, Deserialize)]
pub struct RawUnknowns {
    #[serde(rename = "Unknown")]
    pub unknowns: Vec<RawUnknown>,
}

/// One `Unknown`: its 1-based `index` and its `dependencies` attribute, if any.
#[derive(Debug, Clone, Deserialize)]
pub struct RawUnknown {
    #[serde(rename = "@index")]
    pub index: u32,
    #[serde(rename = "@dependencies")]
    pub dependencies: Option<String>,
}

/// Parses the attributes above out of `xml`.
pub fn raw(xml: &str) -> Result<Raw, quick_xml::DeError> {
    quick_xml::de::from_str(xml)
}
