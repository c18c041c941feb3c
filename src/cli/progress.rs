//! Progress bars on stderr (indicatif): the bar of a command, its style, and the
//! [`Ticker`] that many worker threads can tick cheaply. Every bar names what it counts
//! (its unit), and `--quiet` hides it.

use std::sync::atomic::{AtomicU64, Ordering};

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
}
