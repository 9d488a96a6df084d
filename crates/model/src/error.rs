//! Typed errors of the library, one per domain: design files ([`DesignError`]), input tables
//! ([`TableError`]), forward kinematics ([`ForwardError`]), engines ([`EngineError`]) and
//! analyses ([`AnalysisError`]). Failures of other libraries are kept as sources, not text.
//! Which of them are bad input (exit code 2) is decided in one place, the binary's
//! `cli::exit_code`.

use thiserror::Error;

/// A number as messages show it: plainly when it is of ordinary size, in exponent form when
/// it is huge or tiny (a value of 1e155 is not printed with its 156 digits), so that a message
/// that echoes an input stays readable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown(pub f64);

impl std::fmt::Display for Shown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if v == 0.0 || !v.is_finite() || (1e-4..1e9).contains(&v.abs()) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

/// Text from an input, cut to `max` characters (with the number of characters left out), so
/// that a message never echoes a 50 MB cell.
pub fn cut(text: &str, max: usize) -> String {
    let n = text.chars().count();
    if n <= max {
        text.to_string()
    } else {
        let head: String = text.chars().take(max).collect();
        format!("{head}... ({} more characters)", n - max)
    }
}

/// A design file or design value that cannot be used.
#[derive(Debug, Error)]
pub enum DesignError {
    /// The file could not be read.
    #[error("cannot read {file}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML for a design (unknown key, missing field, wrong type). The
    /// TOML error is the message itself (it quotes the line at fault), so it is shown, not
    /// chained as a source.
    #[error("{file}: {error}")]
    Parse {
        file: String,
        error: Box<toml::de::Error>,
    },
    /// A field has a value that describes no buildable HexaSlide.
    #[error("field `{field}` = {}: {reason}", Shown(*value))]
    Invalid {
        field: String,
        value: f64,
        reason: String,
    },
    /// As [`DesignError::Invalid`], with the file it came from.
    #[error("{file}: field `{field}` = {}: {reason}", Shown(*value))]
    InvalidInFile {
        file: String,
        field: String,
        value: f64,
        reason: String,
    },
}

impl DesignError {
    /// Attach the file name to a validation error.
    pub fn in_file(self, file: &str) -> DesignError {
        match self {
            DesignError::Invalid {
                field,
                value,
                reason,
            } => DesignError::InvalidInFile {
                file: file.to_string(),
                field,
                value,
                reason,
            },
            other => other,
        }
    }
}

/// A malformed row or field of an input table (CSV).
#[derive(Debug, Error)]
pub enum TableError {
    #[error("{file}: cannot read")]
    Io {
        file: String,
        #[source]
        source: csv::Error,
    },
    #[error("{file}: header is missing column `{column}` (expected {expected})")]
    MissingColumn {
        file: String,
        column: String,
        expected: String,
    },
    #[error("{file}: header names column `{column}` twice")]
    DuplicateColumn { file: String, column: String },
    #[error("{file}: header has unknown column `{column}` (expected {expected})")]
    UnknownColumn {
        file: String,
        column: String,
        expected: String,
    },
    #[error("{file}: row {row}, column `{column}`: {reason}")]
    BadField {
        file: String,
        row: usize,
        column: String,
        reason: String,
    },
    /// A row the CSV reader rejects.
    #[error("{file}: row {row}: {error}")]
    BadRecord {
        file: String,
        row: usize,
        error: csv::Error,
    },
    #[error("{file}: row {row}: has {fields} fields, the header has {header}")]
    RowLength {
        file: String,
        row: usize,
        fields: usize,
        header: usize,
    },
}

/// Why the forward kinematics found no pose.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum ForwardError {
    #[error("forward kinematics did not converge in {iterations} Newton iterations (residual {residual:e} mm^2)")]
    NoConvergence { iterations: usize, residual: f64 },
    #[error("forward kinematics met a singular Jacobian at iteration {iteration}")]
    Singular { iteration: usize },
}

/// A failure of an engine (GPU adapter, device, allocation).
#[derive(Debug, Clone, Error, PartialEq)]
pub enum EngineError {
    #[error("no GPU adapter available: {0}")]
    NoAdapter(String),
    #[error("GPU device error: {0}")]
    Device(String),
    #[error("the {engine} engine does not support {what}")]
    Unsupported { engine: String, what: String },
    #[error("bad input: {0}")]
    Input(String),
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
}

/// An analysis that needs every region pose usable met one that is not.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum AnalysisError {
    #[error("the design has no central region: a link cannot reach the centred level pose at one end of the stroke")]
    NoRegion,
    #[error("region pose {index} is {status}: the error model is not defined there")]
    PoseNotUsable { index: usize, status: String },
    #[error("{field}: {reason}")]
    Input { field: String, reason: String },
}
