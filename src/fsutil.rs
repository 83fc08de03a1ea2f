//! Files in and out.
//!
//! Outputs are written atomically: a temporary file in the target's
//! directory, then a rename, so a failed or interrupted write never leaves a
//! partial file. Targets are resolved before a run ([`resolve_output`]): a
//! symlink is followed to its target, a device or FIFO is written through,
//! a directory, a missing or unwritable directory, or two outputs naming
//! one file are refused.
//!
//! Inputs are read only from regular files, up to a size cap
//! ([`read_text`]), so `/dev/zero` or a FIFO without a writer cannot hang
//! or exhaust the machine.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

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

/// Largest preset file read, in bytes.
pub const PRESET_CAP_BYTES: u64 = 16 << 20;
/// Largest CSV file `analyze` reads, in bytes.
pub const CSV_CAP_BYTES: u64 = 256 << 20;

/// Opens a regular file of at most `cap` bytes for reading; the file and
/// its length. `what` names the file's role in messages ("preset file",
/// "state file"). Directories, devices, FIFOs and sockets are refused
/// before they are opened (opening a FIFO waits for a writer).
pub fn open_regular(path: &Path, cap: u64, what: &str) -> Result<(std::fs::File, u64), Error> {
    let shown = path.display();
    let meta = std::fs::metadata(path)
        .map_err(|e| Error::input(format!("{shown}: cannot read the {what}: {e}")))?;
    if meta.is_dir() {
        return Err(Error::input(format!(
            "{shown}: is a directory, not a {what}"
        )));
    }
    if !meta.is_file() {
        return Err(Error::input(format!(
            "{shown}: is not a regular file (a device, FIFO or socket); the {what} must be a regular file"
        )));
    }
    if meta.len() > cap {
        return Err(too_large(path, cap, what));
    }
    let file = std::fs::File::open(path)
        .map_err(|e| Error::input(format!("{shown}: cannot read the {what}: {e}")))?;
    Ok((file, meta.len()))
}

fn too_large(path: &Path, cap: u64, what: &str) -> Error {
    Error::input(format!(
        "{}: the {what} is larger than the limit of {} MiB",
        path.display(),
        cap >> 20
    ))
}

/// Reads a UTF-8 text file of at most `cap` bytes. `what` names the file's
/// role in messages ("preset file", "CSV file"). Directories, devices,
/// FIFOs and sockets are refused, as is invalid UTF-8 (with its line:column).
pub fn read_text(path: &Path, cap: u64, what: &str) -> Result<String, Error> {
    let shown = path.display();
    let (file, len) = open_regular(path, cap, what)?;
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::input(format!("{shown}: cannot read the {what}: {e}")))?;
    if bytes.len() as u64 > cap {
        return Err(too_large(path, cap, what));
    }
    String::from_utf8(bytes).map_err(|e| {
        let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = valid.iter().filter(|&&b| b == b'\n').count() + 1;
        let line_start = valid.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let column = String::from_utf8_lossy(&valid[line_start..])
            .chars()
            .count()
            + 1;
        Error::input(format!(
            "{shown}:{line}:{column}: invalid UTF-8; the {what} must be UTF-8 text"
        ))
    })
}

/// Where an output goes, resolved before the run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Output {
    /// A regular file (or a new one): replaced atomically.
    Replace(PathBuf),
    /// A device or FIFO (e.g. `/dev/null`): written through, never replaced.
    Through(PathBuf),
}

impl Output {
    pub fn path(&self) -> &Path {
        match self {
            Output::Replace(p) | Output::Through(p) => p,
        }
    }
}

/// Resolves an output path before a run: follows a symlink to its target,
/// refuses a directory, a missing directory and one where no file can be
/// created (found now, not after the run).
pub fn resolve_output(path: &Path) -> Result<Output, Error> {
    let shown = path.display();
    let is_link = std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink());
    // metadata follows symlinks: what is written is the link's target
    let target = match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => return Err(Error::input(format!("{shown}: is a directory"))),
        Ok(m) if !m.is_file() => return Ok(Output::Through(path.to_path_buf())),
        Ok(_) if is_link => std::fs::canonicalize(path)
            .map_err(|e| Error::input(format!("{shown}: cannot resolve the symbolic link: {e}")))?,
        Err(_) if is_link => {
            return Err(Error::input(format!(
                "{shown}: is a symbolic link to a file that does not exist"
            )));
        }
        _ => path.to_path_buf(),
    };
    let dir = parent_dir(&target);
    if !dir.is_dir() {
        return Err(Error::input(format!(
            "{shown}: directory {} does not exist",
            dir.display()
        )));
    }
    // the one reliable test of writability: create (and drop) a file there
    tempfile::Builder::new()
        .prefix(".deltatol-")
        .tempfile_in(dir)
        .map_err(|e| {
            Error::input(format!(
                "{shown}: cannot create a file in {}: {e}",
                dir.display()
            ))
        })?;
    Ok(Output::Replace(target))
}

