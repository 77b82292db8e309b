//! Errors of the workflow file, always located: `FILE:LINE:COL: field `a.b.c`: reason`.

use std::fmt;
use std::path::PathBuf;

/// A problem in a workflow file, with where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    pub file: PathBuf,
    /// 1-based line and column of the offending key or value (0 when the file has no such key,
    /// e.g. a default value that conflicts with another field).
    pub line: usize,
    pub column: usize,
    /// Dotted path of the field, e.g. `system.grains.diameter` (empty for syntax errors).
    pub field: String,
    pub kind: ErrorKind,
    pub message: String,
}

/// The class of a configuration error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// Not valid TOML.
    Syntax,
    /// A key that the schema does not have.
    UnknownKey,
    /// A value of the wrong type or variant.
    Type,
    /// A value that is physically impossible or inconsistent.
    Physics,
    /// The file could not be read.
    Io,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}:{}", self.line, self.column)?;
        }
        if !self.field.is_empty() {
            write!(f, ": field `{}`", self.field)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ConfigError {}

/// 1-based (line, column) of a byte offset in `src`.
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map_or(offset, |p| offset - p - 1) + 1;
    (line, col)
}
