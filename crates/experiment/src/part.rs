//! Parts of an experiment (docs/cluster.md): which of its units one process does.
//! The whole run does every unit; shard K of N (`--shard K/N`) does the K-th of N
//! deterministic parts, into the same output layout, and writes no table; the audit
//! (the first pass of `--merge`) does none and lists the units that are not complete.
//!
//! The assignment is by position, round-robin, so that it depends only on the
//! experiment as run: the i-th (arm, seed) of the run, arm by arm and seeds in the
//! file's order, is learned and vetted on the nominal robot by shard i mod N + 1; the
//! j-th of the units that vet every rule set of an arm (its sweep values, then its
//! family robots, arm by arm) goes to shard j mod N + 1. Those need every rule set of
//! their arm: a shard whose arm is not yet learned by every shard leaves them pending,
//! and running it again once every shard has learned does them (a second pass; a
//! complete unit is never redone).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Shard `k` of `n` (1-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

/// Most shards one run may be cut into (one per unit at most, in practice).
pub(crate) const MAX_SHARDS: usize = 10_000;

impl Shard {
    /// Parse `K/N` (1 <= K <= N <= 10 000); the error says what is wrong.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("'{s}' is not K/N (shard K of N, such as 2/4)"))?;
        let num = |t: &str, what: &str| -> Result<usize, String> {
            t.trim()
                .parse::<usize>()
                .map_err(|_| format!("'{s}': {what} '{t}' is not a whole number"))
        };
        let (k, n) = (num(k, "K")?, num(n, "N")?);
        if n == 0 || n > MAX_SHARDS {
            return Err(format!("'{s}': N must be in 1..={MAX_SHARDS}"));
        }
        if k == 0 || k > n {
            return Err(format!("'{s}': K must be in 1..={n}"));
        }
        Ok(Shard { k, n })
    }

    fn owns(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// What a process does with one unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Todo {
    /// Read it back if complete, else do it.
    Do,
    /// Read it back if complete, else note it missing (it is another part's, or the
    /// audit's).
    Read,
    /// Leave it alone: another shard's vetting unit, not needed here.
    Skip,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Whole,
    Shard(Shard),
    Audit,
}

/// The part of an experiment a process runs, and what it found missing or left
/// pending on the way.
#[derive(Debug)]
pub struct Part {
    kind: Kind,
    /// The position of the current arm's first (arm, seed) and first all-seeds unit.
    offsets: (usize, usize),
    missing: Mutex<Vec<PathBuf>>,
    pending: Mutex<Vec<PathBuf>>,
}

impl Part {
    fn new(kind: Kind) -> Self {
        Part {
            kind,
            offsets: (0, 0),
            missing: Mutex::new(Vec::new()),
            pending: Mutex::new(Vec::new()),
        }
    }

    /// Every unit.
    pub fn whole() -> Self {
        Part::new(Kind::Whole)
    }

    /// One shard's units.
    pub fn shard(s: Shard) -> Self {
        Part::new(Kind::Shard(s))
    }

    /// No unit done: every one read back or listed missing.
    pub fn audit() -> Self {
        Part::new(Kind::Audit)
    }

    /// Whether this part writes the tables and plots (only the whole run does: a shard
    /// writes units, the audit nothing).
    pub(crate) fn writes_tables(&self) -> bool {
        self.kind == Kind::Whole
    }

    /// Whether this part writes units (the whole run and a shard; the audit only reads).
    pub(crate) fn writes_units(&self) -> bool {
        self.kind != Kind::Audit
    }

    /// The same part for the next arm of a comparison, whose `seeds` (arm, seed) units
    /// and `all_seeds` sweep and family units follow the previous arms'.
    pub(crate) fn advance(&mut self, seeds: usize, all_seeds: usize) {
        self.offsets.0 += seeds;
        self.offsets.1 += all_seeds;
    }

    /// The learning unit of the arm's `i`-th seed (and its nominal vetting: the same
    /// process learns and vets a seed).
    pub(crate) fn seed_unit(&self, i: usize) -> Todo {
        self.todo(self.offsets.0 + i, Todo::Read)
    }

