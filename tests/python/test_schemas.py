"""Every document in dist/ is valid against the schema its standard publishes, as
fmpy ships them: each SystemStructure.ssd of dist/*.ssp against SSP 1.0
(fmpy/ssp/schema/SystemStructureDescription.xsd), each modelDescription.xml of
dist/*.fmu against FMI 2.0 (fmpy/schema/fmi2/fmi2ModelDescription.xsd). Negative
cases check that the validation can fail."""

import copy
import pathlib
import zipfile

import fmpy
import pytest
from lxml import etree

from conftest import dist_dir, dist_file

FMPY = pathlib.Path(fmpy.__file__).parent
SSD_XSD = FMPY / "ssp" / "schema" / "SystemStructureDescription.xsd"
FMI2_XSD = FMPY / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
SSD_NS = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
SSC_NS = "{http://ssp-standard.org/SSP1/SystemStructureCommon}"
OMS_NS = "{https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd}"
SSPS = ["NhwmmVP.ssp", "NhwmmHIL.ssp", "NhwmmVP-contact.ssp", "NhwmmHIL-contact.ssp"]
FMUS = [
    "NhwmmContactPlant.fmu", "NhwmmController.fmu", "NhwmmGateway.fmu", "NhwmmPlant.fmu",
]


@pytest.fixture(scope="module")
def ssd_schema():
    return etree.XMLSchema(file=str(SSD_XSD))


@pytest.fixture(scope="module")
def fmi2_schema():
    return etree.XMLSchema(file=str(FMI2_XSD))


def read(archive: str, member: str) -> etree._ElementTree:
    with zipfile.ZipFile(archive) as z:
        return etree.ElementTree(etree.fromstring(z.read(member)))


def errors(schema, doc) -> str:
    schema.validate(doc)
    return "\n".join(str(e) for e in schema.error_log)


def test_every_package_of_dist_is_listed():
    assert sorted(p.name for p in dist_dir().glob("*.ssp")) == sorted(SSPS)
    assert set(FMUS) <= {p.name for p in dist_dir().glob("*.fmu")}


@pytest.mark.parametrize("name", SSPS)
def test_ssd_is_valid_ssp_1_0(ssd_schema, name):
    doc = read(dist_file(name), "SystemStructure.ssd")
    assert ssd_schema.validate(doc), errors(ssd_schema, doc)


@pytest.mark.parametrize("name", FMUS)
def test_model_description_is_valid_fmi_2_0(fmi2_schema, name):
    doc = read(dist_file(name), "modelDescription.xml")
    assert fmi2_schema.validate(doc), errors(fmi2_schema, doc)


@pytest.mark.parametrize("name", SSPS)
def test_ssd_carries_omsimulator_s_fixed_step_master(name):
    """OMSimulator's command line refuses a system without its annotation."""
    doc = read(dist_file(name), "SystemStructure.ssd")
    system = doc.getroot().find(SSD_NS + "System")
    assert system[-1].tag == SSD_NS + "Annotations"  # last, as the schema's sequence says
    annotation = system[-1].find(SSC_NS + "Annotation")
    assert annotation.get("type") == "org.openmodelica"
    master = annotation.find(f"{OMS_NS}Annotations/{OMS_NS}SimulationInformation/{OMS_NS}FixedStepMaster")
    assert master is not None and master.get("description") == "oms-ma"
    # the communication step of the FMUs' default experiment
    md = fmpy.read_model_description(dist_file("NhwmmPlant.fmu"))
    assert float(master.get("stepSize")) == float(md.defaultExperiment.stepSize)


def test_a_broken_ssd_is_refused(ssd_schema):
    """Negative cases: the annotation before the elements (where older OMSimulator
    versions wrote it), and a connection without its end connector."""
    doc = read(dist_file("NhwmmVP.ssp"), "SystemStructure.ssd")
    moved = copy.deepcopy(doc)
    system = moved.getroot().find(SSD_NS + "System")
    annotations = system.find(SSD_NS + "Annotations")
    system.remove(annotations)
    system.insert(0, annotations)
    assert not ssd_schema.validate(moved)
    assert "Elements': This element is not expected" in errors(ssd_schema, moved)
    cut = copy.deepcopy(doc)
    connection = cut.getroot().find(f"{SSD_NS}System/{SSD_NS}Connections/{SSD_NS}Connection")
    del connection.attrib["endConnector"]
    assert not ssd_schema.validate(cut)


def test_a_broken_model_description_is_refused(fmi2_schema):
    """Negative cases: no GUID, and a variable with an unknown causality."""
    doc = read(dist_file("NhwmmPlant.fmu"), "modelDescription.xml")
    no_guid = copy.deepcopy(doc)
    del no_guid.getroot().attrib["guid"]
    assert not fmi2_schema.validate(no_guid)
    assert "guid" in errors(fmi2_schema, no_guid)
    bad = copy.deepcopy(doc)
    bad.getroot().find("ModelVariables/ScalarVariable").set("causality", "sideways")
    assert not fmi2_schema.validate(bad)
