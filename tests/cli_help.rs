//! The help: `gaitlab --help` lists every command on one line, a one-sentence summary
//! under 100 characters, and the long text is under `gaitlab CMD --help`. The commands
//! are read from the help itself, so a command added later is held to the same rule.

mod common;
use common::*;

/// The (name, summary) lines of the top-level help's command list, and every line of
/// that list as printed.
fn command_list() -> (Vec<(String, String)>, Vec<String>) {
    let o = gaitlab(&["--help"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let help = stdout(&o);
    let (_, list) = help.split_once("Commands:\n").expect("a command list");
    let lines: Vec<String> = list
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::to_string)
        .collect();
    let commands = lines
        .iter()
        .filter_map(|l| {
            let l = l.strip_prefix("  ")?;
            let (name, summary) = l.split_once("  ")?;
            (!name.starts_with(' ')).then(|| (name.to_string(), summary.trim().to_string()))
        })
        .filter(|(name, _)| name != "help")
        .collect();
    (commands, lines)
}

#[test]
fn the_top_level_help_lists_each_command_on_one_line() {
    let (commands, lines) = command_list();
    // Every line of the list is one command (none wraps onto a second line).
    assert_eq!(commands.len() + 1, lines.len(), "{lines:#?}");
    for expected in ["learn", "vet", "experiment", "deploy", "export-mjcf"] {
        assert!(
            commands.iter().any(|(n, _)| n == expected),
            "{expected} missing: {lines:#?}"
        );
    }
}

#[test]
fn every_command_has_a_one_sentence_summary_and_its_long_help() {
    let (commands, _) = command_list();
    assert!(commands.len() >= 12, "{commands:?}");
    for (name, summary) in &commands {
        assert!(!summary.is_empty(), "{name}: no summary");
        assert!(
            summary.chars().count() < 100,
            "{name}: summary of {} characters: {summary}",
            summary.chars().count()
        );
        // One sentence: no full stop followed by another sentence.
        let next_sentence = summary
            .match_indices(". ")
            .any(|(i, _)| summary[i + 2..].starts_with(|c: char| c.is_uppercase()));
        assert!(!next_sentence, "{name}: more than one sentence: {summary}");
        // `gaitlab CMD --help` starts with the summary and goes on with the long text.
        let o = gaitlab(&[name, "--help"]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let long = stdout(&o);
        assert!(long.starts_with(summary.as_str()), "{name}:\n{long}");
        let before_usage = long.split("Usage:").next().unwrap();
        assert!(
            before_usage.trim().len() > summary.len(),
            "{name}: no long text under the summary:\n{long}"
        );
    }
}
