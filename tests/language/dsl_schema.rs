//! The book's problem file reference (`book/src/yaml_reference.md`) lists
//! exactly the keys the reader accepts: every table marked
//! `<!-- keys: NAME -->` has one row per entry of `crocus::dsl::spec::NAME`,
//! in both directions, and each residual's row names all its keys.

use std::collections::BTreeSet;

use crocus::dsl::spec;

fn reference() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/book/src/yaml_reference.md")).unwrap()
}

/// The rows (cells) of the table after the marker `<!-- keys: name -->`.
fn table(text: &str, name: &str) -> Vec<Vec<String>> {
    let marker = format!("<!-- keys: {name} -->");
    let start = text.find(&marker).unwrap_or_else(|| panic!("no table marked {marker}"));
    text[start + marker.len()..]
        .lines()
        .skip_while(|l| l.trim().is_empty())
        .take_while(|l| l.trim_start().starts_with('|'))
        .skip(2)
        .map(|l| {
            l.trim()
                .trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

/// The first `code` span of a cell.
fn key(cell: &str) -> Option<String> {
    let a = cell.find('`')?;
    let b = cell[a + 1..].find('`')?;
    Some(cell[a + 1..a + 1 + b].to_string())
}

fn check(text: &str, name: &str, keys: &[&str]) {
    let documented: BTreeSet<String> = table(text, name)
        .iter()
        .filter_map(|r| key(&r[0]))
        .filter(|k| !k.starts_with('['))
        .collect();
    let code: BTreeSet<String> = keys.iter().map(|k| k.to_string()).collect();
    let missing: Vec<_> = code.difference(&documented).collect();
    let extra: Vec<_> = documented.difference(&code).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "{name}: keys the reader accepts but the reference omits: {missing:?}; documented but unknown: {extra:?}"
    );
}

#[test]
fn every_section_matches_the_reader() {
    let text = reference();
    let sections: [(&str, &[&str]); 23] = [
        ("TOP_KEYS", spec::TOP_KEYS),
        ("ROBOT_KEYS", spec::ROBOT_KEYS),
        ("CONTACT_DEFAULT_KEYS", spec::CONTACT_DEFAULT_KEYS),
        ("CONTACT_KEYS", spec::CONTACT_KEYS),
        ("IMPACT_KEYS", spec::IMPACT_KEYS),
        ("REPEAT_KEYS", spec::REPEAT_KEYS),
        ("CONTACT_PHASE_KEYS", spec::CONTACT_PHASE_KEYS),
        ("SWING_KEYS", spec::SWING_KEYS),
        ("COM_KEYS", &[spec::COM_WORDS, spec::COM_KEYS].concat()),
        ("IMPULSE_PHASE_KEYS", spec::IMPULSE_PHASE_KEYS),
        ("MODEL_PHASE_KEYS", spec::MODEL_PHASE_KEYS),
        ("SCHEDULE_PHASE_KEYS", spec::SCHEDULE_PHASE_KEYS),
        ("COST_KEYS", spec::COST_KEYS),
        ("ACTIVATIONS", spec::ACTIVATIONS),
        ("STATE_GROUPS", spec::STATE_GROUPS),
        ("SOLVER_KEYS", spec::SOLVER_KEYS),
        ("NOISE_KEYS", spec::NOISE_KEYS),
        ("MEASUREMENT_KEYS", spec::MEASUREMENT_KEYS),
        ("CONTACT_NOISE_KEYS", spec::CONTACT_NOISE_KEYS),
        ("OUTPUT_KEYS", spec::OUTPUT_KEYS),
        ("QP_KEYS", spec::QP_KEYS),
        (
            "CONSTRAINTS",
            &spec::CONSTRAINTS.iter().map(|(k, _)| *k).collect::<Vec<_>>(),
        ),
        (
            "RESIDUALS",
            &spec::RESIDUALS.iter().map(|(k, _)| *k).collect::<Vec<_>>(),
        ),
    ];
    for (name, keys) in sections {
        check(&text, name, keys);
    }
}

#[test]
fn each_residual_row_names_its_keys() {
    let text = reference();
    let rows = table(&text, "RESIDUALS");
    for (kind, keys) in spec::RESIDUALS {
        let row = rows
            .iter()
            .find(|r| key(&r[0]).as_deref() == Some(kind))
            .unwrap_or_else(|| panic!("no row for residual {kind}"));
        for k in *keys {
            assert!(
                row[1].contains(&format!("`{k}`")),
                "residual {kind}: the reference does not name `{k}`"
            );
        }
    }
}

#[test]
fn each_constraint_row_names_its_keys() {
    let text = reference();
    let rows = table(&text, "CONSTRAINTS");
    for (kind, keys) in spec::CONSTRAINTS {
        let row = rows
            .iter()
            .find(|r| key(&r[0]).as_deref() == Some(kind))
            .unwrap_or_else(|| panic!("no row for constraint {kind}"));
        for k in *keys {
            assert!(
                row[1].contains(&format!("`{k}`")),
                "constraint {kind}: the reference does not name `{k}`"
            );
        }
    }
}

/// The words of the solver's and the noise's enumerated keys are in their rows.
#[test]
fn each_word_of_the_solver_section_is_documented() {
    let text = reference();
    for (name, k, words) in [
        ("SOLVER_KEYS", "kind", spec::SOLVER_KINDS),
        ("SOLVER_KEYS", "warm_start", spec::WARM_STARTS),
        ("SOLVER_KEYS", "recursion", spec::RECURSIONS),
        ("MEASUREMENT_KEYS", "form", spec::MEASUREMENT_FORMS),
        ("CONTACT_NOISE_KEYS", "model", spec::CONTACT_NOISE_MODELS),
    ] {
        let rows = table(&text, name);
        let row = rows
            .iter()
            .find(|r| key(&r[0]).as_deref() == Some(k))
            .unwrap_or_else(|| panic!("{name}: no row for `{k}`"));
        for w in words {
            assert!(
                row[1].contains(&format!("`{w}`")),
                "{name}.{k}: `{w}` is not documented"
            );
        }
    }
}
