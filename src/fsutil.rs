//! Atomic file writes: a temporary file in the target's directory, then a
//! rename, so a failed or interrupted write never leaves a partial file.

use std::io::Write;
use std::path::Path;

use crate::error::Error;

/// Writes `bytes` to `path` atomically. With `overwrite == false` an existing
/// file is refused (exit code 2) and left untouched.
pub fn write_atomic(path: &Path, bytes: &[u8], overwrite: bool) -> Result<(), Error> {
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
    tmp.persist(path).map_err(|e| {
        Error::internal(format!(
            "{}: cannot rename into place: {}",
            path.display(),
            e.error
        ))
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
