//! docs/model.md is up to date with the declarations: its generated tables equal what
//! `nhwmm docs` makes from the packaged FMUs (`dist/`, or `$NHWMM_DIST`, which
//! `tools/test.sh` writes before `cargo test`).

use nhwmm_tools::model_md::{self, MODEL_MD};
use nhwmm_tools::workspace::{default_manifest, Workspace};
use std::path::PathBuf;

#[test]
fn model_md_tables_match_the_declarations() {
    let root = Workspace::discover(&default_manifest()).unwrap().root;
    let dist = std::env::var_os("NHWMM_DIST")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("dist"));
    let blocks = model_md::blocks_from_dist(&dist).unwrap();
    let text = std::fs::read_to_string(root.join(MODEL_MD)).unwrap();
    let stale = model_md::stale(&text, &blocks).unwrap();
    assert!(
        stale.is_empty(),
        "{MODEL_MD} is out of date with the FMUs' declarations ({}): run `cargo run --release -p nhwmm-tools -- docs`",
        stale.join(", ")
    );
    // and so every variable of every FMU is in it, one row each
    for id in model_md::FMUS {
        let doc = model_md::read_fmu(&dist.join(format!("{id}.fmu")), id).unwrap();
        let block = blocks
            .iter()
            .find(|b| b.name == format!("{id} variables"))
            .unwrap();
        assert_eq!(block.body.lines().count(), 2 + doc.variables.len(), "{id}");
        for v in &doc.variables {
            let row = format!("| `{}` |", v.name);
            assert!(
                block.body.contains(&row) && text.contains(&row),
                "{id}.{}",
                v.name
            );
        }
    }
    // the contact plant: every variable NhwmmPlant lacks, or declares otherwise
    let contact = model_md::read_fmu(
        &dist.join(format!("{}.fmu", model_md::CONTACT_PLANT)),
        model_md::CONTACT_PLANT,
    )
    .unwrap();
    let block = blocks
        .iter()
        .find(|b| b.name == format!("{} variables", model_md::CONTACT_PLANT))
        .unwrap();
    for name in [
        "mu",
        "solref_timeconst",
        "caster_rr",
        "slip_R",
        "N_caster",
        "slipping",
        "max_substep",
    ] {
        assert!(contact.variables.iter().any(|v| v.name == name), "{name}");
        assert!(block.body.contains(&format!("| `{name}` |")), "{name}");
    }
    assert!(
        !block.body.contains("| `tau_R` |"),
        "NhwmmPlant's own rows repeated"
    );
}
