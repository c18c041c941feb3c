//! The values of `--slurm`'s flags, checked before anything is written, and the size of
//! the job array against the units it deals out.

use std::path::Path;

use super::{flag, SlurmError};
use crate::file::ExperimentFile;

/// Most tasks of one array: Slurm's default `MaxArraySize` is 1001, clusters raise it;
/// beyond this many a study is better split into several experiments (docs/cluster.md).
pub(crate) const MAX_ARRAY_SIZE: usize = 10_000;

/// CPUs each shard asks for unless told (`--cpus-per-task`): a shard's units run in
/// parallel on them (`--jobs`), two keeps a task schedulable on almost any node.
pub const DEFAULT_CPUS_PER_TASK: u32 = 2;

/// Most CPUs one task may ask for (larger than any node).
pub(crate) const MAX_CPUS_PER_TASK: u32 = 4096;

/// How an experiment's units are dealt to shards (`part.rs`): its (arm, seed) runs, each
/// learned and vetted on the nominal robot by one shard, and the units that vet every
/// rule set of an arm (sweep values, family robots), dealt round-robin separately.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShardUnits {
    pub seed_runs: usize,
    pub all_seeds: usize,
}

impl ShardUnits {
    pub fn of(exp: &ExperimentFile) -> Self {
        let arms = exp.arms.len().max(1);
        let all_seeds = if exp.vet.enabled {
            exp.sweep.as_ref().map_or(0, |s| s.values.len())
                + exp.family.as_ref().map_or(0, |f| f.robots)
        } else {
            0
        };
        ShardUnits {
            seed_runs: exp.seeds.len() * arms,
            all_seeds: all_seeds * arms,
        }
    }

    /// Most shards that each own a unit.
    pub(crate) fn max_shards(&self) -> usize {
        self.seed_runs.max(self.all_seeds)
    }
}

/// Check `--array-size`: every task must own a unit, so at most as many tasks as the
/// larger of the two kinds of units (seed runs, sweep and family units).
pub fn check_array_size(size: usize, units: ShardUnits) -> Result<(), SlurmError> {
    let most = units.max_shards();
    let message = if size == 0 {
        "must be at least 1".to_string()
    } else if size > MAX_ARRAY_SIZE {
        format!("{size} is more than {MAX_ARRAY_SIZE} tasks")
    } else if size > most {
        format!(
            "{size} tasks, but the experiment deals {} seed runs and {} sweep and family units to its shards: a task beyond {most} would have nothing to do, give at most {most}",
            units.seed_runs, units.all_seeds
        )
    } else {
        return Ok(());
    };
    Err(flag("--array-size", message))
}

/// The array size when none is given: one task per seed run (seeds × arms), so that every
/// seed is learned at once; at most [`MAX_ARRAY_SIZE`].
pub fn default_array_size(units: ShardUnits) -> usize {
    units.seed_runs.clamp(1, MAX_ARRAY_SIZE)
}

/// Check `--time`: Slurm's `[D-]HH:MM:SS` (minutes and seconds under 60), not zero.
pub fn check_time(time: &str) -> Result<(), SlurmError> {
    let bad = || {
        flag(
            "--time",
            format!("{time:?} is not a time limit HH:MM:SS or D-HH:MM:SS (e.g. 02:00:00)"),
        )
    };
    let (days, clock) = match time.split_once('-') {
        Some((d, c)) => (Some(d), c),
        None => (None, time),
    };
    let number = |s: &str| -> Option<u64> {
        (!s.is_empty() && s.len() <= 5 && s.bytes().all(|b| b.is_ascii_digit()))
            .then(|| s.parse().ok())
            .flatten()
    };
    let days = match days {
        Some(d) => number(d).ok_or_else(bad)?,
        None => 0,
    };
    let parts: Vec<&str> = clock.split(':').collect();
    let [h, m, s] = parts[..] else {
        return Err(bad());
    };
    let (h, m, s) = (
        number(h).ok_or_else(bad)?,
        number(m).ok_or_else(bad)?,
        number(s).ok_or_else(bad)?,
    );
    if m >= 60 || s >= 60 || (days > 0 && h >= 24) {
        return Err(bad());
    }
    if days + h + m + s == 0 {
        return Err(flag(
            "--time",
            "a limit of zero would end every task at once".into(),
        ));
    }
    Ok(())
}

