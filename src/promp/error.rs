//! Errors of the ProMP engine: [`PrompError`] for invalid arguments and numerical failures,
//! [`DataError`] for user files (demonstration CSV, model JSON), which always names the file.

use std::path::PathBuf;

use crate::pose::QuaternionError;

/// An invalid argument to, or a numerical failure of, a ProMP operation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PrompError {
    #[error("invalid basis: {reason}")]
    InvalidBasis { reason: String },
    #[error("no demonstrations given")]
    NoDemonstrations,
    #[error("demonstration {index} has {samples} samples; at least 2 are needed")]
    DemonstrationTooShort { index: usize, samples: usize },
    #[error("demonstration {index} has {got} dimensions, expected {expected}")]
    DimensionMismatch {
        index: usize,
        expected: usize,
        got: usize,
    },
    #[error("{what} has a non-finite value")]
    NonFinite { what: String },
    #[error("phase {phase} is outside [0, 1]")]
    PhaseOutOfRange { phase: f64 },
    #[error("via-point {index} has {got} values, expected {expected}")]
    ViaPointLength {
        index: usize,
        expected: usize,
        got: usize,
    },
    #[error("noise of via-point {index}: {reason}")]
    InvalidNoise { index: usize, reason: String },
    #[error("{what} is not positive definite")]
    NotPositiveDefinite { what: String },
    #[error("row {row}: {source}")]
    InvalidQuaternion {
        row: usize,
        #[source]
        source: QuaternionError,
    },
    #[error("invalid model: {field}: {reason}")]
    InvalidModel { field: String, reason: String },
    #[error("{what}: {reason}")]
    InvalidArgument { what: String, reason: String },
}

/// A problem with a file the user wrote or asked to be written. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// A file that could not be written.
    #[error(transparent)]
    Write(#[from] crate::files::WriteError),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: line {line}: expected {expected} columns, found {got}", path.display())]
    ColumnCount {
        path: PathBuf,
        line: usize,
        expected: usize,
        got: usize,
    },
    #[error("{}: line {line}, column {column}: {cell:?} is not a number", path.display())]
    NonNumeric {
        path: PathBuf,
        line: usize,
        column: usize,
        cell: String,
    },
    #[error("{}: line {line}, column {column}: value is NaN or infinite", path.display())]
    NonFinite {
        path: PathBuf,
        line: usize,
        column: usize,
    },
    #[error("{}: {rows} data rows; a demonstration needs at least 2", path.display())]
    TooFewRows { path: PathBuf, rows: usize },
    #[error("no demonstration files (*.csv) found in {}", path.display())]
    NoDemonstrations { path: PathBuf },
    #[error(
        "{}: {got} columns per row, but {} has {expected}; all demonstrations must share one layout",
        path.display(),
        first.display()
    )]
    MismatchedLayouts {
        path: PathBuf,
        first: PathBuf,
        expected: usize,
        got: usize,
    },
    #[error("{}: line {line}, columns {column}-{}: {source}", path.display(), column + 3)]
    Quaternion {
        path: PathBuf,
        line: usize,
        column: usize,
        #[source]
        source: QuaternionError,
    },
    #[error("{}: not a valid model file: {source}", path.display())]
    ModelJson {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    #[error("{}: field `{field}`: {reason}", path.display())]
    ModelField {
        path: PathBuf,
        field: String,
        reason: String,
    },
    #[error("{}: {source}", path.display())]
    Promp {
        path: PathBuf,
        #[source]
        source: PrompError,
    },
}
