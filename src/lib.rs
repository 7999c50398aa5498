//! # ldpm — the Lattice Discrete Particle Model, solved statically with exact Jacobians
//!
//! Concrete is represented by rigid particles (6 DOF each) connected through the facets of an LDPM
//! tessellation of a Delaunay tetrahedralization of the particle centres (12 facets per tet). The
//! facet laws, the kinematics and the residual are written once, generic over [`scalar::Scalar`], so
//! `f64` evaluation, finite differences and forward-mode AD (num-dual) run the same code.
//!
//! Module map:
//! - [`geometry`]: Fuller sieve, specimens, boundary nodes, seeded particle placement (spec §1.1–1.5);
//! - [`mesh`]: nodes and tetrahedra, CSV input/output;
//! - [`tessellation`]: exact Delaunay, edge/face/tet points, 12 facets per tet, cells and masses
//!   (spec §1.5–1.9);
//! - [`kinematics`]: rigid-body jump, facet strains, forces, B operator, facet stiffness (spec §2);
//! - [`material`]: facet constitutive laws (spec §3–4);
//! - [`model`]: the internal force vector assembled over tetrahedra;
//! - [`dynamics`]: explicit central-difference solver (masses, stable step, energies; spec §7);
//! - [`lattice`]: small structured lattices for examples and tests;
//! - [`uniaxial`]: uniaxial elastic compression of a box lattice (apparent E and ν);
//! - [`scene`]: TOML scenes with located errors; [`scene::build`], the composition root of a run;
//! - [`experiments`]: the talk's four experiments as presets of supports, platens and loading;
//! - [`run`]: whole runs from a scene (static or explicit) with their outputs;
//! - [`io`]: VTU output and series, response tables, plots; Chrono Workbench LDPM files;
//! - [`boundary`]: node sets by region, supports, platens, prescribed displacements (spec §2.6);
//! - [`assembly`]: DOF map, tangent sparsity pattern, tet → CSC slot map, reduced residual (spec §5.1, §6.3);
//! - [`jacobian`]: finite differences, plain/colored forward AD, element AD, coloring (spec §6.1–6.5);
//! - [`linalg`]: sparse LU with symbolic reuse, dense LU (spec §6.6);
//! - [`solve`]: static solvers — arc-length, displacement control, driver and observers (spec §5).
//!
//! ```
//! use ldpm::{lattice, material::Elastic, model::Model};
//! let tess = lattice::block_lattice([2, 2, 2], [10.0, 10.0, 10.0], 0.0, 1).unwrap();
//! let model = Model::new(tess, Elastic::new(40_000.0, 0.25).unwrap()).unwrap();
//! let u = vec![0.0; model.n_dofs()];
//! let mut f = vec![1.0; model.n_dofs()];
//! model.internal_forces_into(&u, &model.initial_history(), &mut f);
//! assert!(f.iter().all(|&x| x == 0.0));
//! ```

// Unsafe code is denied crate-wide; the two audited exceptions carry `#[allow(unsafe_code)]` and a
// SAFETY note: the METIS call of `linalg::ordering::nested_dissection_blocks` (FFI) and faer's
// unchecked elimination-tree view in `linalg::faer_lu` (a tree faer itself computed).
#![deny(unsafe_code)]

pub mod assembly;
pub mod boundary;
pub mod dynamics;
pub mod error;
pub mod experiments;
pub mod geometry;
pub mod io;
pub mod jacobian;
pub mod kinematics;
pub mod lattice;
pub mod limits;
pub mod linalg;
pub mod material;
pub mod mesh;
pub mod mesh_check;
pub mod model;
pub mod run;
pub mod scalar;
pub mod scene;
pub mod solve;
pub mod tessellation;
pub mod uniaxial;

pub use error::{DynamicsError, MaterialError, MeshError, ModelError};
pub use material::{FacetLaw, FacetStrain};
pub use mesh::{Node, TetMesh};
pub use model::Model;
pub use scalar::Scalar;
pub use tessellation::{Facet, Tessellation, TessellationOptions};
