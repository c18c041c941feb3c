//! Reading and writing files without losing anything: every output is written to a
//! temporary file in the target directory and renamed into place, so a reader sees the
//! old file or the new one, never half of one. Errors name the path.
//!
//! One file-mode policy for every output (JSON, CSV, Markdown, SVG): outputs are ordinary
//! files: on unix 0666 less the umask (0644 under the usual umask 022), as `touch` would
//! make them, rather than the 0600 of a temporary file. Plots come here as SVG text from `gaitlab_plot` and are written by [`write_plot`].

use std::io::Write;
use std::path::{Path, PathBuf};

use gaitlab_core::limits;
use gaitlab_plot::PlotError;

/// An I/O failure on a named file. The OS error is part of the message and not also
/// its `source`: printed with its chain (`{:#}`), it would appear twice.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    #[error("cannot read {path}: {error}")]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("cannot write {path}: {error}")]
    Write {
        path: PathBuf,
        error: std::io::Error,
    },
}

/// Why a plot could not be written: its figure could not be drawn, or the file not
/// written. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum PlotWriteError {
    /// The figure's input cannot be drawn (e.g. a non-finite light position).
    #[error("cannot plot {}: {what}", .path.display())]
    Input { path: PathBuf, what: String },
    /// plotters failed while drawing into memory.
    #[error("cannot render plot {}: {message}", .path.display())]
    Render { path: PathBuf, message: String },
    #[error(transparent)]
    File(#[from] FileError),
}

/// Read a whole UTF-8 file of at most [`limits::MAX_FILE_BYTES`] (docs/limits.md).
pub fn read_to_string(path: &Path) -> Result<String, FileError> {
    limits::read_bounded_string(path).map_err(|error| FileError::Read {
        path: path.to_path_buf(),
        error,
    })
}

/// Read a whole file of at most [`limits::MAX_FILE_BYTES`] as bytes (docs/limits.md).
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, FileError> {
    limits::read_bounded(path).map_err(|error| FileError::Read {
        path: path.to_path_buf(),
        error,
    })
}

/// Write `bytes` to `path` atomically (temp file in the same directory, then rename).
/// Creates missing parent directories.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let err = |error| FileError::Write {
        path: path.to_path_buf(),
        error,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(err)?;
    let mut tmp = temp_file_in(dir).map_err(err)?;
    tmp.write_all(bytes).map_err(err)?;
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}

/// A temporary file in `dir` created with the mode of an ordinary new file: 0666 less
/// the umask (0644 under the usual 022), rather than the 0600 temporary files get; the
/// rename keeps it.
fn temp_file_in(dir: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    let mut builder = tempfile::Builder::new();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        // The mode given to open(2), which the kernel masks with the umask.
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    builder.tempfile_in(dir)
}

/// Write the SVG a `gaitlab_plot` figure returned to `path` (as [`write_atomic`]), or
/// name `path` in the figure's error; nothing is written then.
pub fn write_plot(path: &Path, svg: Result<String, PlotError>) -> Result<(), PlotWriteError> {
    let svg = svg.map_err(|e| match e {
        PlotError::Input { what } => PlotWriteError::Input {
            path: path.to_path_buf(),
            what,
        },
        PlotError::Render { message } => PlotWriteError::Render {
            path: path.to_path_buf(),
            message,
        },
    })?;
    write_atomic(path, svg.as_bytes())?;
    Ok(())
}

