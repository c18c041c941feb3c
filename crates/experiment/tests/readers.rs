//! The readers of the documents a run starts from, the rule set (`rules.json`) and the
//! experiment file, on arbitrary and mutated input (issue 13): they never panic, and
//! either give a value that is valid (it validates again and round-trips) or an error
//! whose message starts with the file's path. Case counts are small so that the test
//! runs in seconds in release.

use std::path::Path;

use gaitlab_core::oct1b::EMBEDDED_URDF_LABEL;
use gaitlab_core::progress::Silent;
use gaitlab_core::robot::RobotSpec;
use gaitlab_experiment::ExperimentFile;
use gaitlab_lab::learning::{learn, LearningParams};
use gaitlab_lab::ruleset::RuleSetFile;
use proptest::prelude::*;

const RULES: &str = "some/dir/rules.json";
const EXPERIMENT: &str = "some/dir/e.toml";

/// A real rule set (a short learning run), as `learn` writes it.
fn valid_rules() -> String {
    let run = learn(
        &RobotSpec::oct1b(),
        &LearningParams::default(),
        7,
        3,
        &Silent,
    );
    RuleSetFile::from_run(&run, EMBEDDED_URDF_LABEL)
        .to_json()
        .unwrap()
}

fn valid_experiment() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/paper.toml"),
    )
    .unwrap()
}

/// Check the rule-set reader's contract on `text`.
fn rules_contract(text: &str) -> Result<(), TestCaseError> {
    match RuleSetFile::from_json(text, Path::new(RULES)) {
        Ok(file) => {
            prop_assert!(file.params.validate().is_ok());
            prop_assert!(file.system().is_ok());
            let again = RuleSetFile::from_json(&file.to_json().unwrap(), Path::new(RULES));
            prop_assert_eq!(again.ok(), Some(file));
        }
        Err(e) => {
            let m = e.to_string();
            prop_assert!(m.starts_with(RULES), "{}", m);
            prop_assert!(m.len() < 2_000, "a long message: {} bytes", m.len());
        }
    }
    Ok(())
}

/// Check the experiment reader's contract on `text`.
fn experiment_contract(text: &str) -> Result<(), TestCaseError> {
    match ExperimentFile::from_toml(text, Path::new(EXPERIMENT)) {
        Ok(file) => prop_assert!(file.validate().is_ok()),
        Err(e) => {
            let m = e.to_string();
            prop_assert!(m.starts_with(EXPERIMENT), "{}", m);
            prop_assert!(m.len() < 2_000, "a long message: {} bytes", m.len());
        }
    }
    Ok(())
}

/// One edit of a text: replace, delete or insert a short run of characters at a
/// position given as a fraction of its length.
#[derive(Clone, Debug)]
enum Edit {
    Replace(f64, String),
    Delete(f64, usize),
    Insert(f64, String),
}

fn edit() -> impl Strategy<Value = Edit> {
    let piece = prop_oneof![
        "[0-9eE+.-]{1,6}",
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("0".to_string()),
        Just("\"../x\"".to_string()),
        any::<String>(),
    ];
    prop_oneof![
        (0.0..1.0f64, piece.clone()).prop_map(|(at, s)| Edit::Replace(at, s)),
        (0.0..1.0f64, 1..40usize).prop_map(|(at, n)| Edit::Delete(at, n)),
        (0.0..1.0f64, piece).prop_map(|(at, s)| Edit::Insert(at, s)),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for e in edits {
        let at = |f: f64, len: usize| ((f * len as f64) as usize).min(len);
        match e {
            Edit::Replace(f, s) => {
                let i = at(*f, chars.len());
                let end = (i + s.chars().count()).min(chars.len());
                chars.splice(i..end, s.chars());
            }
            Edit::Delete(f, n) => {
                let i = at(*f, chars.len());
                let end = (i + n).min(chars.len());
                chars.drain(i..end);
            }
            Edit::Insert(f, s) => {
                let i = at(*f, chars.len());
                chars.splice(i..i, s.chars());
            }
        }
    }
    chars.into_iter().collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn the_rule_set_reader_never_panics_on_arbitrary_text(text in any::<String>()) {
        rules_contract(&text)?;
    }

    #[test]
    fn the_experiment_reader_never_panics_on_arbitrary_text(text in any::<String>()) {
        experiment_contract(&text)?;
    }

    #[test]
    fn the_rule_set_reader_never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("rules.json");
        std::fs::write(&p, &bytes).unwrap();
        if let Err(e) = gaitlab_lab::inputs::read_rule_set(&p) {
            let m = e.to_string();
            prop_assert!(m.contains(&p.display().to_string()), "{}", m);
        }
    }
}

proptest! {
    // Each case parses a whole rule set; fewer of them.
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn mutated_rule_sets_are_valid_or_named(edits in proptest::collection::vec(edit(), 1..4)) {
        thread_local!(static VALID: String = valid_rules());
        let text = VALID.with(|v| apply(v, &edits));
        rules_contract(&text)?;
    }

    #[test]
    fn mutated_experiment_files_are_valid_or_named(edits in proptest::collection::vec(edit(), 1..4)) {
        thread_local!(static VALID: String = valid_experiment());
        let text = VALID.with(|v| apply(v, &edits));
        experiment_contract(&text)?;
    }

    #[test]
    fn rule_sets_with_a_number_replaced_are_valid_or_named(
        which in 0.0..1.0f64,
        value in prop_oneof![any::<f64>(), Just(1e308), Just(-1e308), Just(0.0), -1e3..1e3f64],
    ) {
        thread_local!(static VALID: String = valid_rules());
        let text = VALID.with(|v| {
            // The positions of the numbers of the document.
            let starts: Vec<usize> = v
                .char_indices()
                .filter(|&(i, c)| (c.is_ascii_digit() || c == '-')
                    && v[..i].ends_with(": "))
                .map(|(i, _)| i)
                .collect();
            let i = starts[((which * starts.len() as f64) as usize).min(starts.len() - 1)];
            let end = i + v[i..].find([',', '\n', ']']).unwrap_or(v.len() - i);
            let number = if value.is_finite() { format!("{value:?}") } else { "1e999".into() };
            format!("{}{}{}", &v[..i], number, &v[end..])
        });
        rules_contract(&text)?;
    }
}
