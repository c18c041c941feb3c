//! `--jobs N`: the size of the one thread pool (rayon's global pool) that runs the
//! seeds, trials, family robots, transitions and commands of a command in parallel
//! (docs/decisions.md §11). The flag sits in a wrapper beside a command's own flags, so
//! that it never enters what a command's outputs record: the output is the same for any
//! `--jobs`, and a completeness marker made with `--jobs 1` stays valid for `--jobs 8`.

use anyhow::{Context, Result};
use clap::Args;

/// The most threads `--jobs` takes: far above any machine this runs on, low enough that
/// a typo (`--jobs 1000000`) is refused rather than spawning a million threads.
pub const MAX_JOBS: usize = 1024;

// A command's flags together with `--jobs`. No doc comment: the command's help is its
// own flags' (a doc comment here would replace it).
#[derive(Args, Debug)]
pub struct WithJobs<T: Args> {
    #[command(flatten)]
    pub args: T,
    #[command(flatten)]
    pub jobs: JobsArgs,
}

// `--jobs` of the commands that run work in parallel. No doc comment, as for WithJobs.
#[derive(Args, Debug)]
pub struct JobsArgs {
    /// Run at most N threads (1..=1024): seeds, trials, family robots and physics
    /// commands share one pool of this size. The outputs are the same, byte for byte,
    /// for any N [default: RAYON_NUM_THREADS if set, else every core].
    #[arg(long, value_name = "N", value_parser = parse_jobs)]
    pub jobs: Option<usize>,
}

impl JobsArgs {
    /// Build the global pool: `--jobs` if given, else rayon's own default (the
    /// `RAYON_NUM_THREADS` variable, else one thread per core). Called once, before the
    /// command runs.
    pub fn install(&self) -> Result<()> {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(n) = self.jobs {
            b = b.num_threads(n);
        }
        b.build_global()
            .context("cannot start the thread pool of --jobs")
    }
}

fn parse_jobs(s: &str) -> Result<usize, String> {
    let n: usize = s
        .parse()
        .map_err(|_| format!("'{s}' is not a whole number of threads"))?;
    if !(1..=MAX_JOBS).contains(&n) {
        return Err(format!("must be in 1..={MAX_JOBS}, got {n}"));
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jobs_are_bounded_and_whole() {
        assert_eq!(parse_jobs("1"), Ok(1));
        assert_eq!(parse_jobs("1024"), Ok(1024));
        assert!(parse_jobs("0").unwrap_err().contains("1..=1024"));
        assert!(parse_jobs("1025").unwrap_err().contains("1..=1024"));
        assert!(parse_jobs("two").unwrap_err().contains("whole number"));
        assert!(parse_jobs("-1").is_err());
    }
}
