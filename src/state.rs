//! State files: what `deltatol run --shard I/N --state PATH` writes and
//! `deltatol merge` reads.
//!
//! Layout (docs/REFERENCE.md, "State files"): a 16-byte magic, the format version
//! (u32, little-endian), the payload's length (u64) and SHA-256, then the
//! payload: a [`State`] in postcard. The version is read before the
//! payload, so a file of a newer format is refused by name, and the length
//! and checksum catch a truncated or damaged file before it is decoded.

use std::io::Read;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::Error;
use crate::fsutil;
use crate::mc::shard::{Folding, MAX_SHARDS, ShardResult, ShardSpec, fold};
use crate::mc::uncertainty::BatchSums;
use crate::study::Study;

/// The format this build writes and reads.
pub const FORMAT: u32 = 2;

const MAGIC: &[u8; 16] = b"deltatol state\n\x00";
const HEADER: usize = 16 + 4 + 8 + 32;

/// Largest state file read, in bytes (a shard of the largest studies is
/// tens of MB).
pub const STATE_CAP_BYTES: u64 = 1 << 30;

/// Longest text field (`deltatol`, `source`), in characters.
const MAX_TEXT_CHARS: usize = 4096;

/// One shard's (or several merged shards') mergeable result, and what it is
/// of.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// The deltatol version that wrote it: results are the same bits only
    /// within one version.
    pub deltatol: String,
    /// The preset argument of the run (`full`, `my.toml`), for the report.
    pub source: String,
    /// The study, as preset TOML (seed included).
    pub preset_toml: String,
    /// SHA-256 of `preset_toml`, hex.
    pub preset_sha256: String,
    pub seed: u64,
    /// Shards the run was cut into.
    pub shards: u32,
    /// The shard indices this file holds, ascending (one, unless merged).
    pub covers: Vec<u32>,
    pub result: ShardResult,
}

