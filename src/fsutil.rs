//! Atomic file writes: a temporary file in the target's directory, then a
//! rename, so a failed or interrupted write never leaves a partial file.

use std::io::Write;
use std::path::Path;

use crate::error::Error;

/// Writes `text` to standard output and flushes it. `Ok(false)` when the
/// reader has gone (a closed pipe, as in `| head`): not an error of ours,
/// but nothing more needs writing.
pub fn write_stdout(text: &str) -> Result<bool, Error> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(false),
        Err(e) => Err(Error::internal(format!(
            "cannot write to standard output: {e}"
        ))),
    }
}

/// Writes `bytes` to `path` atomically. With `overwrite == false` an existing
/// file is refused (exit code 2) and left untouched.
pub fn write_atomic(path: &Path, bytes: &[u8], overwrite: bool) -> Result<(), Error> {
    let staged = stage(path, bytes, overwrite)?;
    persist(path, staged)
}

/// Writes several files as a set: every one goes to a temporary file next
/// to its target first, and only when all of them are written are they
/// renamed into place. A failed write (a full disk, a missing directory)
/// leaves every target untouched.
pub fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<(), Error> {
    let staged = files
        .iter()
        .map(|(path, bytes)| stage(path, bytes, true))
        .collect::<Result<Vec<_>, _>>()?;
    for ((path, _), tmp) in files.iter().zip(staged) {
        persist(path, tmp)?;
    }
    Ok(())
}

fn persist(path: &Path, tmp: tempfile::NamedTempFile) -> Result<(), Error> {
    tmp.persist(path).map_err(|e| {
        Error::internal(format!(
            "{}: cannot rename into place: {}",
            path.display(),
            e.error
        ))
    })?;
    Ok(())
}

/// `bytes` in a synced temporary file in `path`'s directory (removed when
/// dropped unless persisted).
fn stage(path: &Path, bytes: &[u8], overwrite: bool) -> Result<tempfile::NamedTempFile, Error> {
    if !overwrite && path.exists() {
        return Err(Error::input(format!(
            "{}: file exists; refusing to overwrite it",
            path.display()
        )));
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".deltatol-");
    // tempfile creates private (0600) files and the rename keeps the mode; a
    // report or preset gets the user's usual mode instead (0666 less umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(|e| {
        Error::input(format!(
            "{}: cannot create a file in {}: {e}",
            path.display(),
            dir.display()
        ))
    })?;
    tmp.write_all(bytes)
        .and_then(|_| tmp.as_file().sync_all())
        .map_err(|e| Error::internal(format!("{}: write failed: {e}", path.display())))?;
    Ok(tmp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_of_files_is_written_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (
            dir.path().join("report.json"),
            dir.path().join("configs.csv"),
        );
        std::fs::write(&a, "old").unwrap();
        // the second target cannot be written: the first keeps its old text
        let missing = dir.path().join("no-such-dir").join("configs.csv");
        let e = write_all_atomic(&[(&a, b"new"), (&missing, b"x")]).unwrap_err();
        assert!(e.to_string().contains("no-such-dir"), "{e}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old");
        // and no temporary file is left behind
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        // both writable: both written
        write_all_atomic(&[(&a, b"new"), (&b, b"x")]).unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "x");
    }

    #[test]
    fn writes_and_refuses_to_overwrite() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.toml");
        write_atomic(&p, b"one", false).unwrap();
        let e = write_atomic(&p, b"two", false).unwrap_err();
        assert!(e.to_string().contains("refusing to overwrite"));
        assert_eq!(std::fs::read(&p).unwrap(), b"one");
        write_atomic(&p, b"two", true).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        // nothing else left behind
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        // the usual mode, not tempfile's private 0600
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
            assert_ne!(mode, 0o600, "{mode:o}");
            assert!(mode & 0o400 != 0 && mode & 0o200 != 0);
        }
    }

    #[test]
    fn missing_directory_is_an_input_error() {
        let e = write_atomic(Path::new("/nonexistent-dir-xyz/a.json"), b"x", true).unwrap_err();
        assert!(matches!(e, Error::Input(_)));
        assert!(e.to_string().contains("/nonexistent-dir-xyz/a.json"));
    }
}
