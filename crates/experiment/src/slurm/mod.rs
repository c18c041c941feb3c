//! An experiment as Slurm job arrays (docs/cluster.md): the `sbatch` script whose task K
//! of N runs `gaitlab experiment FILE --shard K/N`; when the experiment has units that
//! vet every rule set (sweep values, family robots), a second array that runs the same
//! shards again once every seed is learned (a shard leaves those units pending until
//! then: `part.rs`); and the merge job (`--merge`) after the last array. Writing the
//! scripts, and the `sbatch` commands that submit them chained with
//! `--dependency=afterok` (the binary runs them: this crate starts no process). The
//! scripts are plain text built here from a [`SlurmJob`], so that what a cluster runs is
//! tested without one.
//!
//! Files: `checks` (the flags' values, the array's size), `quote` (words for the shell
//! and for `#SBATCH` lines), `script` (the scripts and their writing), `submit` (the
//! `sbatch` commands), `job_id` (what `sbatch --parsable` gives back).

mod checks;
mod job_id;
mod quote;
mod script;
mod submit;

use std::path::PathBuf;

use gaitlab_lab::files::FileError;

pub use checks::{
    check_array_size, check_cpus, check_out, check_partition, check_time, default_array_size,
    ShardUnits, DEFAULT_CPUS_PER_TASK,
};
pub use quote::shell_quote;
pub use script::{Scripts, SlurmJob};
pub use submit::{find_on_path, SbatchCommand, Submission, Submitted};

#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    /// A flag's value that cannot be used; the message names the flag.
    #[error("{flag}: {message}")]
    Flag { flag: &'static str, message: String },
    #[error(
        "sbatch not found on PATH: run on a Slurm login node, or without --submit to write the scripts only"
    )]
    SbatchMissing,
    #[error("sbatch {script} failed ({status}): {stderr}")]
    SbatchFailed {
        script: PathBuf,
        status: String,
        stderr: String,
    },
    #[error("sbatch {script} printed {stdout:?}, not a job id (sbatch --parsable prints ID or ID;CLUSTER)")]
    NoJobId { script: PathBuf, stdout: String },
    #[error(transparent)]
    File(#[from] FileError),
}

fn flag(flag: &'static str, message: String) -> SlurmError {
    SlurmError::Flag { flag, message }
}
