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

/// Errors of the specimen geometry generator (spec §1.1–1.5).
#[derive(Debug, Error)]
pub enum GeometryError {
    /// A geometry parameter is out of range; `name` is the parameter (scene key) at fault.
    #[error("geometry parameter `{name}` = {value}: {reason}")]
    BadParameter {
        name: &'static str,
        value: f64,
        reason: String,
    },
    #[error("geometry: {0}")]
    Invalid(String),
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

/// Errors of scene files: every variant names the file; parse and validation errors also name the
/// line and the key where known.
#[derive(Debug, Error)]
pub enum SceneError {
    #[error("{file}: cannot read the scene")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}:{line}: {message}")]
    Parse {
        file: String,
        line: usize,
        message: String,
    },
    #[error("{file}:{}: key `{key}`: {reason}", line.map_or("?".to_string(), |l| l.to_string()))]
    Invalid {
        file: String,
        line: Option<usize>,
        key: String,
        reason: String,
    },
    /// A `--set key=value` override that does not apply or makes the scene invalid.
    #[error("--set {set}: {reason}")]
    Override { set: String, reason: String },
    /// The scene is valid but cannot be built into a run (a region that selects no node, a
    /// control on a fixed DOF, …); `key` names the scene item.
    #[error("{file}: key `{key}`: {reason}")]
    Build {
        file: String,
        key: String,
        reason: String,
    },
}

/// Errors of the explicit dynamic solver (spec §7). A non-finite state is a value naming the step and
/// the DOF where it appeared.
#[derive(Debug, Error)]
pub enum DynamicsError {
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A solver option is out of range; `name` is the option.
    #[error("dynamics option `{name}` = {value}: {reason}")]
    BadParameter {
        name: &'static str,
        value: f64,
        reason: String,
    },
    /// A mass block (of a node, or of the platen masters) cannot be inverted.
    #[error("mass of {what}: {reason}")]
    SingularMass { what: String, reason: String },
    /// The state became non-finite at `step` (0-based step that produced it).
    #[error("non-finite {what} at step {step} (t = {time:e} s), {dof}")]
    NonFinite {
        what: &'static str,
        step: usize,
        time: f64,
        dof: DofName,
    },
    /// The step exceeds the critical step of the current tangent (compressive hardening stiffer
    /// than the step was chosen for); `facet` has the largest stiffening ratio `ratio`.
    #[error(
        "time step {dt:e} s above the critical step {limit:e} s of the current tangent at step \
         {step} (t = {time:e} s): facet {facet} is {ratio:.3}× stiffer than elastic (raise \
         `stiffening` or lower the step)"
    )]
    TangentStep {
        step: usize,
        time: f64,
        dt: f64,
        limit: f64,
        facet: usize,
        ratio: f64,
    },
}

/// A DOF named for humans: node and component, or a platen master's component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DofName {
    /// Component `component` (0–5: $u_x,u_y,u_z,\theta_x,\theta_y,\theta_z$) of node `node`.
    Node { node: usize, component: usize },
    /// Component `component` of rigid master `master`.
    Master { master: usize, component: usize },
}

impl std::fmt::Display for DofName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const C: [&str; 6] = ["u_x", "u_y", "u_z", "theta_x", "theta_y", "theta_z"];
        match *self {
            Self::Node { node, component } => {
                write!(
                    f,
                    "node {node} {} (DOF {})",
                    C[component],
                    6 * node + component
                )
            }
            Self::Master { master, component } => write!(f, "master {master} {}", C[component]),
        }
    }
}
