//! Experiment files (TOML in `experiments/`) and the paper's protocol (§5): several
//! learning runs differing only in their seed, run in parallel, each writing its own
//! outputs; then each learned rule set vetted on the physics model (the transfer table:
//! the paper's "of 10 simulation data seven are successful in running the real robot");
//! optionally the vetting repeated over a sweep of one model parameter and over a family
//! of perturbed robots; one summary table (CSV and Markdown) across seeds. With `[[arm]]`
//! tables the whole protocol runs once per arm (each its own boat model: the paper's,
//! calibrated on physics, calibrated with noise, ...) and a comparison table sums them up.
//!
//! The convergence study of the physics settings (`convergence/`) is here too: it runs
//! the paper protocol's learning for its rule sets.
//!
//! Files: `file` (the TOML), `protocol` (the run), `units` (what a run's vetting units
//! share), `transfer`, `sweep`, `family`, `summary` (the tables), `comparison`
//! (`[[arm]]`s), `resume` (the output directory's run record, and reading complete units
//! back), `part` (which units a shard or a merge's audit does), `slurm` (the experiment
//! as Slurm job arrays: their scripts and their submission). Dependencies run one way,
//! each file also using those further down (.ci/check-circles):
//! {comparison, convergence} -> protocol -> summary -> {sweep, family} -> {units, resume}
//! -> {transfer, part} -> file; slurm -> file.
//!
//! Public surface: the domain modules `comparison`, `convergence`, `resume` and `slurm`,
//! namespaces the CLI addresses (`comparison::run_part`, `resume::prepare`,
//! `slurm::check_time`, ...), and at the root the experiment file ([`ExperimentFile`],
//! [`Arm`], [`Sweep`], [`ExperimentError`]), its parts ([`Part`], [`Shard`]), the protocol's
//! entry points ([`run`], [`run_part`], [`learn_all`]) and the result types they return
//! ([`ExperimentResult`], [`WallTime`], [`Transfer`], [`SweepRow`], [`FamilyVet`]); the
//! other modules are crate-private (`unreachable_pub` keeps them so).

#![warn(unreachable_pub)]

pub mod comparison;
pub mod convergence;
mod family;
mod file;
mod part;
mod protocol;
pub mod resume;
pub mod slurm;
mod summary;
mod sweep;
mod transfer;
mod units;

pub use family::FamilyVet;
pub use file::{Arm, ExperimentError, ExperimentFile, Sweep};
pub use part::{Part, Shard};
pub use protocol::{learn_all, run, run_part};
pub use summary::{ExperimentResult, WallTime};
pub use sweep::SweepRow;
pub use transfer::Transfer;

pub(crate) use transfer::{mean_falls, median_steps_to_goal};
