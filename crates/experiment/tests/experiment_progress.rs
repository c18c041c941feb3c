//! An experiment's progress: the vetting ticks exactly the command budget it
//! announces (seeds × trials × max_steps per pass: the nominal robot, each sweep value,
//! each family robot), on a fresh run and on a `--resume` that reads every unit back,
//! so the command's bar fills either way.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use gaitlab_core::progress::{Phase, Progress};
use gaitlab_experiment::{self as experiment, resume, ExperimentFile};

/// Two seeds, vetted with stop-at-fall (trials end early), a sweep of two values and a
/// family of two robots: every kind of vetting unit, in seconds.
const SMALL: &str = "name = \"small\"\nseeds = [1, 2]\nepisodes = 4\n\n[task]\nmax_steps = 12\n\n\
[vet]\nstop_at_fall = true\n\n\
[sweep]\nparameter = \"friction\"\nvalues = [0.6, 1.0]\n\n\
[family]\nrobots = 2\nseed = 3\n\n[family.set]\nfriction = [0.5, 1.1]\n";

/// The vetting's announced budget and the ticks after it started (the commands).
#[derive(Default)]
struct Vetting {
    started: AtomicBool,
    budget: AtomicU64,
    ticks: AtomicU64,
}

impl Progress for Vetting {
    fn start(&self, phase: Phase, units: u64) {
        if phase == Phase::Vetting {
            self.budget.store(units, Ordering::Relaxed);
            self.started.store(true, Ordering::Relaxed);
        }
    }

    fn tick(&self) {
        if self.started.load(Ordering::Relaxed) {
            self.ticks.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// Run (or resume) the experiment in `out`: (the announced budget, the commands ticked).
fn run(exp: &ExperimentFile, out: &std::path::Path, resuming: bool) -> (u64, u64) {
    resume::prepare(out, exp, resume::Entry::Run { resume: resuming }).unwrap();
    let v = Vetting::default();
    experiment::run(exp, out, &v).unwrap();
    (v.budget.into_inner(), v.ticks.into_inner())
}

#[test]
fn the_vetting_ticks_its_whole_budget_fresh_and_resumed() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("small.toml");
    std::fs::write(&file, SMALL).unwrap();
    let exp = ExperimentFile::load(&file).unwrap();
    let out = dir.path().join("out");
    // 2 seeds × 1 trial × 12 commands, for the nominal robot, 2 values and 2 robots.
    let expected = 2 * 12 * (1 + 2 + 2);
    assert_eq!(run(&exp, &out, false), (expected, expected));
    // Every unit is complete: all read back, and the bar still fills.
    assert_eq!(run(&exp, &out, true), (expected, expected));
}