/// The file a path names, for comparing paths: canonical where it exists,
/// else its canonical directory joined with its name.
pub fn identity(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| {
        let dir =
            std::fs::canonicalize(parent_dir(path)).unwrap_or_else(|_| parent_dir(path).into());
        match path.file_name() {
            Some(name) => dir.join(name),
            None => dir,
        }
    })
}

/// Refuses outputs that name the input or each other: `(flag, output)`
/// pairs, e.g. `("--json", …)`, and the input file if there is one.
pub fn refuse_clashes(input: Option<&Path>, outputs: &[(&str, &Output)]) -> Result<(), Error> {
    let input_id = input.map(identity);
    for (i, (flag, out)) in outputs.iter().enumerate() {
        let id = identity(out.path());
        if matches!(out, Output::Replace(_)) && input_id.as_ref() == Some(&id) {
            return Err(Error::input(format!(
                "{flag} {}: is the input file; refusing to overwrite it",
                out.path().display()
            )));
        }
        for (other_flag, other) in &outputs[..i] {
            if matches!(out, Output::Replace(_)) && identity(other.path()) == id {
                return Err(Error::input(format!(
                    "{other_flag} and {flag} both name {}; give each output its own file",
                    out.path().display()
                )));
            }
        }
    }
    Ok(())
}

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes resolved outputs as a set: every file to be replaced is staged
/// first; devices and FIFOs are written through; only then are the staged
/// files renamed into place.
pub fn write_outputs(files: &[(&Output, &[u8])]) -> Result<(), Error> {
    write_outputs_until(files, &AtomicBool::new(false)).map(|_| ())
}

/// Bytes written between two looks at the stop flag.
const WRITE_CHUNK: usize = 1 << 20;

/// [`write_outputs`], stopped when `stop` is set (it is looked at between
/// chunks of [`WRITE_CHUNK`] bytes and before the renames): then the staged
/// files are removed, nothing is replaced, and the result is `Ok(false)`.
pub fn write_outputs_until(files: &[(&Output, &[u8])], stop: &AtomicBool) -> Result<bool, Error> {
    let mut staged = Vec::new();
    for (out, bytes) in files {
        if let Output::Replace(p) = out {
            match stage(p, bytes, true, stop)? {
                Some(t) => staged.push((p, t)),
                // dropped: the staged files are removed
                None => return Ok(false),
            }
        }
    }
    for (out, bytes) in files {
        if let Output::Through(p) = out {
            let complete = std::fs::OpenOptions::new()
                .write(true)
                .open(p)
                .and_then(|mut f| write_chunks(&mut f, bytes, stop))
                .map_err(|e| Error::internal(format!("{}: write failed: {e}", p.display())))?;
            if !complete {
                return Ok(false);
            }
        }
    }
    if stop.load(Ordering::SeqCst) {
        return Ok(false);
    }
    for (path, tmp) in staged {
        persist(path, tmp)?;
    }
    Ok(true)
}

/// Writes `bytes` chunk by chunk; `Ok(false)` if `stop` was set first.
fn write_chunks(w: &mut impl Write, bytes: &[u8], stop: &AtomicBool) -> std::io::Result<bool> {
    for chunk in bytes.chunks(WRITE_CHUNK) {
        if stop.load(Ordering::SeqCst) {
            return Ok(false);
        }
        w.write_all(chunk)?;
    }
    Ok(true)
}

