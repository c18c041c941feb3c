//! Words as the scripts need them: for the shell (`shell_quote`, `path_word`) and for the
//! values of `#SBATCH` lines, which sbatch reads itself (`sbatch_quote`, `output_pattern`).

use std::path::Path;

/// `text` as one argument word of a POSIX shell command (an argument, not the command
/// name, where `a=b` would be an assignment): bare when it is all ASCII letters, digits
/// and `-_./=,:+@%`, which sh gives no meaning there (`=` and `%` mean something only in
/// an assignment and in `${x%y}`: XCU 2.2; Python's `shlex.quote` keeps the same set
/// bare), else single-quoted. The scripts and the binary's printed commands use it.
pub fn shell_quote(text: &str) -> String {
    let bare = !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=,:+@%".contains(c));
    if bare {
        text.to_string()
    } else {
        single_quoted(text)
    }
}

/// `text` in single quotes, inside which the shell takes every character as it is but
/// `'` (written: close, escaped quote, reopen).
fn single_quoted(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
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
    single_quoted(&path.to_string_lossy())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::Command;

    #[test]
    fn only_plainly_safe_words_are_left_bare() {
        for (word, quoted) in [
            ("plain", "plain"),
            ("--seeds", "--seeds"),
            ("friction=0.8", "friction=0.8"),
            ("/a/b_c.toml", "/a/b_c.toml"),
            ("1-3,9", "1-3,9"),
            ("100%", "100%"),
            ("a:b+c@d", "a:b+c@d"),
            ("with space", "'with space'"),
            ("it's", r"'it'\''s'"),
            ("'", r"''\'''"),
            ("$HOME", "'$HOME'"),
            ("", "''"),
            ("~", "'~'"),
            ("#x", "'#x'"),
            ("*", "'*'"),
            ("a;b", "'a;b'"),
            ("{a,b}", "'{a,b}'"),
            ("a\\b", "'a\\b'"),
            ("é", "'é'"),
        ] {
            assert_eq!(shell_quote(word), quoted, "{word:?}");
        }
        // A path is quoted even when it would be safe bare.
        assert_eq!(path_word(Path::new("/d/plain")), "'/d/plain'");
        assert_eq!(path_word(Path::new("/d/it's")), r"'/d/it'\''s'");
    }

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
            "100%",
            "~",
            "*",
            "a=b",
            "{a,b}",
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
