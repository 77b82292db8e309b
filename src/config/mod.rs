//! The workflow configuration: schema, loading with located errors, sweep resolution into
//! points, physical validation and derived values.
//!
//! ```text
//! load(file) -> Workflow --resolve--> [Point] (one scalar Gamma each) --validate--> Derived
//! ```

mod derived;
mod error;
mod insertion;
mod locate;
mod schedule;
mod schema;
mod sweep;
mod validate;

pub use derived::{
    container_volume, floor_top, grain_mass, hertz_contact_time, plate_inertia, Derived, G,
};
pub use error::{line_col, ConfigError, ErrorKind};
pub use insertion::insertion_lattice;
pub use schedule::{default_timestep, seconds, Schedule, ScheduleError, MAX_STEPS};
pub use schema::*;
pub use sweep::{value_label, Point};

use std::path::{Path, PathBuf};

/// A loaded workflow file: the parsed schema, its source text and where it came from.
#[derive(Debug, Clone)]
pub struct LoadedWorkflow {
    pub path: PathBuf,
    pub source: String,
    pub workflow: Workflow,
}

impl LoadedWorkflow {
    /// Content hash of the workflow file (blake3, hex).
    pub fn hash(&self) -> String {
        blake3::hash(self.source.as_bytes()).to_hex().to_string()
    }

    /// Directory that workspace paths are relative to.
    pub fn base_dir(&self) -> &Path {
        self.path.parent().unwrap_or_else(|| Path::new("."))
    }

    /// Workspace directory of this workflow.
    pub fn workspace(&self) -> PathBuf {
        self.base_dir().join(&self.workflow.workflow.workspace)
    }

    /// A located error for `field` (dotted path) in this file.
    pub fn error_at(&self, field: &str, kind: ErrorKind, message: String) -> ConfigError {
        let parts: Vec<&str> = field.split('.').collect();
        self.error_at_path(&parts, field, kind, message)
    }

    /// A located error whose key path has parts containing dots (sweep axes).
    pub fn error_at_path(
        &self,
        parts: &[&str],
        field: &str,
        kind: ErrorKind,
        message: String,
    ) -> ConfigError {
        let (line, column) = locate::key_span(&self.source, parts)
            .map(|s| line_col(&self.source, s.start))
            .unwrap_or((0, 0));
        ConfigError {
            file: self.path.clone(),
            line,
            column,
            field: field.to_string(),
            kind,
            message,
        }
    }

    /// Expand the sweep into points and validate each; the first error found is returned.
    pub fn points(&self) -> Result<Vec<Point>, ConfigError> {
        let points = sweep::resolve(self)?;
        for p in &points {
            validate::point(self, p)?;
        }
        Ok(points)
    }
}

/// Read and parse a workflow file, checking the schema (types, unknown keys) and every field
/// that does not depend on the sweep point. Sweep points are validated by [`LoadedWorkflow::points`].
pub fn load(path: &Path) -> Result<LoadedWorkflow, ConfigError> {
    let source = std::fs::read_to_string(path).map_err(|e| ConfigError {
        file: path.to_path_buf(),
        line: 0,
        column: 0,
        field: String::new(),
        kind: ErrorKind::Io,
        message: format!("cannot read the workflow file: {e}"),
    })?;
    parse(path, source)
}

/// Parse workflow text as if it came from `path`.
pub fn parse(path: &Path, source: String) -> Result<LoadedWorkflow, ConfigError> {
    let workflow: Workflow =
        toml::from_str(&source).map_err(|e| validate::from_toml_error(path, &source, &e))?;
    let loaded = LoadedWorkflow {
        path: path.to_path_buf(),
        source,
        workflow,
    };
    validate::workflow(&loaded)?;
    Ok(loaded)
}
