//! Progress bars on stderr (indicatif): the bar of a command, its style, the [`Ticker`]
//! that many worker threads can tick cheaply, and the bars as the library's
//! [`Progress`]: [`Bar`], [`ExperimentBar`] (the phases of `gaitlab experiment`) and
//! [`LateBar`] (shown once the work starts). Every bar names what it counts (its unit),
//! and `--quiet` hides it.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

use gaitlab_core::progress::{Phase, Progress};
use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `total` `unit`s, hidden when `quiet`.
pub fn progress(total: u64, quiet: bool, unit: &str) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(total);
    pb.set_style(style(&format!(
        "{{msg}} [{{bar:40}}] {{pos}}/{{len}} {unit} ({{elapsed}})"
    )));
    pb
}

/// The bars' look with another `template`.
pub fn style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template)
        .expect("valid template")
        .progress_chars("=> ")
}

/// Counts events from many threads and moves a progress bar now and then: a bar update
/// takes a lock and may redraw, and one per physics command from every worker serialized
/// the workers (a vetting ran at 97 % CPU on two cores instead of 190 %).
pub struct Ticker {
    // A handle on the caller's bar (indicatif bars are shared handles).
    pb: ProgressBar,
    count: AtomicU64,
}

impl Ticker {
    pub fn new(pb: &ProgressBar) -> Self {
        Ticker {
            pb: pb.clone(),
            count: AtomicU64::new(0),
        }
    }

    pub fn reset(&self) {
        self.count.store(0, Ordering::Relaxed);
    }

    pub fn tick(&self) {
        let n = self.count.fetch_add(1, Ordering::Relaxed) + 1;
        if n % 50 == 0 {
            self.pb.set_position(n);
        }
    }

    /// Moves the bar to the exact count: [`Ticker::tick`] moves it every 50 ticks only,
    /// so without this a bar of 1 490 commands would end at 1 450.
    pub fn finish(&self) {
        self.pb.set_position(self.count.load(Ordering::Relaxed));
    }
}

/// What a phase is called on a bar.
fn what<'a>(phase: &Phase<'a>) -> &'a str {
    match phase {
        Phase::Named(what) => what,
        Phase::Vetting => "vetting on physics",
    }
}

/// A bar as the library's [`Progress`]: a phase's start sets its length and message,
/// ticks move it, notes and warnings print above it.
pub struct Bar {
    pb: ProgressBar,
    ticker: Ticker,
    /// Ticks go through the [`Ticker`] (many and fast: physics commands from every
    /// worker), else each moves the bar (episodes, moves).
    batched: bool,
    /// Notes are not printed (`--quiet`, given to [`Bar::none`]: the commands with a bar
    /// note nothing); warnings always are.
    quiet: bool,
}

impl Bar {
    /// A bar that moves on every tick.
    pub fn each(pb: &ProgressBar) -> Self {
        Self::new(pb, false, false)
    }

    /// A bar that moves every 50 ticks ([`Ticker`]); [`Bar::finish`] moves it to the end.
    pub fn batched(pb: &ProgressBar) -> Self {
        Self::new(pb, true, false)
    }

    /// No bar: notes (unless `quiet`) and warnings only.
    pub fn none(quiet: bool) -> Self {
        Self::new(&ProgressBar::hidden(), true, quiet)
    }

    fn new(pb: &ProgressBar, batched: bool, quiet: bool) -> Self {
        Bar {
            pb: pb.clone(),
            ticker: Ticker::new(pb),
            batched,
            quiet,
        }
    }

    /// Moves the bar to the exact count of the ticks since the phase started.
    pub fn finish(&self) {
        self.ticker.finish();
    }
}

impl Progress for Bar {
    fn start(&self, phase: Phase, units: u64) {
        self.ticker.reset();
        self.pb.set_length(units);
        self.pb.set_position(0);
        self.pb.set_message(what(&phase).to_string());
    }

    fn tick(&self) {
        if self.batched {
            self.ticker.tick();
        } else {
            self.pb.inc(1);
        }
    }

    fn note(&self, text: &str) {
        if !self.quiet {
            self.pb.suspend(|| eprintln!("{text}"));
        }
    }

    fn warn(&self, text: &str) {
        self.pb.suspend(|| eprintln!("{text}"));
    }
}

/// The bar of `gaitlab experiment`: the learning's episodes, then the vetting's
/// commands; each phase of a comparison (the calibration's moves, then every arm's
/// learning and vetting) starts it over, and its vetting names the arm.
pub struct ExperimentBar {
    bar: Bar,
    name: String,
    /// The phase a vetting belongs to: the experiment, or the arm of a comparison.
    phase: Mutex<String>,
    /// In a vetting: ticks are commands, through the ticker; else each moves the bar.
    /// Relaxed: phases start between the parallel loops, which synchronize.
    vetting: AtomicBool,
}