    /// The nominal vetting of the arm's `i`-th seed: done by the part that learns it;
    /// another shard's is left alone.
    pub(crate) fn seed_vet_unit(&self, i: usize) -> Todo {
        self.todo(self.offsets.0 + i, Todo::Skip)
    }

    /// The `j`-th unit of the arm that vets every rule set (sweep values, then family
    /// robots).
    pub(crate) fn all_seeds_unit(&self, j: usize) -> Todo {
        self.todo(self.offsets.1 + j, Todo::Skip)
    }

    fn todo(&self, index: usize, others: Todo) -> Todo {
        match self.kind {
            Kind::Whole => Todo::Do,
            Kind::Audit => Todo::Read,
            Kind::Shard(s) if s.owns(index) => Todo::Do,
            Kind::Shard(_) => others,
        }
    }

    /// Note a unit that is not complete (its directory).
    pub(crate) fn note_missing(&self, dir: &Path) {
        self.missing
            .lock()
            .expect("no panic holding it")
            .push(dir.into());
    }

    /// Note a unit of this shard that waits for other shards' rule sets.
    pub(crate) fn note_pending(&self, dir: &Path) {
        self.pending
            .lock()
            .expect("no panic holding it")
            .push(dir.into());
    }

    /// The units found not complete, sorted.
    pub fn missing(&self) -> Vec<PathBuf> {
        let mut m = self.missing.lock().expect("no panic holding it").clone();
        m.sort();
        m
    }

    /// The units this shard left for a second pass, sorted.
    pub fn pending(&self) -> Vec<PathBuf> {
        let mut m = self.pending.lock().expect("no panic holding it").clone();
        m.sort();
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_are_bounded() {
        assert_eq!(Shard::parse("2/4"), Ok(Shard { k: 2, n: 4 }));
        assert_eq!(Shard::parse("1/1"), Ok(Shard { k: 1, n: 1 }));
        for (bad, says) in [
            ("0/4", "K must be in 1..=4"),
            ("5/4", "K must be in 1..=4"),
            ("1/0", "N must be in 1..=10000"),
            ("1/10001", "N must be in 1..=10000"),
            ("2", "is not K/N"),
            ("a/4", "K 'a' is not a whole number"),
            ("1/-4", "N '-4' is not a whole number"),
        ] {
            let e = Shard::parse(bad).unwrap_err();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    #[test]
    fn every_unit_belongs_to_exactly_one_shard_round_robin() {
        for n in 1..=5 {
            for i in 0..23 {
                let owners: Vec<usize> = (1..=n)
                    .filter(|&k| Part::shard(Shard { k, n }).seed_unit(i) == Todo::Do)
                    .collect();
                assert_eq!(owners, vec![i % n + 1], "unit {i} of {n} shards");
            }
        }
    }

    #[test]
    fn arms_continue_the_numbering() {
        // Two arms of 3 seeds and 2 sweep values, 2 shards: the second arm's first seed
        // is the 4th (arm, seed), shard 2's; its first sweep value the 3rd, shard 1's.
        let mut p = Part::shard(Shard { k: 2, n: 2 });
        assert_eq!(p.seed_unit(0), Todo::Read);
        assert_eq!(p.seed_unit(1), Todo::Do);
        assert_eq!(p.all_seeds_unit(0), Todo::Skip);
        assert_eq!(p.all_seeds_unit(1), Todo::Do);
        p.advance(3, 2);
        assert_eq!(p.seed_unit(0), Todo::Do);
        assert_eq!(p.all_seeds_unit(0), Todo::Skip);
    }

    #[test]
    fn the_whole_run_does_everything_and_the_audit_nothing() {
        let (w, a) = (Part::whole(), Part::audit());
        for i in 0..7 {
            assert_eq!(w.seed_unit(i), Todo::Do);
            assert_eq!(w.all_seeds_unit(i), Todo::Do);
            assert_eq!(a.seed_unit(i), Todo::Read);
            assert_eq!(a.all_seeds_unit(i), Todo::Read);
        }
        assert!(w.writes_tables() && !a.writes_tables());
        assert!(!Part::shard(Shard { k: 1, n: 1 }).writes_tables());
    }
}
