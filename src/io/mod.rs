//! File output: VTK unstructured grids for ParaView and meshio ([`vtu`]).

pub mod vtu;
