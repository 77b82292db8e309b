//! Stamps: one small JSON file per finished target holding the content hash of its inputs (and
//! of each input component, to say *why* a target is stale), the fingerprint (size) of each
//! output, and when it finished. A target is up to date when its stamp's hash equals the hash
//! of its current inputs and every output still exists with the recorded size; modification
//! times are never consulted, so touching a file reruns nothing.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The record of a finished target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stamp {
    /// Hash of all inputs together.
    pub hash: String,
    /// Hash of each input component (config sections, upstream stamps, engine identity).
    pub inputs: BTreeMap<String, String>,
    /// Outputs relative to the point directory, with their sizes in bytes.
    pub outputs: BTreeMap<String, u64>,
    /// RFC 3339 time of completion.
    pub finished: String,
    pub shaker_version: String,
}

/// Combined hash of named input components (order-independent: a sorted map).
pub fn combine(inputs: &BTreeMap<String, String>) -> String {
    let mut h = blake3::Hasher::new();
    for (k, v) in inputs {
        h.update(k.as_bytes());
        h.update(b"=");
        h.update(v.as_bytes());
        h.update(b"\n");
    }
    h.finalize().to_hex().to_string()
}

/// blake3 hex of any serialisable value (canonical JSON).
pub fn hash_of<T: Serialize>(v: &T) -> String {
    let json = serde_json::to_string(v).expect("serialisable");
    blake3::hash(json.as_bytes()).to_hex().to_string()
}

pub use crate::store::write_atomic;

/// Files under `base/sub` (paths relative to `base`), recursively, symlinks not followed,
/// the records `.stamps/` and `.state/` left out.
pub fn list_files(base: &Path, sub: &Path) -> std::collections::BTreeSet<PathBuf> {
    fn walk(base: &Path, rel: &Path, out: &mut std::collections::BTreeSet<PathBuf>) {
        let Ok(rd) = std::fs::read_dir(base.join(rel)) else {
            return;
        };
        for e in rd.flatten() {
            let name = e.file_name();
            if name == ".stamps" || name == ".state" {
                continue;
            }
            let r = rel.join(&name);
            match e.file_type() {
                Ok(t) if t.is_dir() => walk(base, &r, out),
                Ok(_) => {
                    out.insert(r);
                }
                Err(_) => {}
            }
        }
    }
    let mut out = std::collections::BTreeSet::new();
    walk(base, sub, &mut out);
    out
}

/// The record of the files a target made (relative to its base directory), one per line:
/// what `shaker clean` may remove.
pub fn read_made(record: &Path) -> std::collections::BTreeSet<PathBuf> {
    std::fs::read_to_string(record)
        .map(|t| {
            t.lines()
                .filter(|l| !l.is_empty())
                .map(PathBuf::from)
                .collect()
        })
        .unwrap_or_default()
}

/// Add `made` to the record at `record` (files of earlier attempts that still exist are kept).
pub fn add_made(record: &Path, base: &Path, made: &std::collections::BTreeSet<PathBuf>) {
    let mut all = read_made(record);
    all.retain(|f| base.join(f).symlink_metadata().is_ok());
    all.extend(made.iter().cloned());
    let text: String = all.iter().map(|f| format!("{}\n", f.display())).collect();
    let _ = write_atomic(record, text.as_bytes());
}

/// Record a failed target at `failed` so that `status` says `failed`, also when the disk is
/// full: the message is written atomically; when that fails, the running marker is renamed to
/// the failure record (a rename needs no free space); when there is none, an empty record is
/// created (no data blocks). [`failure_line`] reads any of the three.
pub fn record_failure(running: &Path, failed: &Path, message: &str) {
    if write_atomic(failed, message.as_bytes()).is_ok() || std::fs::rename(running, failed).is_ok()
    {
        return;
    }
    let _ = std::fs::File::create(failed);
}

/// The first line of a failure record, or what is known when the message could not be written
/// ([`record_failure`]).
pub fn failure_line(record: &str) -> String {
    let first = record.lines().next().unwrap_or("").trim();
    if first.is_empty() || first.starts_with("{\"pid\"") {
        "the error could not be recorded (disk full?)".to_string()
    } else {
        first.to_string()
    }
}

impl Stamp {
    pub fn new(
        inputs: BTreeMap<String, String>,
        dir: &Path,
        outputs: &[PathBuf],
    ) -> std::io::Result<Self> {
        let mut out = BTreeMap::new();
        for o in outputs {
            let size = std::fs::metadata(dir.join(o))?.len();
            out.insert(o.display().to_string(), size);
        }
        Ok(Self {
            hash: combine(&inputs),
            inputs,
            outputs: out,
            finished: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
            shaker_version: env!("CARGO_PKG_VERSION").to_string(),
        })
    }

    pub fn read(path: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(path).ok()?;
        serde_json::from_str(&text).ok()
    }

    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(
            path,
            serde_json::to_string_pretty(self)
                .expect("serialisable")
                .as_bytes(),
        )
    }

    /// The first output (relative to `dir`) that is missing or changed size, if any.
    pub fn damaged_output(&self, dir: &Path) -> Option<String> {
        self.outputs
            .iter()
            .find(|(p, size)| {
                std::fs::metadata(dir.join(p))
                    .map(|m| m.len() != **size)
                    .unwrap_or(true)
            })
            .map(|(p, _)| p.clone())
    }

    /// Names of the input components whose hash differs from `inputs` (added or removed too).
    pub fn changed_inputs(&self, inputs: &BTreeMap<String, String>) -> Vec<String> {
        let mut names: Vec<String> = inputs
            .iter()
            .filter(|(k, v)| self.inputs.get(*k) != Some(*v))
            .map(|(k, _)| k.clone())
            .collect();
        names.extend(
            self.inputs
                .keys()
                .filter(|k| !inputs.contains_key(*k))
                .cloned(),
        );
        names
    }
}
