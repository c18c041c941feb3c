//! What `sbatch --parsable` gives back: the job id read from the text it prints, or the
//! error that names what went wrong.

use std::io;
use std::path::Path;
use std::process::Output;

use super::SlurmError;

/// The job id in what `sbatch --parsable` prints: `ID` or `ID;CLUSTER`.
pub(crate) fn parse_job_id(stdout: &str) -> Option<String> {
    let line = stdout.lines().map(str::trim).rfind(|l| !l.is_empty())?;
    let id = line.split(';').next()?.trim();
    (!id.is_empty() && id.bytes().all(|b| b.is_ascii_digit())).then(|| id.to_string())
}

/// The job id of one `sbatch --parsable … script`, from what running it gave (`run`, as
/// `Command::output` returns it).
pub(super) fn job_id(script: &Path, run: io::Result<Output>) -> Result<String, SlurmError> {
    let output = run.map_err(|e| match e.kind() {
        io::ErrorKind::NotFound => SlurmError::SbatchMissing,
        _ => SlurmError::SbatchFailed {
            script: script.to_path_buf(),
            status: "did not start".into(),
            stderr: e.to_string(),
        },
    })?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    if !output.status.success() {
        return Err(SlurmError::SbatchFailed {
            script: script.to_path_buf(),
            status: output.status.to_string(),
            stderr: String::from_utf8_lossy(&output.stderr).trim().to_string(),
        });
    }
    parse_job_id(&stdout).ok_or_else(|| SlurmError::NoJobId {
        script: script.to_path_buf(),
        stdout: stdout.trim().to_string(),
    })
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

    /// What a run that exited with `raw` (a wait status) printed.
    #[cfg(unix)]
    fn ran(raw: i32, stdout: &str, stderr: &str) -> io::Result<Output> {
        use std::os::unix::process::ExitStatusExt;
        Ok(Output {
            status: std::process::ExitStatus::from_raw(raw),
            stdout: stdout.into(),
            stderr: stderr.into(),
        })
    }

    #[cfg(unix)]
    #[test]
    fn sbatch_missing_failing_or_mute_is_named() {
        let script = Path::new("/d/s.sbatch");
        assert_eq!(job_id(script, ran(0, "77;c1\n", "")).unwrap(), "77");
        let missing = Err(io::Error::from(io::ErrorKind::NotFound));
        let e = job_id(script, missing).unwrap_err();
        assert!(matches!(e, SlurmError::SbatchMissing), "{e}");
        assert!(e.to_string().contains("sbatch not found on PATH"));
        let e = job_id(script, Err(io::Error::other("Exec format error"))).unwrap_err();
        assert_eq!(
            e.to_string(),
            "sbatch /d/s.sbatch failed (did not start): Exec format error"
        );
        // Exit status 1 (wait status 256), then a signal.
        let e = job_id(script, ran(256, "", "sbatch: error: invalid partition\n"));
        assert_eq!(
            e.unwrap_err().to_string(),
            "sbatch /d/s.sbatch failed (exit status: 1): sbatch: error: invalid partition"
        );
        let e = job_id(script, ran(9, "", "")).unwrap_err().to_string();
        assert!(e.starts_with("sbatch /d/s.sbatch failed (signal: 9"), "{e}");
        let e = job_id(script, ran(0, "Submitted batch job\n", "")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "sbatch /d/s.sbatch printed \"Submitted batch job\", not a job id (sbatch --parsable prints ID or ID;CLUSTER)"
        );
    }
}
