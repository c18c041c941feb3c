//! `--quiet` on every long command: the progress bar (drawn only on a terminal, so these
//! tests run the binary on a pseudo-terminal with util-linux's `script`) is shown
//! without it and absent with it, while the results on stdout stay.

mod common;
use common::*;

use std::path::Path;
use std::process::Command;

/// The commands that run long enough to show progress; each takes `--quiet`.
const LONG: [&str; 7] = [
    "learn",
    "vet",
    "experiment",
    "calibrate",
    "converge",
    "stability",
    "deploy",
];

/// What `gaitlab ARGS` writes to a terminal (stdout and stderr both), run under
/// `script` so that indicatif sees a terminal and draws its bars; the command must exit
/// with `code`.
fn on_a_terminal(args: &[&str], code: i32) -> String {
    let command: Vec<String> = std::iter::once(env!("CARGO_BIN_EXE_gaitlab"))
        .chain(args.iter().copied())
        .map(|a| {
            assert!(
                a.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./=".contains(c)),
                "argument {a:?} needs quoting"
            );
            a.to_string()
        })
        .collect();
    let o = Command::new("script")
        .args(["-qec", &command.join(" "), "/dev/null"])
        .output()
        .expect("util-linux `script` runs (Debian's bsdutils, an essential package)");
    assert_eq!(o.status.code(), Some(code), "{}{}", stdout(&o), stderr(&o));
    stdout(&o)
}

/// A bar was drawn: indicatif's line clearing, and the unit it counts.
fn has_bar(transcript: &str, unit: &str) -> bool {
    transcript.contains("\x1b[2K") && transcript.contains(&format!(" {unit} ("))
}

/// A short task: `learn` and `vet` with it take a fraction of a second.
fn short_experiment(dir: &Path) -> std::path::PathBuf {
    write(
        dir,
        "short.toml",
        "name = \"short\"\nseeds = [1, 2]\nepisodes = 6\n[task]\nmax_steps = 20\n",
    )
}

#[test]
fn every_long_command_takes_quiet_with_the_same_help() {
    for cmd in LONG {
        let o = gaitlab(&[cmd, "--help"]);
        assert!(o.status.success(), "{cmd}: {}", stderr(&o));
        let help = stdout(&o);
        // The flag's help, on its line or (long help) the lines under it.
        let (_, after) = help
            .split_once("--quiet")
            .unwrap_or_else(|| panic!("`gaitlab {cmd}` has no --quiet:\n{help}"));
        let text = after.split("\n  -").next().unwrap();
        assert!(text.contains("Hide the progress bar"), "{cmd}: {text}");
    }
}

#[test]
fn learn_and_vet_show_their_bars_unless_quiet() {
    let dir = tempfile::tempdir().unwrap();
    let exp = short_experiment(dir.path());
    let learn = |out: &str, quiet: bool| {
        let out = dir.path().join(out);
        let mut args = vec![
            "learn",
            "--seed",
            "1",
            "--experiment",
            s(&exp),
            "--out",
            s(&out),
        ];
        if quiet {
            args.push("--quiet");
        }
        on_a_terminal(&args, 0)
    };
    let loud = learn("a", false);
    assert!(has_bar(&loud, "episodes"), "no bar: {loud:?}");
    let quiet = learn("b", true);
    assert!(
        !has_bar(&quiet, "episodes") && !quiet.contains('\x1b'),
        "{quiet:?}"
    );
    assert!(quiet.starts_with("seed 1: goal reached"), "{quiet:?}");

    let rules = dir.path().join("a").join("rules.json");
    let vet = |out: &str, quiet: bool| {
        let out = dir.path().join(out);
        let mut args = vec![
            "vet",
            "--rules",
            s(&rules),
            "--out",
            s(&out),
            "--stop-at-fall",
        ];
        if quiet {
            args.push("--quiet");
        }
        // This rule set of 6 episodes fails its vetting: exit status 2.
        on_a_terminal(&args, 2)
    };
    let loud = vet("va", false);
    // The bar says what it counts, trials × max_steps commands, and fills although the
    // trial stopped at its first fall.
    assert!(has_bar(&loud, "commands"), "no bar: {loud:?}");
    assert!(loud.contains("1 trial × 20 commands"), "{loud:?}");
    assert!(
        loud.contains("] 20/20 commands"),
        "the bar did not fill: {loud:?}"
    );
    let stopped = std::fs::read_to_string(dir.path().join("va").join("steps.csv")).unwrap();
    assert!(
        stopped.lines().count() - 1 < 20,
        "the trial did not stop early"
    );
    let quiet = vet("vb", true);
    assert!(
        !has_bar(&quiet, "commands") && !quiet.contains('\x1b'),
        "{quiet:?}"
    );
    assert!(quiet.contains("Report in"), "{quiet:?}");
}

#[test]
fn experiment_shows_its_bar_unless_quiet() {
    let dir = tempfile::tempdir().unwrap();
    let exp = short_experiment(dir.path());
    let loud = on_a_terminal(
        &["experiment", s(&exp), "--out", s(&dir.path().join("a"))],
        0,
    );
    assert!(has_bar(&loud, "episodes"), "no bar: {loud:?}");
    let quiet = on_a_terminal(
        &[
            "experiment",
            s(&exp),
            "--out",
            s(&dir.path().join("b")),
            "--quiet",
        ],
        0,
    );
    assert!(!quiet.contains('\x1b'), "{quiet:?}");
    assert!(quiet.contains("Outputs in"), "{quiet:?}");
    // Off a terminal too, --quiet leaves stderr empty.
    let o = gaitlab(&[
        "experiment",
        s(&exp),
        "--out",
        s(&dir.path().join("c")),
        "--quiet",
    ]);
    assert!(o.status.success() && o.stderr.is_empty(), "{}", stderr(&o));
}