/// Writes `bytes` to `path` atomically. With `overwrite == false` an existing
/// file is refused (exit code 2) and left untouched.
pub fn write_atomic(path: &Path, bytes: &[u8], overwrite: bool) -> Result<(), Error> {
    match stage(path, bytes, overwrite, &AtomicBool::new(false))? {
        Some(staged) => persist(path, staged),
        None => Ok(()),
    }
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
/// dropped unless persisted); `None` (and no file) if `stop` was set.
fn stage(
    path: &Path,
    bytes: &[u8],
    overwrite: bool,
    stop: &AtomicBool,
) -> Result<Option<tempfile::NamedTempFile>, Error> {
    if !overwrite && path.exists() {
        return Err(Error::input(format!(
            "{}: file exists; refusing to overwrite it",
            path.display()
        )));
    }
    let dir = parent_dir(path);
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
    let complete = write_chunks(&mut tmp, bytes, stop)
        .and_then(|complete| {
            if complete {
                tmp.as_file().sync_all()?;
            }
            Ok(complete)
        })
        .map_err(|e| Error::internal(format!("{}: write failed: {e}", path.display())))?;
    Ok(complete.then_some(tmp))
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
        let (out_a, out_missing) = (Output::Replace(a.clone()), Output::Replace(missing));
        let e = write_outputs(&[(&out_a, b"new"), (&out_missing, b"x")]).unwrap_err();
        assert!(e.to_string().contains("no-such-dir"), "{e}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old");
        // and no temporary file is left behind
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        // both writable: both written
        let out_b = Output::Replace(b.clone());
        write_outputs(&[(&out_a, b"new"), (&out_b, b"x")]).unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "x");
    }

    #[test]
    fn a_stopped_write_replaces_nothing_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.json"), dir.path().join("b.csv"));
        std::fs::write(&a, "old").unwrap();
        let (out_a, out_b) = (Output::Replace(a.clone()), Output::Replace(b.clone()));
        let big = vec![b'x'; 3 * WRITE_CHUNK];
        let stop = AtomicBool::new(true);
        let written = write_outputs_until(&[(&out_a, &big), (&out_b, b"y")], &stop).unwrap();
        assert!(!written);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old");
        assert!(!b.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        stop.store(false, Ordering::SeqCst);
        assert!(write_outputs_until(&[(&out_a, &big), (&out_b, b"y")], &stop).unwrap());
        assert_eq!(std::fs::read(&a).unwrap(), big);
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

    #[test]
    fn inputs_must_be_regular_utf8_files_under_the_cap() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_text(dir.path(), 100, "preset file").unwrap_err();
        assert!(
            e.to_string().contains("is a directory, not a preset file"),
            "{e}"
        );
        #[cfg(unix)]
        {
            let e = read_text(Path::new("/dev/zero"), 100, "preset file").unwrap_err();
            assert!(e.to_string().contains("not a regular file"), "{e}");
        }
        let big = dir.path().join("big.toml");
        std::fs::write(&big, vec![b'#'; 101]).unwrap();
        let e = read_text(&big, 100, "preset file").unwrap_err();
        assert!(e.to_string().contains("larger than the limit"), "{e}");
        let bad = dir.path().join("bad.toml");
        std::fs::write(&bad, b"name = 1\nab = \"x\xffy\"\n").unwrap();
        let e = read_text(&bad, 100, "preset file").unwrap_err();
        assert!(
            e.to_string()
                .ends_with("bad.toml:2:8: invalid UTF-8; the preset file must be UTF-8 text"),
            "{e}"
        );
        let ok = dir.path().join("ok.toml");
        std::fs::write(&ok, "name = \"x\"\n").unwrap();
        assert_eq!(
            read_text(&ok, 100, "preset file").unwrap(),
            "name = \"x\"\n"
        );
    }

    #[test]
    fn outputs_are_resolved_before_the_run() {
        let dir = tempfile::tempdir().unwrap();
        let e = resolve_output(dir.path()).unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
        let e = resolve_output(&dir.path().join("nope").join("r.json")).unwrap_err();
        assert!(e.to_string().contains("does not exist"), "{e}");
        let plain = dir.path().join("r.json");
        assert_eq!(
            resolve_output(&plain).unwrap(),
            Output::Replace(plain.clone())
        );
        #[cfg(unix)]
        {
            // a device is written through, never renamed over
            let null = resolve_output(Path::new("/dev/null")).unwrap();
            assert_eq!(null, Output::Through("/dev/null".into()));
            write_outputs(&[(&null, b"discarded")]).unwrap();
            use std::os::unix::fs::FileTypeExt;
            assert!(
                std::fs::metadata("/dev/null")
                    .unwrap()
                    .file_type()
                    .is_char_device()
            );
            // a symlink is followed: its target is replaced, the link stays a link
            let target = dir.path().join("target.json");
            std::fs::write(&target, "old").unwrap();
            let link = dir.path().join("link.json");
            std::os::unix::fs::symlink(&target, &link).unwrap();
            let out = resolve_output(&link).unwrap();
            write_outputs(&[(&out, b"new")]).unwrap();
            assert!(
                std::fs::symlink_metadata(&link)
                    .unwrap()
                    .file_type()
                    .is_symlink()
            );
            assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        }
    }

    #[test]
    fn outputs_may_not_name_the_input_or_each_other() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("p.toml");
        std::fs::write(&input, "x").unwrap();
        let same = Output::Replace(dir.path().join(".").join("p.toml"));
        let e = refuse_clashes(Some(&input), &[("--json", &same)]).unwrap_err();
        assert!(
            e.to_string().contains("--json") && e.to_string().contains("is the input file"),
            "{e}"
        );
        let x = Output::Replace(dir.path().join("x"));
        let e = refuse_clashes(None, &[("--json", &x), ("--csv", &x)]).unwrap_err();
        assert!(e.to_string().contains("--json and --csv both name"), "{e}");
        let y = Output::Replace(dir.path().join("y"));
        refuse_clashes(Some(&input), &[("--json", &x), ("--csv", &y)]).unwrap();
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "x");
    }
}
