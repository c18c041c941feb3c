//! The lab: what a researcher runs. Rule-set files, learning, trials, vetting on
//! physics, calibration of the boat, the perturbed family, cross-checks (and the MJCF
//! export for a second engine), experiment files, sweeps and comparisons, deploy,
//! hand-written walks, provenance (hashes) and the one place that writes files.

pub mod calibration;
pub mod convergence;
pub mod crosscheck;
pub mod deploy;
pub mod experiment;
pub mod family;
pub mod files;
pub mod gait_file;
pub mod grounding;
pub mod inputs;
pub mod learning;
pub mod mjcf_export;
pub mod outputs;
pub mod provenance;
pub mod ruleset;
pub mod trial;
pub mod units;
pub mod vetting;
pub mod walk;

// The entry points a command calls; the modules stay public for the rest.
pub use calibration::{BoatParamsFile, Calibration};
pub use experiment::{ExperimentFile, ExperimentResult};
pub use learning::{learn, LearningRun};
pub use ruleset::RuleSetFile;
pub use vetting::{vet, vet_with_boat, PhysicsTarget, VetReport, VetSettings, Vetting};
