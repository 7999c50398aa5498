//! # ldpm — the Lattice Discrete Particle Model, solved statically with exact Jacobians
//!
//! Concrete is represented by rigid particles (6 DOF each) connected through the facets of an LDPM
//! tessellation of a Delaunay tetrahedralization of the particle centres (12 facets per tet). The
//! facet laws, the kinematics and the residual are written once, generic over [`scalar::Scalar`], so
//! `f64` evaluation, finite differences and forward-mode AD (num-dual) run the same code.

pub mod error;
pub mod material;
pub mod mesh;
pub mod scalar;

pub use error::{MaterialError, MeshError, ModelError};
pub use material::{FacetLaw, FacetStrain};
pub use mesh::{Node, TetMesh};
pub use scalar::Scalar;
