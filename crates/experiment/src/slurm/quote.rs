//! Words as the scripts need them: for the shell (`shell_quote`, `path_word`) and for the
//! values of `#SBATCH` lines, which sbatch reads itself (`sbatch_quote`, `output_pattern`).

use std::path::Path;

/// `text` as one word of a POSIX shell: bare when it is plainly safe, else in single
/// quotes (inside which only `'` needs care: close, escaped quote, reopen).
pub fn shell_quote(text: &str) -> String {
    let bare = !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=,:+@%".contains(c));
    if bare {
        text.to_string()
    } else {
        format!("'{}'", text.replace('\'', r"'\''"))
    }
}

/// `text` as the value of an `#SBATCH` option: sbatch reads these lines itself, not a
/// shell; it takes double quotes around a value with spaces, a backslash escapes the next
/// character, and an unescaped `#` starts a comment even inside quotes.
pub(super) fn sbatch_quote(text: &str) -> String {
    let mut quoted = String::with_capacity(text.len() + 2);
    quoted.push('"');
    for c in text.chars() {
        if matches!(c, '"' | '\\' | '#') {
            quoted.push('\\');
        }
        quoted.push(c);
    }
    quoted.push('"');
    quoted
}

/// The `--output` file pattern of `pattern` (e.g. `shard-%a.out`) in `dir`: `%` is
/// Slurm's pattern character, so a `%` of the directory's path is written `%%`.
pub(super) fn output_pattern(dir: &Path, pattern: &str) -> String {
    let dir = dir.to_string_lossy().replace('%', "%%");
    sbatch_quote(&format!("{}/{pattern}", dir.trim_end_matches('/')))
}

/// A path as one shell word, always single-quoted: the scripts read the same whatever
/// the path holds.
pub(super) fn path_word(path: &Path) -> String {
    format!("'{}'", path.to_string_lossy().replace('\'', r"'\''"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::Command;

    #[test]
    fn shell_quoting_survives_a_real_shell() {
        for word in [
            "plain",
            "with space",
            "it's",
            "a\"b",
            "$HOME",
            "`x`",
            "a\\b",
            "",
            "#x",
            "new\nline",
        ] {
            let out = Command::new("sh")
                .arg("-c")
                .arg(format!("printf %s {}", shell_quote(word)))
                .output()
                .unwrap();
            assert_eq!(String::from_utf8(out.stdout).unwrap(), word, "{word:?}");
        }
    }
}