/// Serialize rows as CSV (header from the serde field names) into memory.
pub fn csv_bytes<T: serde::Serialize>(rows: &[T]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp_files() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub/out.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(read_to_string(&p).unwrap(), "two");
        let entries: Vec<_> = std::fs::read_dir(p.parent().unwrap()).unwrap().collect();
        assert_eq!(entries.len(), 1);
    }

    #[test]
    fn errors_name_the_path() {
        let e = read_to_string(Path::new("/nonexistent/x.toml")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/x.toml"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let blocker = dir.path().join("file");
        std::fs::write(&blocker, "x").unwrap();
        let e = write_atomic(&blocker.join("out.txt"), b"x").unwrap_err();
        assert!(e.to_string().contains("file/out.txt"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn outputs_have_the_mode_of_an_ordinary_file() {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = tempfile::tempdir().unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        // What the umask makes of an ordinary new file (0644 under 022).
        let plain = dir.path().join("plain");
        std::fs::File::create(&plain).unwrap();
        let expected = mode(&plain);
        for name in ["out.json", "out.csv", "plot.svg"] {
            let p = dir.path().join(name);
            if name.ends_with(".svg") {
                write_plot(&p, Ok("<svg/>".into())).unwrap();
            } else {
                write_atomic(&p, b"{}").unwrap();
            }
            assert_eq!(mode(&p), expected, "{name}: {:o}", mode(&p));
            // Rewriting a file of another mode gives it the policy's.
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600)).unwrap();
            write_atomic(&p, b"[]").unwrap();
            assert_eq!(mode(&p), expected, "{name}: {:o}", mode(&p));
        }
    }

    #[test]
    fn os_errors_are_printed_once() {
        let e = read_to_string(Path::new("/nonexistent/x.toml")).unwrap_err();
        let chained = anyhow_like(&e);
        assert_eq!(chained.matches("os error 2").count(), 1, "{chained}");
    }

    /// The message with its source chain, as anyhow's `{:#}` prints it.
    fn anyhow_like(e: &dyn std::error::Error) -> String {
        let mut s = e.to_string();
        let mut source = e.source();
        while let Some(inner) = source {
            s.push_str(&format!(": {inner}"));
            source = inner.source();
        }
        s
    }

    #[test]
    fn reading_stops_at_the_size_limit() {
        let e = read_to_string(Path::new("/dev/zero"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("cannot read /dev/zero: larger than the limit of 64 MiB"),
            "{e}"
        );
        let e = read_bytes(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(e.contains("64 MiB"), "{e}");
        assert_eq!(limits::MAX_FILE_BYTES, 64 << 20);
    }

    #[test]
    fn write_plot_replaces_the_file_with_the_svg_and_leaves_no_temporaries() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("fig.svg");
        std::fs::write(&p, "old").unwrap();
        let svg = gaitlab_plot::rule_history("new title", &[]).unwrap();
        assert!(svg.contains("new title"));
        write_plot(&p, Ok(svg.clone())).unwrap();
        assert_eq!(read_to_string(&p).unwrap(), svg);
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("fig.svg")]);
    }

    #[test]
    fn plot_errors_name_the_file_and_write_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.svg");
        let figure = gaitlab_plot::trajectories("t", &[], (f64::NAN, 0.0), 0.2);
        let e = write_plot(&p, figure).unwrap_err();
        assert!(matches!(e, PlotWriteError::Input { .. }), "{e:?}");
        let message = e.to_string();
        assert!(
            message.starts_with(&format!("cannot plot {}: light", p.display())),
            "{message}"
        );
        let failed = Err(PlotError::Render {
            message: "the pen broke".into(),
        });
        let e = write_plot(&p, failed).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("cannot render plot {}: the pen broke", p.display())
        );
        assert!(!p.exists());
    }

    #[test]
    fn plot_write_errors_name_the_path_and_leave_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let blocker = dir.path().join("file");
        std::fs::write(&blocker, "x").unwrap();
        let p = blocker.join("calibration.svg");
        let e = write_plot(&p, Ok("<svg/>".into())).unwrap_err();
        assert!(
            matches!(e, PlotWriteError::File(FileError::Write { .. })),
            "{e:?}"
        );
        assert!(
            e.to_string()
                .starts_with(&format!("cannot write {}: ", p.display())),
            "{e}"
        );
        assert!(!p.exists());
    }
}
