//! Provenance attributes on the root of every file the tool writes.

use super::attrs::{read_attr_str, read_attr_u64, write_attr_str, write_attr_u64};
use serde::Serialize;

/// What made a file: tool version, workflow and config hashes, engine and its version, seed,
/// the command line and the time.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Provenance {
    pub shaker_version: String,
    pub workflow_hash: String,
    pub config_hash: String,
    pub engine: String,
    pub engine_version: String,
    pub seed: u64,
    pub command: String,
    pub created: String,
}

impl Provenance {
    /// Provenance of the running process: version, command line and time filled in.
    pub fn now() -> Self {
        Self {
            shaker_version: env!("CARGO_PKG_VERSION").to_string(),
            command: std::env::args().collect::<Vec<_>>().join(" "),
            created: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
            ..Default::default()
        }
    }

    pub fn with_engine(mut self, engine: &str, version: &str) -> Self {
        self.engine = engine.into();
        self.engine_version = version.into();
        self
    }

    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    pub fn with_hashes(mut self, workflow_hash: &str, config_hash: &str) -> Self {
        self.workflow_hash = workflow_hash.into();
        self.config_hash = config_hash.into();
        self
    }

    /// Write as root attributes.
    pub fn write(&self, file: &hdf5::File) -> hdf5::Result<()> {
        write_attr_str(file, "shaker_version", &self.shaker_version)?;
        write_attr_str(file, "workflow_hash", &self.workflow_hash)?;
        write_attr_str(file, "config_hash", &self.config_hash)?;
        write_attr_str(file, "engine", &self.engine)?;
        write_attr_str(file, "engine_version", &self.engine_version)?;
        write_attr_u64(file, "seed", self.seed)?;
        write_attr_str(file, "command", &self.command)?;
        write_attr_str(file, "created", &self.created)
    }

    /// Read the root attributes (missing ones are empty: files from other tools have none).
    pub fn read(file: &hdf5::File) -> hdf5::Result<Self> {
        let s =
            |n: &str| -> hdf5::Result<String> { Ok(read_attr_str(file, n)?.unwrap_or_default()) };
        Ok(Self {
            shaker_version: s("shaker_version")?,
            workflow_hash: s("workflow_hash")?,
            config_hash: s("config_hash")?,
            engine: s("engine")?,
            engine_version: s("engine_version")?,
            seed: read_attr_u64(file, "seed")?.unwrap_or(0),
            command: s("command")?,
            created: s("created")?,
        })
    }
}
