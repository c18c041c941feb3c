//! `gaitlab replay`: the 3D replay page of a vetting's recorded trials (docs/replay.md).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use gaitlab_lab::vetting::write_replay;

/// Write the 3D replay page of recorded physics trials, to open in a browser.
///
/// One self-contained HTML page (three.js
/// inlined, no network needed to view it) that plays every trace-<trial>.json of a
/// vetting, recorded by `vet --replay` or `[vet] replay = true`: the robot's links posed
/// per frame, feet coloured by contact, the support polygon and the projected centre of
/// mass on the ground, the light and the goal disc, a timeline with the command, step
/// number and fall markers, play/pause, speed, scrubbing, an orbiting camera, and a
/// selector between the trials. Open the page in a browser.
#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// A vetting directory holding trace-<trial>.json files, its vetting.json, or one
    /// trace file.
    #[arg(value_name = "DIR|vetting.json")]
    pub input: PathBuf,
    /// The page to write (atomically) [default: replay.html beside the traces].
    #[arg(long, value_name = "FILE.html")]
    pub out: Option<PathBuf>,
}

pub fn run(a: ReplayArgs) -> Result<()> {
    let done = write_replay(&a.input, a.out.as_deref())?;
    say!(
        "3D replay of {} trial{} in {} ({:.1} MB): open it in a browser",
        done.traces,
        if done.traces == 1 { "" } else { "s" },
        done.page.display(),
        done.bytes as f64 / 1e6
    );
    Ok(())
}
