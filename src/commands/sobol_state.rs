//! The state file of `deltatol sobol --shard I/N --state PATH`: one
//! shard's pick-freeze sums (integers, so the shards' sums add up to the
//! run's exactly), and what they are of, checked by `--merge`.
//!
//! Layout: a 16-byte magic, the payload's length (u64, little-endian) and
//! SHA-256, then the payload: a [`SobolState`] in postcard.

use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::analysis::sobol::SobolSums;
use crate::error::Error;
use crate::fsutil;
use crate::mc::shard::{MAX_SHARDS, ShardSpec};
use crate::mc::sobol::SobolSpec;
use crate::state::{STATE_CAP_BYTES, preset_identity};
use crate::study::{Response, Study};

const MAGIC: &[u8; 16] = b"deltatol sobol\n\x00";
const HEADER: usize = 16 + 8 + 32;

/// One shard of a Sobol run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SobolState {
    /// The deltatol version that wrote it.
    pub deltatol: String,
    /// SHA-256 of the study as preset TOML (seed included), hex.
    pub preset_sha256: String,
    /// The configuration (design order), the responses' names, the samples.
    pub config: u64,
    pub responses: Vec<String>,
    pub samples: u64,
    pub shards: u32,
    pub index: u32,
    pub sums: SobolSums,
}

impl SobolState {
    pub fn new(study: &Study, spec: &SobolSpec, shard: ShardSpec, sums: SobolSums) -> Self {
        SobolState {
            deltatol: env!("CARGO_PKG_VERSION").to_string(),
            preset_sha256: preset_identity(study).1,
            config: spec.config as u64,
            responses: names(&spec.responses),
            samples: spec.samples,
            shards: shard.count,
            index: shard.index,
            sums,
        }
    }

    pub fn encode(&self) -> Result<Vec<u8>, Error> {
        let payload = postcard::to_stdvec(self)
            .map_err(|e| Error::internal(format!("cannot encode the state: {e}")))?;
        let mut out = Vec::with_capacity(HEADER + payload.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&Sha256::digest(&payload));
        out.extend_from_slice(&payload);
        Ok(out)
    }

    /// Reads `path`; errors name it (exit 2).
    pub fn read(path: &Path) -> Result<SobolState, Error> {
        let fail = |why: &str| Error::input(format!("{}: {why}", path.display()));
        let (mut file, _) = fsutil::open_regular(path, STATE_CAP_BYTES, "state file")?;
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut file, &mut bytes)
            .map_err(|e| fail(&format!("cannot read the state file: {e}")))?;
        if bytes.len() < HEADER || &bytes[..16] != MAGIC {
            return Err(fail("not a state file of `deltatol sobol --shard`"));
        }
        let len = u64::from_le_bytes(bytes[16..24].try_into().unwrap_or([0; 8]));
        let payload = &bytes[HEADER..];
        if payload.len() as u64 != len {
            return Err(fail("truncated: its length does not match its header"));
        }
        if Sha256::digest(payload).as_slice() != &bytes[24..HEADER] {
            return Err(fail("corrupted: the checksum does not match its contents"));
        }
        postcard::from_bytes(payload).map_err(|e| fail(&format!("cannot decode the state ({e})")))
    }

    /// Whether this state is a shard of the run of `spec` on `study`, as
    /// this build runs it; the reason it is not, naming the field.
    fn check(&self, study: &Study, spec: &SobolSpec) -> Result<(), String> {
        let version = env!("CARGO_PKG_VERSION");
        if self.deltatol != version {
            return Err(format!(
                "written by deltatol {}, this is {version}",
                self.deltatol
            ));
        }
        if self.preset_sha256 != preset_identity(study).1 {
            return Err("of another study (its preset or --seed differs)".into());
        }
        if self.config != spec.config as u64 {
            return Err(format!(
                "of configuration {} (design order), not {}",
                self.config, spec.config
            ));
        }
        if self.responses != names(&spec.responses) {
            return Err(format!(
                "of the responses {}, not {}",
                self.responses.join(", "),
                names(&spec.responses).join(", ")
            ));
        }
        if self.samples != spec.samples {
            return Err(format!(
                "of --samples {}, not {}",
                self.samples, spec.samples
            ));
        }
        if !(1..=MAX_SHARDS).contains(&self.shards) || self.index >= self.shards {
            return Err(format!("shard {} of {}", self.index, self.shards));
        }
        Ok(())
    }
}

fn names(responses: &[Response]) -> Vec<String> {
    responses.iter().map(|r| r.name().to_string()).collect()
}

/// The sums of the shards in `paths`, every one of `N` once, of the run of
/// `spec` on `study`, added.
pub fn merge(
    paths: &[std::path::PathBuf],
    study: &Study,
    spec: &SobolSpec,
) -> Result<SobolSums, Error> {
    let mut states = Vec::with_capacity(paths.len());
    for path in paths {
        let state = SobolState::read(path)?;
        state
            .check(study, spec)
            .map_err(|why| Error::input(format!("{}: {why}", path.display())))?;
        states.push((path, state));
    }
    let shards = states.first().map_or(0, |(_, s)| s.shards);
    if let Some((path, s)) = states.iter().find(|(_, s)| s.shards != shards) {
        return Err(Error::input(format!(
            "{}: a shard of {} shards, the others of {shards}",
            path.display(),
            s.shards
        )));
    }
    let mut seen = vec![None; shards as usize];
    for (path, s) in &states {
        if let Some(first) = seen[s.index as usize].replace(*path) {
            return Err(Error::input(format!(
                "--merge: shard {}/{shards} twice ({} and {})",
                s.index,
                first.display(),
                path.display()
            )));
        }
    }
    let missing: Vec<String> = (0..shards)
        .filter(|&i| seen[i as usize].is_none())
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(Error::input(format!(
            "--merge: shards {} of {shards} are missing",
            missing.join(", ")
        )));
    }
    states.sort_by_key(|(_, s)| s.index);
    let mut total: Option<SobolSums> = None;
    for (path, s) in states {
        match &mut total {
            None => total = Some(s.sums),
            Some(t)
                if t.responses == s.sums.responses
                    && t.columns == s.sums.columns
                    && t.sums.len() == s.sums.sums.len()
                    && t.n.len() == s.sums.n.len() =>
            {
                t.add(&s.sums)
            }
            Some(_) => {
                return Err(Error::input(format!(
                    "{}: its sums are not of this run's shape",
                    path.display()
                )));
            }
        }
    }
    total.ok_or_else(|| Error::input("--merge: no state file"))
}
