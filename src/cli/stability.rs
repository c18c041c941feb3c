//! `gaitlab stability`: the census of statically unstable commands, or with `--physics`
//! the cross-check of the boat's verdict against the physics model.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;

use super::args::set_help;
use super::common::{mark_out, prepare_out, PlacementArg, QuietArgs};
use super::progress::LateBar;
use gaitlab_boat::BoatParams;
use gaitlab_core::stability;
use gaitlab_lab::crosscheck::{self, CrossCheckRequest};
use gaitlab_lab::inputs;
use serde::Serialize;

/// Count the statically unstable commands among all 65 536 (paper: "roughly half,
/// 125 x 2^8").
///
/// With --physics, cross-checks the boat's geometric verdict against the physics model
/// on a random sample of commands (does the body stay up, the margin's sign, which
/// feet touch): prints the agreement table, writes crosscheck.json, crosscheck.csv
/// and margins.svg to --out.
#[derive(Args, Debug, Serialize)]
pub struct StabilityArgs {
    /// Robot description [default: the embedded models/oct1b.urdf].
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// Smallest margin (m) of the centre of mass inside the support polygon that
    /// counts as stable.
    #[arg(long, value_name = "METRES", default_value_t = BoatParams::default().min_margin)]
    pub min_margin: f64,
    /// Cross-check against the rapier physics model instead of counting.
    #[arg(long)]
    pub physics: bool,
    /// Commands in the physics sample, drawn without replacement (at most 65536).
    #[arg(long, default_value_t = 2000, value_name = "N", requires = "physics")]
    pub samples: usize,
    /// Seed of the sample.
    #[arg(long, default_value_t = 1, requires = "physics")]
    pub seed: u64,
    /// How the physics model reaches each command: `static` (placed in it and left to
    /// settle: static stability, what the boat judges) or `from-standing` (the servos
    /// move there from 11111111, adding the move's dynamics).
    #[arg(long, value_enum, default_value_t = PlacementArg::Static, requires = "physics")]
    pub placement: PlacementArg,
    /// Override a model parameter, NAME=VALUE, repeatable (applies to both models'
    /// robot; friction and gains to physics only).
    #[arg(long = "set", value_name = "NAME=VALUE", long_help = set_help(), requires = "physics")]
    pub set: Vec<String>,
    /// Output directory of the cross-check [default: results/stability].
    #[arg(long, value_name = "DIR", requires = "physics")]
    pub out: Option<PathBuf>,
    /// TOML file of physics parameters (any subset of the `[physics]` table of an
    /// experiment file) [default: built-in].
    #[arg(long = "physics-params", value_name = "FILE", requires = "physics")]
    pub physics_params: Option<PathBuf>,
    #[command(flatten)]
    pub progress: QuietArgs,
}

pub fn run(a: StabilityArgs) -> Result<()> {
    if a.physics {
        cross_check(&a)
    } else {
        census(&a)
    }
}

fn census(a: &StabilityArgs) -> Result<()> {
    if !a.min_margin.is_finite() {
        bail!("--min-margin must be a finite number, got {}", a.min_margin);
    }
    let robot = gaitlab_core::oct1b::robot_or_embedded(a.urdf.as_deref())?.0;
    let c = stability::census(&robot, a.min_margin);
    let pct = |n: usize, of: usize| 100.0 * n as f64 / of as f64;
    say!(
        "unstable commands: {} of 65536 ({:.1} %)",
        c.unstable_commands,
        pct(c.unstable_commands, 65536)
    );
    say!(
        "lift patterns (of 256): {} always unstable, {} depend on the beta choices, {} always stable",
        c.unstable_patterns, c.mixed_patterns, c.stable_patterns
    );
    say!(
        "paper (section 3): roughly half, 125 x 2^8 = 32000 ({:.1} %)",
        pct(32000, 65536)
    );
    Ok(())
}

fn cross_check(a: &StabilityArgs) -> Result<()> {
    let robot = inputs::load_physics_inputs(
        &a.set,
        a.physics_params.as_deref(),
        a.urdf.as_deref(),
        inputs::embedded_urdf,
    )?;
    let request = CrossCheckRequest {
        robot: robot.spec(),
        min_margin: a.min_margin,
        samples: a.samples,
        seed: a.seed,
        placement: a.placement.into(),
        out: a.out.as_deref(),
    };
    // The bar appears once the inputs are loaded, so that an error in them shows alone.
    let bar = LateBar::new(a.progress.quiet, "commands");
    // The library's default directory, checked before the work.
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| std::path::Path::new("results").join("stability"));
    prepare_out(&dir)?;
    let done = crosscheck::run_and_write(&request, &bar)?;
    mark_out(&done.dir, "stability --physics", a)?;
    let seconds = bar.finish_and_clear();
    say!("{}", done.check.markdown().trim_end());
    say!("\nOutputs in {} ({seconds:.2} s)", done.dir.display());
    Ok(())
}
