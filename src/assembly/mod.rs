//! Assembly structure, built once from the mesh topology and the constraints (spec §2.6, §5.1, §6.3):
//! the DOF map $u=\bar u+\lambda\hat u+Tu_r$ ([`DofMap`]), the CSC pattern of the reduced tangent
//! $T^TKT$ ([`SparsityPattern`]), the tet → CSC value-slot map ([`TetAssembly`]) and the reduced
//! residual that the Jacobian backends differentiate ([`Residual`], [`System`]).

pub mod dof_map;
pub mod pattern;
pub mod slots;
pub mod system;

pub use dof_map::{DofConstraint, DofMap, DofMapBuilder};
pub use pattern::{RowSlots, SparsityPattern};
pub use slots::{NO_SLOT, TetAssembly, TieSlot};
pub use system::{ElementAccess, Residual, ResidualScratch, System};
