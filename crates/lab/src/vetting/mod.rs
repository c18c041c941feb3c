//! Vetting (docs/decisions.md §1, §6): a learned rule set's trial motion on the physics model,
//! the verdict, and the vetting report that deployment checks.
//!
//! "During the trial motion the robot is governed by the same classifier system with the
//! same parameters" (paper §5): each trial starts from the rule set as learned, runs the
//! one episode loop on a [`PhysicsModel`] in the rule set's own arena, learning on (or
//! frozen), and is scored on what the physics model saw: goal, falls, foot contacts,
//! distance and the total turn (unwrapped) and turn per cm walked. The report carries SHA-256 hashes of the exact rule set
//! bytes, the URDF text and the parameters, so that a deployment can refuse anything that
//! changed after vetting.
//!
//! Files: `settings` (what to vet, on which robot), `report` (the report and the step
//! log), `prediction` (the boat's per-move error along the trials), `run` (the trials and
//! their scores), `cycle` (the cycle screen), `turn` (wrapped angles and total turns),
//! `error` (why a rule set could not be vetted), `write` (the files), `trace` (the replay
//! traces and page, docs/replay.md). Dependencies run one way, each file also using
//! those further down (.ci/check-circles): {write -> trace, run -> prediction} -> report
//! -> {settings, cycle} -> {error, turn}.

mod cycle;
mod error;
mod prediction;
mod report;
mod run;
mod settings;
mod trace;
mod turn;
mod write;

pub use cycle::{boat_commands, find_cycle, screen, Arc, CycleScreen, MAX_PERIOD};
pub use error::VetError;
pub use report::{
    BoatPrediction, ContactStats, TrialFrames, TrialReport, Verdict, VetParameters, VetReport,
    VetStep, Vetting,
};
pub use run::{vet, vet_with_boat};
pub use settings::{VetSettings, DEFAULT_FRAME_EVERY, SCHEMA};
pub use trace::{read_traces, trace_json, write_replay, TraceError, REPLAY_PAGE, TRACE_SCHEMA};
pub use write::write_vetting;
