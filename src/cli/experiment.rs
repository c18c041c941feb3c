//! `gaitlab experiment`: an experiment file run by the lab (learning, vetting, sweeps,
//! families; with arms, a comparison of boat models), its table printed. The progress
//! bar follows the phases.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use clap::Args;

use super::args::set_help;
use super::args::Seeds;
use super::common::QuietArgs;
use super::progress::{progress, ExperimentBar};
use super::signals;
use super::slurm::{self, ExperimentLine, SlurmArgs};
use gaitlab_core::progress::Progress;
use gaitlab_experiment::resume::Entry;
use gaitlab_experiment::slurm::shell_quote;
use gaitlab_experiment::{self as experiment, ExperimentFile};
use gaitlab_experiment::{comparison, resume, Part, Shard};
use gaitlab_lab::calibration::load_params;
use gaitlab_physics::overrides::Overrides;

/// Run an experiment file: learning per seed, vetting on physics, sweep, family, arms.
///
/// One learning run per seed on the boat model (the paper: 10 seeds x 90 episodes),
/// then each learned rule set vetted on the physics model (the transfer table; paper: 7
/// of 10 ran the real robot), an optional sweep of one model parameter and an optional
/// family of perturbed robots. Prints the table; writes summary.csv, summary.md, every
/// run's outputs in seed-<n>/ and its vetting in seed-<n>/vet/. With [[arm]] tables
/// (experiments/reality-gap.toml) it does all of this once per boat model, in <arm>/,
/// and writes comparison.md, .csv and .svg. Each unit of work is marked complete
/// (complete.json) once written: an interrupted run continues with --resume.
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    /// The experiment file, e.g. experiments/paper.toml.
    pub file: PathBuf,
    /// Output directory [default: results/<name>]. It must be new or empty, unless
    /// --resume continues the run of this experiment it holds.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Continue an interrupted run of this experiment in its output directory: complete
    /// units (a seed's learning, a vetting, a sweep value, a family robot) are read back,
    /// the rest is done; the outputs are those of an uninterrupted run, byte for byte.
    /// Refused if the directory holds a run of another experiment (or other flags).
    #[arg(long)]
    pub resume: bool,
    /// Override a model parameter of the physics model the rule sets are vetted on,
    /// NAME=VALUE, repeatable; replaces the same name in the file's [set] table.
    #[arg(long = "set", value_name = "NAME=VALUE", long_help = set_help())]
    pub set: Vec<String>,
    /// Boat parameter file (`[boat]` table, e.g. written by `gaitlab calibrate`);
    /// replaces the experiment's `[boat]` table (arms that name their own keep them).
    #[arg(long = "boat-params", value_name = "FILE")]
    pub boat_params: Option<PathBuf>,
    /// Run these seeds instead of the file's `seeds`: a range `11-40`, a list `1,4,7`,
    /// or both `1-3,9`. The outputs record them as the file's seeds would be.
    #[arg(long, value_name = "SEEDS")]
    pub seeds: Option<Seeds>,
    /// Run only part K of N of the work (1 <= K <= N): the units numbered round-robin,
    /// seeds' learning and vetting, then sweep values and family robots (docs/cluster.md),
    /// into the same --out layout, which several shards may share; no table is written
    /// (--merge writes them). Resumable: complete units are kept. A sweep or family unit
    /// needs every seed learned: if other shards have not learned theirs yet, it is left
    /// pending, and running the shard again afterwards does it.
    #[arg(long, value_name = "K/N", value_parser = Shard::parse, conflicts_with_all = ["resume", "merge"])]
    pub shard: Option<Shard>,
    /// Write the tables and plots (summary, sweep, family, comparison) of a run whose
    /// units the shards have all completed in --out, byte for byte those of the
    /// unsharded run; refused, naming them, if any unit is not complete. Nothing is
    /// learned or vetted.
    #[arg(long, conflicts_with = "resume")]
    pub merge: bool,
    #[command(flatten)]
    pub progress: QuietArgs,
    /// `--slurm` and its flags (src/cli/slurm.rs).
    #[command(flatten)]
    pub slurm: SlurmArgs,
}

/// The command line that continues this run: this one, with `--resume`.
fn resume_command() -> String {
    resume_line(std::env::args().skip(1).collect())
}

/// `gaitlab ARGS`, with `--resume` unless given (or a shard or merge: resumed by running
/// it again), each argument quoted for the shell.
fn resume_line(mut args: Vec<String>) -> String {
    let again = ["--resume", "--merge"]
        .iter()
        .any(|f| args.iter().any(|a| a == f))
        || args.iter().any(|a| a.starts_with("--shard"));
    if !again {
        args.push("--resume".into());
    }
    let quoted: Vec<String> = args.iter().map(|a| shell_quote(a)).collect();
    format!("gaitlab {}", quoted.join(" "))
}