/// Whether `bytes` (a file's first 16 or more) start as a state file does.
pub fn is_state(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

/// The preset text of `study` a state records, and its hash.
pub fn preset_identity(study: &Study) -> (String, String) {
    let text = crate::preset::to_toml(study, "");
    let hash = hex(&Sha256::digest(text.as_bytes()));
    (text, hash)
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

impl State {
    pub fn new(study: &Study, source: &str, spec: ShardSpec, result: ShardResult) -> State {
        let (preset_toml, preset_sha256) = preset_identity(study);
        State {
            deltatol: env!("CARGO_PKG_VERSION").to_string(),
            source: source.to_string(),
            preset_toml,
            preset_sha256,
            seed: study.monte_carlo.seed,
            shards: spec.count,
            covers: vec![spec.index],
            result,
        }
    }

    /// The file's bytes.
    pub fn encode(&self) -> Result<Vec<u8>, Error> {
        let payload = postcard::to_stdvec(self)
            .map_err(|e| Error::internal(format!("cannot encode the state: {e}")))?;
        let mut out = Vec::with_capacity(HEADER + payload.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT.to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&Sha256::digest(&payload));
        out.extend_from_slice(&payload);
        Ok(out)
    }

    /// Decodes a state file's bytes; errors name `path` (exit code 2).
    /// What is decoded is checked before it is used (`State::check`).
    pub fn decode(bytes: &[u8], path: &Path) -> Result<State, Error> {
        let fail = |why: String| Error::input(format!("{}: {why}", path.display()));
        check_header(bytes, bytes.len() as u64, path)?;
        let payload = &bytes[HEADER..];
        if Sha256::digest(payload).as_slice() != &bytes[28..HEADER] {
            return Err(fail(
                "corrupted: the checksum does not match its contents".into(),
            ));
        }
        let state: State = postcard::from_bytes(payload)
            .map_err(|e| fail(format!("cannot decode the state ({e})")))?;
        let hash = hex(&Sha256::digest(state.preset_toml.as_bytes()));
        if hash != state.preset_sha256 {
            return Err(fail("corrupted: the preset's hash does not match".into()));
        }
        state.check().map_err(fail)?;
        Ok(state)
    }

    /// The fields that need no study: the shards (1 ..= [`MAX_SHARDS`]),
    /// the shards covered (ascending, each one of them) and the texts
    /// reports show. [`State::study`] checks the rest against the study.
    fn check(&self) -> Result<(), String> {
        if !(1..=MAX_SHARDS).contains(&self.shards) {
            return Err(format!(
                "`shards` is {}, not from 1 to {MAX_SHARDS}",
                self.shards
            ));
        }
        if self.covers.is_empty() {
            return Err("`covers` names no shard".into());
        }
        if let Some(w) = self.covers.windows(2).find(|w| w[0] >= w[1]) {
            return Err(format!(
                "`covers` is not ascending ({} before {})",
                w[0], w[1]
            ));
        }
        if let Some(i) = self.covers.iter().find(|&&i| i >= self.shards) {
            return Err(format!(
                "`covers` names shard {i}, of {} shards",
                self.shards
            ));
        }
        for (field, text) in [("deltatol", &self.deltatol), ("source", &self.source)] {
            if text.chars().count() > MAX_TEXT_CHARS || text.chars().any(char::is_control) {
                return Err(format!(
                    "`{field}` is not a short line of text (at most {MAX_TEXT_CHARS} characters, no control characters)"
                ));
            }
        }
        Ok(())
    }

    /// Reads and decodes `path`: a regular file of at most
    /// [`STATE_CAP_BYTES`], whose header is checked before the rest is read.
    pub fn read(path: &Path) -> Result<State, Error> {
        let (mut file, size) = fsutil::open_regular(path, STATE_CAP_BYTES, "state file")?;
        let failed = |e: std::io::Error| {
            Error::input(format!(
                "{}: cannot read the state file: {e}",
                path.display()
            ))
        };
        let mut bytes = Vec::new();
        (&mut file)
            .take(HEADER as u64)
            .read_to_end(&mut bytes)
            .map_err(failed)?;
        check_header(&bytes, size, path)?;
        bytes.reserve_exact(usize::try_from(size).unwrap_or(0).saturating_sub(HEADER));
        file.take(STATE_CAP_BYTES + 1 - HEADER as u64)
            .read_to_end(&mut bytes)
            .map_err(failed)?;
        State::decode(&bytes, path)
    }

    /// The study it is of, and every field of the result checked against
    /// it: the seed, the shapes, the blocks of the shards covered and their
    /// counts.
    pub fn study(&self, path: &Path) -> Result<Study, Error> {
        let study = crate::preset::parse(&self.preset_toml, &path.display().to_string())?;
        self.check_against(&study, path)?;
        Ok(study)
    }

    /// [`State::study`]'s checks, against the study of another file of the
    /// same preset.
    fn check_against(&self, study: &Study, path: &Path) -> Result<(), Error> {
        let fail = |why: String| Error::input(format!("{}: {why}", path.display()));
        if self.seed != study.monte_carlo.seed {
            return Err(fail(format!(
                "`seed` is {}, the preset's {}",
                self.seed, study.monte_carlo.seed
            )));
        }
        self.result
            .check(study, &self.covers, self.shards)
            .map_err(|e| fail(format!("`result`: {e}")))
    }
}

/// Checks the magic, the format and the payload length of a state file of
/// `size` bytes whose first bytes are `bytes` (the header at least).
fn check_header(bytes: &[u8], size: u64, path: &Path) -> Result<(), Error> {
    let fail = |why: String| Error::input(format!("{}: {why}", path.display()));
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(fail(
            "not a deltatol state file (write one with `deltatol run PRESET --shard I/N --state PATH`)"
                .into(),
        ));
    }
    if bytes.len() < HEADER {
        return Err(fail(format!(
            "truncated: {} bytes, shorter than the {HEADER}-byte header",
            bytes.len()
        )));
    }
    let word = |at: usize, len: usize| &bytes[at..at + len];
    let mut four = [0u8; 4];
    four.copy_from_slice(word(16, 4));
    let format = u32::from_le_bytes(four);
    if format != FORMAT {
        let which = if format > FORMAT {
            "a newer"
        } else {
            "an older"
        };
        return Err(fail(format!(
            "state format {format} is {which} format than this deltatol {} reads ({FORMAT}); \
             merge with the deltatol that wrote it",
            env!("CARGO_PKG_VERSION")
        )));
    }
    let mut eight = [0u8; 8];
    eight.copy_from_slice(word(20, 8));
    let len = u64::from_le_bytes(eight);
    if size.checked_sub(HEADER as u64) != Some(len) {
        return Err(fail(format!(
            "truncated or padded: the header says {len} bytes of data, the file holds {} \
             (was the shard killed while it wrote?)",
            size.saturating_sub(HEADER as u64)
        )));
    }
    Ok(())
}

/// The states of one run, checked against each other and folded.
pub struct Merged {
    pub study: Study,
    /// The preset argument of the shards' runs.
    pub source: String,
    pub folding: Folding,
    pub shards: u32,
    /// Shards no file held (only with `partial`).
    pub missing: Vec<u32>,
    /// Every shard index the files held, ascending.
    pub covers: Vec<u32>,
    /// The files' results folded together, as one state.
    pub state: State,
}

/// Reads `paths`, refuses a set that is not one run's (different presets,
/// seeds, versions or cuts; a shard twice; a shard missing unless
/// `partial`), and folds them as one run would have.
pub fn merge(paths: &[PathBuf], partial: bool) -> Result<Merged, Error> {
    let states = paths
        .iter()
        .map(|p| State::read(p).map(|s| (p.as_path(), s)))
        .collect::<Result<Vec<_>, _>>()?;
    let Some((first_path, first)) = states.first() else {
        return Err(Error::input("merge: no state files given"));
    };
    let name = |p: &Path| p.display().to_string();
    for (path, s) in &states[1..] {
        let differ = |what: &str, a: &dyn std::fmt::Display, b: &dyn std::fmt::Display| {
            Error::input(format!(
                "{} and {} are not shards of one run: {what} {a} and {b}",
                name(first_path),
                name(path)
            ))
        };
        if s.deltatol != first.deltatol {
            return Err(differ("written by deltatol", &first.deltatol, &s.deltatol));
        }
        if s.seed != first.seed {
            return Err(differ("seeds", &first.seed, &s.seed));
        }
        if s.preset_sha256 != first.preset_sha256 {
            let short = |h: &str| h.get(..12).unwrap_or(h).to_string();
            return Err(differ(
                "presets (SHA-256)",
                &short(&first.preset_sha256),
                &short(&s.preset_sha256),
            ));
        }
        if s.shards != first.shards {
            return Err(differ("cut into shards", &first.shards, &s.shards));
        }
    }
    let mut holder: Vec<Option<&Path>> = vec![None; first.shards as usize];
    for (path, s) in &states {
        for &i in &s.covers {
            let Some(slot) = holder.get_mut(i as usize) else {
                return Err(Error::input(format!(
                    "{}: corrupted: shard {i} of {}",
                    name(path),
                    first.shards
                )));
            };
            if let Some(other) = slot {
                return Err(Error::input(format!(
                    "shard {i}/{} is in both {} and {}",
                    first.shards,
                    name(other),
                    name(path)
                )));
            }
            *slot = Some(path);
        }
    }
    let missing: Vec<u32> = (0..first.shards)
        .filter(|&i| holder[i as usize].is_none())
        .collect();
    if !missing.is_empty() && !partial {
        return Err(Error::input(format!(
            "missing {} of {} shards: {} (give every shard's state, or --partial to merge what is there)",
            missing.len(),
            first.shards,
            list_shards(&missing, first.shards)
        )));
    }
    let study = first.study(first_path)?;
    for (path, s) in &states[1..] {
        s.check_against(&study, path)?;
    }
    let results: Vec<&ShardResult> = states.iter().map(|(_, s)| &s.result).collect();
    let seconds = results.iter().map(|r| r.seconds).fold(0.0, f64::max);
    let threads = results.iter().map(|r| r.threads).max().unwrap_or(1);
    // checked: a finite number of seconds within the limit
    let elapsed = std::time::Duration::try_from_secs_f64(seconds).unwrap_or_default();
    let folding = fold(&study, &results, true, elapsed, threads)
        .map_err(|e| Error::input(format!("{}: {e}", name(first_path))))?;
    let mut covers: Vec<u32> = states.iter().flat_map(|(_, s)| s.covers.clone()).collect();
    covers.sort_unstable();
    let state = State {
        covers: covers.clone(),
        result: merged_result(&results, seconds, threads),
        ..first.clone()
    };
    Ok(Merged {
        study,
        source: first.source.clone(),
        folding,
        shards: first.shards,
        missing,
        covers,
        state,
    })
}

/// The results of several shards as one (parts side by side; counts added).
fn merged_result(results: &[&ShardResult], seconds: f64, threads: usize) -> ShardResult {
    let mut rounds: Vec<_> = results.iter().flat_map(|r| r.rounds.clone()).collect();
    rounds.sort_by_key(|(r, _)| *r);
    let mut counts = results.first().map_or_else(Vec::new, |r| r.counts.clone());
    let mut batches = results
        .first()
        .map_or_else(BatchSums::default, |r| r.batches.clone());
    for r in results.iter().skip(1) {
        for (a, b) in counts.iter_mut().zip(&r.counts) {
            *a += b;
        }
        batches.add(&r.batches);
    }
    ShardResult {
        ranges: results.first().map_or_else(Vec::new, |r| r.ranges.clone()),
        rounds,
        counts,
        batches,
        seconds,
        threads,
    }
}

/// `3/7, 5/7`, or the first few and a count.
pub fn list_shards(shards: &[u32], count: u32) -> String {
    const SHOWN: usize = 8;
    let mut out: Vec<String> = shards
        .iter()
        .take(SHOWN)
        .map(|i| format!("{i}/{count}"))
        .collect();
    if shards.len() > SHOWN {
        out.push(format!("… {} more", shards.len() - SHOWN));
    }
    out.join(", ")
}
