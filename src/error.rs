//! Error types, one enum per layer. Numerical failure is a value, never a panic; `anyhow` is used only
//! in the `ldpm` binary.

use thiserror::Error;

/// Errors of mesh input and tessellation (spec §1).
#[derive(Debug, Error)]
pub enum MeshError {
    #[error("{file}: line {line}: {reason}")]
    Parse {
        file: String,
        line: usize,
        reason: String,
    },
    #[error("{file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("node {node}: {reason}")]
    BadNode { node: usize, reason: String },
    #[error("tet {tet}: {reason}")]
    BadTet { tet: usize, reason: String },
    #[error("mesh: {0}")]
    Invalid(String),
}

/// Errors of facet laws and their parameters (spec §3).
#[derive(Debug, Error, PartialEq)]
pub enum MaterialError {
    #[error("material parameter `{name}` = {value}: {reason}")]
    BadParameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("material: {0}")]
    Invalid(String),
}

/// Errors raised while building or evaluating a model.
#[derive(Debug, Error)]
pub enum ModelError {
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error(transparent)]
    Material(#[from] MaterialError),
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    Dimension {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("non-finite value in {what} at index {index}")]
    NonFinite { what: &'static str, index: usize },
    #[error("constraint {index}: {reason}")]
    Constraint { index: usize, reason: String },
    #[error("sparsity pattern: {0}")]
    Pattern(String),
    #[error("{what} did not converge in {iterations} iterations (relative residual {residual:e})")]
    NotConverged {
        what: &'static str,
        iterations: usize,
        residual: f64,
    },
}
