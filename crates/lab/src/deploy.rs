//! Deployment: the last hop. A rule set runs the robot (or the virtual robot) over the
//! servo bus, but only with a passing vetting report whose hashes match what is deployed
//! now (the exact rule set bytes, the URDF text, the report's own parameters). Without a
//! pose sensor the task gives no light input (`light_source = "none"`): the rule set runs
//! a fixed number of commands, learning frozen.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use rand::RngCore;
use serde::Serialize;

use crate::provenance::sha256_hex;
use crate::ruleset::RuleSetFile;
use crate::vetting::VetReport;
use gaitlab_core::action::{Command, N_JOINTS};
use gaitlab_core::body::{Body, Observation, Pose};
use gaitlab_servo::serial_robot::Cycle;

/// Why a deployment was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    #[error("{report}: the rule set failed vetting ({reason}); deploy only what passed")]
    Failed { report: String, reason: String },
    #[error("{rules}: SHA-256 {found} is not the vetted {expected} (the rule set changed since vetting)")]
    RulesChanged {
        rules: String,
        expected: String,
        found: String,
    },
    #[error("{urdf}: SHA-256 {found} is not the vetted {expected} (the robot description changed since vetting)")]
    UrdfChanged {
        urdf: String,
        expected: String,
        found: String,
    },
    #[error("{report}: its parameters do not match its parameters_sha256 (the report was edited)")]
    ParametersChanged { report: String },
}

/// Check that `report` vouches for deploying `rules_bytes` on `urdf_xml`.
pub fn check(
    rules_path: &str,
    rules_bytes: &[u8],
    report_path: &str,
    report: &VetReport,
    urdf_label: &str,
    urdf_xml: &str,
) -> Result<(), Refusal> {
    if report.parameters.sha256() != report.parameters_sha256 {
        return Err(Refusal::ParametersChanged {
            report: report_path.into(),
        });
    }
    let found = sha256_hex(rules_bytes);
    if found != report.rules.sha256 {
        return Err(Refusal::RulesChanged {
            rules: rules_path.into(),
            expected: report.rules.sha256.clone(),
            found,
        });
    }
    let found = sha256_hex(urdf_xml.as_bytes());
    if found != report.urdf.sha256 {
        return Err(Refusal::UrdfChanged {
            urdf: urdf_label.into(),
            expected: report.urdf.sha256.clone(),
            found,
        });
    }
    if !report.verdict.passed {
        return Err(Refusal::Failed {
            report: report_path.into(),
            reason: report.verdict.reason.clone(),
        });
    }
    Ok(())
}

/// A body that stops with an error once `stop` is set (Ctrl-C): the episode loop ends,
/// the robot is dropped, its torque goes off.
pub struct Interruptible<B> {
    pub body: B,
    pub stop: Arc<AtomicBool>,
}

/// The error of an interrupted body.
#[derive(Debug, thiserror::Error)]
pub enum Interrupted<E: std::error::Error + 'static> {
    #[error("interrupted (Ctrl-C): torque switched off")]
    Stop,
    #[error(transparent)]
    Body(E),
}

impl<B: Body> Body for Interruptible<B> {
    type Error = Interrupted<B::Error>;

    fn reset(&mut self, command: &Command, pose: Pose) -> Result<Observation, Self::Error> {
        if self.stop.load(Ordering::Relaxed) {
            return Err(Interrupted::Stop);
        }
        self.body.reset(command, pose).map_err(Interrupted::Body)
    }

    fn execute(
        &mut self,
        command: &Command,
        rng: &mut dyn RngCore,
    ) -> Result<Observation, Self::Error> {
        if self.stop.load(Ordering::Relaxed) {
            return Err(Interrupted::Stop);
        }
        self.body.execute(command, rng).map_err(Interrupted::Body)
    }
}

/// One row of the run log.
#[derive(Clone, Debug, Serialize)]
pub struct LogRow {
    pub cycle: usize,
    pub command: String,
    pub reached: bool,
    pub polls: u32,
    pub duration_ms: f64,
    /// 16 measured angles, degrees, then 16 currents, mA, space-separated, sensor order.
    pub angles_deg: String,
    pub currents_ma: String,
}

/// The run log rows of the cycles.
pub fn log_rows(cycles: &[Cycle]) -> Vec<LogRow> {
    let join = |v: &[f64; N_JOINTS]| {
        v.iter()
            .map(|x| format!("{x:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    cycles
        .iter()
        .enumerate()
        .map(|(i, c)| LogRow {
            cycle: i,
            command: c.command.to_string(),
            reached: c.reached,
            polls: c.polls,
            duration_ms: c.duration.as_secs_f64() * 1000.0,
            angles_deg: join(&c.angles_deg),
            currents_ma: join(&c.currents_ma),
        })
        .collect()
}

/// What a deployment did (`deploy.json`).
#[derive(Clone, Debug, Serialize)]
pub struct DeployRecord {
    pub rules: String,
    pub rules_sha256: String,
    pub report: Option<String>,
    /// Deployed without a passing, matching vetting report (`--force-unvetted`).
    pub forced_unvetted: bool,
    pub port: String,
    pub commands: usize,
    pub cycles: usize,
    pub retries: u32,
    /// Empty when the run completed; else why it stopped.
    pub stopped: String,
    pub seed: u64,
}

/// The rule set's own parameters for a frozen run of `commands` commands.
pub fn frozen_task(rules: &RuleSetFile, commands: usize) -> gaitlab_core::task::TaskParams {
    gaitlab_core::task::TaskParams {
        max_steps: commands,
        ..rules.params.task.clone()
    }
}
