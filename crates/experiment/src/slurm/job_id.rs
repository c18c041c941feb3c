//! What `sbatch --parsable` prints: the job id, read from the text.

/// The job id in what `sbatch --parsable` prints: `ID` or `ID;CLUSTER`.
pub fn parse_job_id(stdout: &str) -> Option<String> {
    let line = stdout.lines().map(str::trim).rfind(|l| !l.is_empty())?;
    let id = line.split(';').next()?.trim();
    (!id.is_empty() && id.bytes().all(|b| b.is_ascii_digit())).then(|| id.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn job_ids_with_or_without_a_cluster() {
        assert_eq!(parse_job_id("123\n").as_deref(), Some("123"));
        assert_eq!(parse_job_id("123;cluster1\n").as_deref(), Some("123"));
        assert_eq!(
            parse_job_id("sbatch: warning: x\n456\n").as_deref(),
            Some("456")
        );
        for bad in ["", "\n", "Submitted batch job 12", "x;y"] {
            assert_eq!(parse_job_id(bad), None, "{bad:?}");
        }
    }
}
