//! The lab: the studies a researcher runs on one rule set or one robot. Rule-set files,
//! learning, trials, vetting on physics, grounding rounds, calibration of the boat, the
//! perturbed family, cross-checks (and the MJCF export for a second engine), hand-written
//! walks, provenance (hashes), units of work, the one place that writes files and the one
//! writer of Markdown tables.
//! Experiments (many seeds, arms, sweeps) are `gaitlab-experiment`; the hardware is
//! `gaitlab-deploy`.

pub mod calibration;
pub mod crosscheck;
pub mod family;
pub mod files;
pub mod gait_file;
pub mod grounding;
pub mod inputs;
pub mod learning;
pub mod markdown;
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
pub use learning::{learn, LearningRun};
pub use ruleset::RuleSetFile;
pub use vetting::{vet, vet_with_boat, VetReport, VetSettings, Vetting};
