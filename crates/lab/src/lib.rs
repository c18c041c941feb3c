//! The lab: the studies a researcher runs on one rule set or one robot. Rule-set files,
//! learning, trials, vetting on physics, grounding rounds, calibration of the boat, the
//! perturbed family, cross-checks (and the MJCF export for a second engine), hand-written
//! walks, provenance (hashes), units of work, the one place that writes files and the one
//! writer of Markdown tables.
//! Experiments (many seeds, arms, sweeps) are `gaitlab-experiment`; the hardware is
//! `gaitlab-deploy`.
//!
//! Public surface: the domain modules below, each a namespace other crates address
//! (`vetting::vet`, `calibration::load_params`, `ruleset::RuleSetFile`, `files::FileError`,
//! ...), and at the root the items of the four small private modules (the perturbed
//! [`Family`], [`run_on_boat`] of a gait file, [`export_mjcf`], [`run_boat_trial`] and
//! [`write_trial`]); anything else is crate-private (`unreachable_pub` keeps it so).

#![warn(unreachable_pub)]

pub mod calibration;
pub mod crosscheck;
mod family;
pub mod files;
mod gait_file;
pub mod grounding;
pub mod inputs;
pub mod learning;
pub mod markdown;
mod mjcf_export;
pub mod outputs;
pub mod provenance;
pub mod ruleset;
mod trial;
pub mod units;
pub mod vetting;
pub mod walk;

// The items of the private modules; the public modules are namespaces.
pub use family::Family;
pub use gait_file::{run_on_boat, GaitFileError};
pub use mjcf_export::{export_mjcf, MjcfExport, MjcfExportError};
pub use trial::{run_boat_trial, write_trial, Trial};