/// Check `--partition`: one or more partition names, comma-separated.
pub fn check_partition(partition: &str) -> Result<(), SlurmError> {
    let ok = partition.split(',').all(|p| {
        !p.is_empty()
            && p.len() <= 64
            && p.chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    });
    if ok {
        Ok(())
    } else {
        Err(flag(
            "--partition",
            format!("{partition:?} is not a partition name (letters, digits, '-', '_', '.'; several separated by commas)"),
        ))
    }
}

/// Check `--cpus-per-task`.
pub fn check_cpus(cpus: u32) -> Result<(), SlurmError> {
    if (1..=MAX_CPUS_PER_TASK).contains(&cpus) {
        Ok(())
    } else {
        Err(flag(
            "--cpus-per-task",
            format!("{cpus} is not in 1..={MAX_CPUS_PER_TASK}"),
        ))
    }
}

/// Check the output directory's path: it goes into `#SBATCH --output=`, whose line ends at
/// a newline and whose file pattern a backslash turns off (`man sbatch`, filename pattern).
pub fn check_out(out: &Path) -> Result<(), SlurmError> {
    match out.to_str() {
        Some(text) if !text.contains(['\n', '\r', '\\']) => Ok(()),
        _ => Err(flag(
            "--out",
            format!(
                "{}: with --slurm the output directory's path must be UTF-8 without a newline or a backslash (Slurm's log file pattern cannot hold them)",
                out.display()
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_array_size_is_bounded_by_the_units_and_the_cap() {
        let units = |seed_runs, all_seeds| ShardUnits {
            seed_runs,
            all_seeds,
        };
        assert!(check_array_size(3, units(3, 0)).is_ok());
        assert!(check_array_size(5, units(3, 5)).is_ok());
        for (size, u, needle) in [
            (0, units(3, 0), "at least 1"),
            (4, units(3, 2), "3 seed runs and 2 sweep and family units"),
            (4, units(3, 2), "give at most 3"),
            (10_001, units(20_000, 0), "more than 10000"),
        ] {
            let e = check_array_size(size, u).unwrap_err().to_string();
            assert!(e.starts_with("--array-size: ") && e.contains(needle), "{e}");
        }
        assert_eq!(default_array_size(units(10, 30)), 10);
        assert_eq!(default_array_size(units(20_000, 0)), MAX_ARRAY_SIZE);
        assert_eq!(default_array_size(units(0, 0)), 1);
    }

    #[test]
    fn time_limits_in_slurms_forms_only() {
        for ok in ["02:00:00", "1-00:00:00", "00:00:30", "100:00:00"] {
            assert!(check_time(ok).is_ok(), "{ok}");
        }
        for bad in [
            "",
            "2h",
            "02:00",
            "00:60:00",
            "1-24:00:00",
            "00:00:00",
            "-01:00:00",
            "a:b:c",
        ] {
            let e = check_time(bad).unwrap_err().to_string();
            assert!(e.starts_with("--time: "), "{bad}: {e}");
        }
    }

    #[test]
    fn partitions_cpus_and_out_paths_are_checked() {
        assert!(check_partition("short").is_ok());
        assert!(check_partition("short,long").is_ok());
        for bad in ["", "a b", "x\n#SBATCH --mem=1", "a,"] {
            assert!(check_partition(bad)
                .unwrap_err()
                .to_string()
                .starts_with("--partition: "));
        }
        assert!(check_cpus(2).is_ok());
        assert!(check_cpus(0)
            .unwrap_err()
            .to_string()
            .starts_with("--cpus-per-task: "));
        assert!(check_out(Path::new("/a b/'c\"")).is_ok());
        for bad in ["/a\nb", "/a\\b"] {
            assert!(check_out(Path::new(bad))
                .unwrap_err()
                .to_string()
                .starts_with("--out: "));
        }
    }
}