impl ExperimentBar {
    /// The bar `pb` of the experiment `name`, counting the learning's episodes.
    pub fn new(pb: &ProgressBar, name: &str) -> Self {
        ExperimentBar {
            bar: Bar::each(pb),
            name: name.to_string(),
            phase: Mutex::new(name.to_string()),
            vetting: AtomicBool::new(false),
        }
    }

    /// Count episodes again, as at the start of a run (after a `--merge`'s audit, whose
    /// vetting leaves the bar counting commands).
    pub fn learning(&self) {
        self.vetting.store(false, Ordering::Relaxed);
    }

    /// Moves the bar to the exact count of the vetting's commands.
    pub fn finish(&self) {
        self.bar.finish();
    }
}

impl Progress for ExperimentBar {
    fn start(&self, phase: Phase, units: u64) {
        let (pb, ticker) = (&self.bar.pb, &self.bar.ticker);
        ticker.reset();
        match phase {
            Phase::Named(what) => {
                self.vetting.store(false, Ordering::Relaxed);
                let what = format!("{}: {what}", self.name);
                if let Ok(mut p) = self.phase.lock() {
                    p.clone_from(&what);
                }
                pb.set_position(0);
                pb.set_length(units.max(1));
                pb.set_message(what);
                pb.set_style(style("{msg} [{bar:40}] {pos}/{len} ({elapsed})"));
            }
            Phase::Vetting => {
                // Every vetting ticks trials × max_steps commands, those of a trial that
                // ended early and those of a unit read back on --resume included, so the
                // bar fills.
                self.vetting.store(true, Ordering::Relaxed);
                pb.set_position(0);
                pb.set_length(units);
                let p = self.phase.lock().map(|p| p.clone()).unwrap_or_default();
                pb.set_message(format!("{p}: {}", what(&phase)));
                pb.set_style(style(
                    "{msg} [{bar:40}] {pos}/{len} commands, trials × max_steps ({elapsed})",
                ));
            }
        }
    }

    fn tick(&self) {
        if self.vetting.load(Ordering::Relaxed) {
            self.bar.ticker.tick();
        } else {
            self.bar.pb.inc(1);
        }
    }
}

/// A bar of `unit`s (hidden when `quiet`) that appears when its phase starts, named as
/// the phase, so that an error in the inputs before it shows alone.
pub struct LateBar {
    quiet: bool,
    unit: &'static str,
    bar: OnceLock<(Bar, Instant)>,
}

impl LateBar {
    pub fn new(quiet: bool, unit: &'static str) -> Self {
        LateBar {
            quiet,
            unit,
            bar: OnceLock::new(),
        }
    }

    /// Clears the bar; the seconds since it appeared (0 if it never did).
    pub fn finish_and_clear(&self) -> f64 {
        self.bar.get().map_or(0.0, |(bar, started)| {
            bar.pb.finish_and_clear();
            started.elapsed().as_secs_f64()
        })
    }
}

impl Progress for LateBar {
    fn start(&self, phase: Phase, units: u64) {
        let pb = progress(units, self.quiet, self.unit);
        pb.set_message(what(&phase).to_string());
        let _ = self.bar.set((Bar::batched(&pb), Instant::now()));
    }

    fn tick(&self) {
        if let Some((bar, _)) = self.bar.get() {
            bar.tick();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ticker_moves_its_bar_every_50_and_finish_to_the_exact_count() {
        // A hidden bar still keeps its position.
        let pb = progress(120, true, "commands");
        assert!(pb.is_hidden());
        let t = Ticker::new(&pb);
        for _ in 0..120 {
            t.tick();
        }
        assert_eq!(pb.position(), 100);
        t.finish();
        assert_eq!(pb.position(), 120);
        t.reset();
        t.tick();
        t.finish();
        assert_eq!(pb.position(), 1);
    }

    #[test]
    fn the_experiment_bar_moves_on_every_episode_and_every_50_commands() {
        let pb = progress(10, true, "episodes");
        let bar = ExperimentBar::new(&pb, "e");
        for _ in 0..3 {
            bar.tick();
        }
        assert_eq!(pb.position(), 3);
        bar.start(Phase::Vetting, 120);
        assert_eq!((pb.position(), pb.length()), (0, Some(120)));
        assert_eq!(pb.message(), "e: vetting on physics");
        for _ in 0..60 {
            bar.tick();
        }
        assert_eq!(pb.position(), 50);
        bar.finish();
        assert_eq!(pb.position(), 60);
        // An arm starts the bar over, counting episodes, and names its vetting.
        bar.start(Phase::Named("arm"), 0);
        assert_eq!((pb.position(), pb.length()), (0, Some(1)));
        assert_eq!(pb.message(), "e: arm");
        bar.tick();
        assert_eq!(pb.position(), 1);
        bar.start(Phase::Vetting, 5);
        assert_eq!(pb.message(), "e: arm: vetting on physics");
        bar.learning();
        bar.tick();
        assert_eq!(pb.position(), 1);
    }
}
