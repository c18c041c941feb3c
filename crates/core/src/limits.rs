//! The lab's stated bounds (docs/limits.md): every count a user gives (episodes, trials,
//! steps, transitions, seeds, commands) and every file it reads has a limit far above
//! real use that keeps memory bounded, so that a typo gives a clear error instead of an
//! allocation failure, and a reader never reads more than [`MAX_FILE_BYTES`].

use std::io::Read as _;
use std::path::Path;

/// Largest file the lab reads (rule sets, experiment files, URDF, parameter, hardware,
/// gait and command files): 64 MiB. A rule set of 100 000 rules is about 60 MB.
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;

/// Episodes of one learning run (and of fine-tuning). The paper learns 90.
pub const MAX_EPISODES: usize = 100_000;

/// Commands per episode or trial (task.max_steps, N_max). The paper's is 500.
pub(crate) const MAX_STEPS: usize = 100_000;

/// Steps one run keeps in memory (episodes × max_steps, or trials × max_steps): each
/// step record and its CSV row take about 200 bytes, so 10^7 steps stay under 2 GB.
pub const MAX_TOTAL_STEPS: usize = 10_000_000;

/// Trials of one vetting (the paper runs each rule set once).
pub const MAX_TRIALS: usize = 1_000;

/// Physics steps between two frames of a replay trace (`vet --frame-every`,
/// `[vet] replay_frame_every`; docs/replay.md).
pub const MAX_FRAME_EVERY: usize = 10_000;

/// Seeds of one experiment (the paper's ten; the transfer study's 60).
pub const MAX_SEEDS: usize = 10_000;

/// Robots of a perturbed family (`[family] robots`; the studies use 6).
pub const MAX_FAMILY_ROBOTS: usize = 10_000;

/// Transitions or random moves of one calibration (240 by default).
pub const MAX_TRANSITIONS: usize = 100_000;

/// Commands of a command file (`boat --commands`, `walk --commands`).
pub const MAX_COMMANDS: usize = 1_000_000;

/// Longest excerpt of user input an error message quotes, in characters.
pub const MAX_EXCERPT_CHARS: usize = 60;

/// `n` within `1..=max`; the message names `what` (a field or a flag).
pub fn check_count(what: &str, n: usize, max: usize) -> Result<(), String> {
    if n == 0 {
        Err(format!("{what} must be at least 1"))
    } else if n > max {
        Err(format!(
            "{what} is {n}, above the limit of {max} (docs/limits.md)"
        ))
    } else {
        Ok(())
    }
}

/// `runs` runs of `max_steps` commands each (episodes or trials) within
/// [`MAX_TOTAL_STEPS`]; the message names `what`.
pub fn check_total_steps(what: &str, runs: usize, max_steps: usize) -> Result<(), String> {
    match runs.checked_mul(max_steps) {
        Some(t) if t <= MAX_TOTAL_STEPS => Ok(()),
        _ => Err(format!(
            "{what} ({runs}) × task.max_steps ({max_steps}) is above the limit of {MAX_TOTAL_STEPS} steps kept in memory (docs/limits.md)"
        )),
    }
}

/// At most the first [`MAX_EXCERPT_CHARS`] characters of `text`, with "…" when cut: what
/// an error message quotes of user input.
pub fn excerpt(text: &str) -> String {
    let mut chars = text.chars();
    let head: String = chars.by_ref().take(MAX_EXCERPT_CHARS).collect();
    if chars.next().is_some() {
        format!("{head}…")
    } else {
        head
    }
}

/// A parser's message with every over-long line shortened to its start and its end
/// (where serde and toml put "at line L column C"): parsers quote the offending value,
/// and a 200 MB string in a file must not give a 200 MB message.
pub fn shorten(message: &str) -> String {
    const HEAD: usize = 100;
    const TAIL: usize = 60;
    message
        .trim_end()
        .lines()
        .map(|line| {
            let n = line.chars().count();
            if n <= HEAD + TAIL + 10 {
                line.to_string()
            } else {
                let head: String = line.chars().take(HEAD).collect();
                let tail: String = line.chars().skip(n - TAIL).collect();
                format!("{head} … ({} characters) … {tail}", n - HEAD - TAIL)
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The bytes of the file at `path`, read with a limit: an `InvalidData` error when it is
/// longer than [`MAX_FILE_BYTES`] (reading stops at the limit, so `/dev/zero` or an
/// endless pipe ends too, rather than filling memory first).
pub fn read_bounded(path: &Path) -> std::io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "larger than the limit of {} MiB (docs/limits.md)",
                MAX_FILE_BYTES / (1024 * 1024)
            ),
        ));
    }
    Ok(bytes)
}

/// [`read_bounded`] as UTF-8 text.
pub fn read_bounded_string(path: &Path) -> std::io::Result<String> {
    String::from_utf8(read_bounded(path)?)
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "not UTF-8 text"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_bounded_on_both_sides() {
        assert!(check_count("episodes", 90, MAX_EPISODES).is_ok());
        let e = check_count("--episodes", 0, MAX_EPISODES).unwrap_err();
        assert_eq!(e, "--episodes must be at least 1");
        let e = check_count("episodes", 1_000_000_000_000, MAX_EPISODES).unwrap_err();
        assert!(
            e.starts_with("episodes is 1000000000000, above the limit of 100000"),
            "{e}"
        );
        assert!(check_total_steps("episodes", 90, 500).is_ok());
        assert!(check_total_steps("episodes", 100_000, 500).is_err());
        assert!(check_total_steps("episodes", usize::MAX, 2).is_err());
    }

    #[test]
    fn long_messages_keep_their_start_and_end() {
        let m = format!(
            "invalid type: string \"{}\" at line 1 column 9",
            "x".repeat(100_000)
        );
        let short = shorten(&m);
        assert!(short.len() < 300, "{short}");
        assert!(short.starts_with("invalid type: string \"xxx"), "{short}");
        assert!(short.ends_with("at line 1 column 9"), "{short}");
        assert_eq!(shorten("short\n  | x\n"), "short\n  | x");
    }

    #[test]
    fn excerpts_are_short() {
        assert_eq!(excerpt("abc"), "abc");
        let long = "é".repeat(10_000);
        let e = excerpt(&long);
        assert_eq!(e.chars().count(), MAX_EXCERPT_CHARS + 1);
        assert!(e.ends_with('…'));
    }

    #[cfg(unix)]
    #[test]
    fn reading_stops_at_the_limit() {
        let e = read_bounded(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("64 MiB"), "{e}");
        let dir = std::env::temp_dir().join(format!("gaitlab-limits-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("small.txt");
        std::fs::write(&p, "hello").unwrap();
        assert_eq!(read_bounded_string(&p).unwrap(), "hello");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
