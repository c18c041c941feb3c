//! What a long computation tells its caller as it runs: phases starting, units of work
//! done, notes and warnings. The library reports through [`Progress`]; the command line
//! draws bars from it, tests count, everything else passes [`Silent`].

use std::sync::atomic::{AtomicU64, Ordering};

/// A phase of work that [`Progress::start`] announces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase<'a> {
    /// A named phase: a comparison's calibration or arm (ticked per move or episode), a
    /// convergence study's measure of one setting, a cross-check (ticked per command).
    Named(&'a str),
    /// An experiment's vetting on physics, every pass of it (the nominal robot, the
    /// sweep's values, the family's robots): one tick per command, trials × max_steps for
    /// every rule set vetted or read back, so that it ticks exactly the units announced.
    Vetting,
}

/// Hears a computation's progress. Every method does nothing by default. `Sync`: the
/// library ticks from its worker threads.
pub trait Progress: Sync {
    /// A phase starts that will tick `units` times.
    fn start(&self, _phase: Phase, _units: u64) {}
    /// One unit of work done (an episode, a move, a command), from any thread.
    fn tick(&self) {}
    /// What takes time before anything else shows (`--quiet` may hide it).
    fn note(&self, _text: &str) {}
    /// What the user must see (never hidden).
    fn warn(&self, _text: &str) {}
}

/// Shows nothing (tests, benches, callers that want no progress).
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Progress for Silent {}

/// Counts ticks, from any thread (tests that check a tick budget is met).
#[derive(Debug, Default)]
pub struct Counter(AtomicU64);

impl Counter {
    /// The ticks so far.
    pub fn ticks(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }
}

impl Progress for Counter {
    fn tick(&self) {
        self.0.fetch_add(1, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_do_nothing() {
        let s = Silent;
        s.start(Phase::Named("a"), 3);
        s.start(Phase::Vetting, 3);
        s.tick();
        s.note("n");
        s.warn("w");
        // And a counter hears only ticks.
        let c = Counter::default();
        c.start(Phase::Vetting, 9);
        c.note("n");
        c.warn("w");
        assert_eq!(c.ticks(), 0);
    }

    #[test]
    fn a_counter_counts_ticks_from_several_threads() {
        let c = Counter::default();
        let p: &dyn Progress = &c;
        std::thread::scope(|s| {
            for _ in 0..4 {
                s.spawn(|| {
                    for _ in 0..1000 {
                        p.tick();
                    }
                });
            }
        });
        assert_eq!(c.ticks(), 4000);
    }
}