/// The experiment as `--slurm` passes it on to the jobs; the flags it cannot take
/// refused.
fn slurm_line(a: &ExperimentArgs) -> Result<ExperimentLine<'_>> {
    // The jobs run the shards and the merge themselves, and continue a run begun in --out.
    for (given, flag) in [
        (a.shard.is_some(), "--shard"),
        (a.merge, "--merge"),
        (a.resume, "--resume"),
    ] {
        if given {
            anyhow::bail!(
                "--slurm with {flag}: the jobs it writes run every shard and the merge themselves, and a run begun in --out is continued without --resume (complete units are skipped); give --slurm without {flag}"
            );
        }
    }
    Ok(ExperimentLine {
        file: &a.file,
        seeds: a.seeds.as_ref(),
        set: &a.set,
        boat_params: a.boat_params.as_deref(),
    })
}

/// The whole run's, or a part's, markdown table (`None` for a part).
fn run_part(
    exp: &ExperimentFile,
    out: &Path,
    progress: &dyn Progress,
    part: &mut Part,
) -> Result<Option<String>> {
    Ok(if exp.arms.is_empty() {
        experiment::run_part(exp, out, progress, part)?.map(|r| r.markdown())
    } else {
        comparison::run_part(exp, out, progress, part)?.map(|c| c.markdown())
    })
}

/// Unit directories relative to `out`, the first ten and a count of the rest.
fn listed(out: &Path, dirs: &[PathBuf]) -> String {
    let mut names: Vec<String> = dirs
        .iter()
        .take(10)
        .map(|d| d.strip_prefix(out).unwrap_or(d).display().to_string())
        .collect();
    if dirs.len() > 10 {
        names.push(format!("and {} more", dirs.len() - 10));
    }
    names.join(", ")
}

pub fn run(a: ExperimentArgs) -> Result<()> {
    let mut exp = ExperimentFile::load(&a.file)?;
    if let Some(Seeds(seeds)) = &a.seeds {
        exp.seeds.clone_from(seeds);
    }
    exp.set = exp.set.merged(&Overrides::parse(&a.set)?);
    if let Some(b) = &a.boat_params {
        exp.boat = load_params(b)?;
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(&exp.name));
    if a.slurm.slurm {
        return slurm::run(&a.slurm, &slurm_line(&a)?, &exp, &out);
    }
    let entry = match (a.shard, a.merge) {
        (Some(_), _) => Entry::Shard,
        (None, true) => Entry::Merge,
        (None, false) => Entry::Run { resume: a.resume },
    };
    resume::prepare(&out, &exp, entry)?;
    let units = resume::unit_count(&exp);
    let (dir, again) = (out.clone(), resume_command());
    signals::on_interrupt(move || {
        format!(
            "{} of {units} units complete in {}, resume with `{again}`",
            resume::complete_units(&dir),
            dir.display()
        )
    });
    let pb = progress(
        (exp.seeds.len() * (exp.episodes + exp.fine_tune_episodes + exp.grounding.episodes_total()))
            as u64,
        a.progress.quiet,
        "episodes",
    );
    pb.set_message(format!("{}: learning, {} seeds", exp.name, exp.seeds.len()));
    let started = Instant::now();
    let bar = ExperimentBar::new(&pb, &exp.name);
    if a.merge {
        pb.set_message(format!("{}: checking every unit is complete", exp.name));
        let audit = &mut Part::audit();
        run_part(&exp, &out, &bar, audit)?;
        bar.learning();
        let missing = audit.missing();
        if !missing.is_empty() {
            pb.finish_and_clear();
            anyhow::bail!(
                "{}: {} of {units} units are not complete, nothing was merged: {}; run the shards that own them again (gaitlab experiment FILE --out DIR --shard K/N)",
                out.display(),
                missing.len(),
                listed(&out, &missing)
            );
        }
    }
    let mut part = match a.shard {
        Some(s) => Part::shard(s),
        None => Part::whole(),
    };
    let text = run_part(&exp, &out, &bar, &mut part)?;
    if exp.vet.enabled {
        bar.finish();
    }
    pb.finish_and_clear();
    let Some(text) = text else {
        let s = a.shard.expect("only a shard returns no table");
        let pending = part.pending();
        say!(
            "shard {s} of {}: its units are complete in {} ({} of {units} units of the run complete)",
            exp.name,
            out.display(),
            resume::complete_units(&out)
        );
        if !pending.is_empty() {
            say!(
                "{} of its units wait for other shards' rule sets: {}; run this shard again once every shard has learned",
                pending.len(),
                listed(&out, &pending)
            );
        }
        return Ok(());
    };
    say!("{}", text.trim_end());
    say!(
        "\nOutputs in {} ({:.2} s)",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::resume_line;

    #[test]
    fn the_resume_command_is_this_one_quoted_with_resume() {
        let line = |args: &[&str]| resume_line(args.iter().map(|a| a.to_string()).collect());
        assert_eq!(
            line(&["experiment", "it's.toml", "--out", "a b", "--set", "x=$y"]),
            r"gaitlab experiment 'it'\''s.toml' --out 'a b' --set 'x=$y' --resume"
        );
        assert_eq!(
            line(&["experiment", "f.toml", "--out", "", "--resume"]),
            "gaitlab experiment f.toml --out '' --resume"
        );
        assert_eq!(
            line(&["experiment", "f.toml", "--shard", "1/2"]),
            "gaitlab experiment f.toml --shard 1/2"
        );
    }
}
