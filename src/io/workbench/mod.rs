//! The LDPM data files of the Chrono Workbench preprocessor (the FreeCAD LDPM workbench), read and
//! written so that its meshes run here and ours run in Project Chrono, OAS and jax-ldpm.
//!
//! **The family** for a prefix `DIR/name` (all tables whitespace separated, one row a line, comment
//! lines starting with `//` or `#`, ids zero-based):
//!
//! | file | columns |
//! |---|---|
//! | `name-data-nodes.dat` | `x y z` |
//! | `name-data-tets.dat` | `n1 n2 n3 n4` (node rows) |
//! | `name-data-particles.dat` | `n x y z d` (d = 0 for boundary nodes) |
//! | `name-data-facets.dat` | `tet IDx IDy IDz Vol pArea cx cy cz px py pz qx qy qz sx sy sz mF` |
//! | `name-data-facetsVertices.dat` | `x y z` (rows addressed by `IDx IDy IDz`) |
//! | `name-para-mesh.000.vtk` | legacy ASCII VTK unstructured grid of the tets (written only) |
//!
//! A facet row holds its tet, the three rows of its triangle's vertices $(T,F,E)$ in the vertex file,
//! $\mathrm{Vol}=V(x_i,T,F,E)+V(x_j,T,F,E)$ (the two sub-tets on the facet; $=A\,l_e/3$ when the
//! facet plane separates $x_i$ from $x_j$, and the 24 sub-tets of a tet tile it), the projected area
//! $A$, the centroid $x_C$ of the real triangle, the projected normal $p=(x_j-x_i)/l_e$, two tangents
//! $q,s$, and a material flag. There are 12 rows per tet, tets in file order.
//!
//! **Facet order.** Within a tet, with Cusatis 2011a's naming (vertices 1–4, edges
//! $E_1..E_6=E_{12},E_{13},E_{14},E_{23},E_{24},E_{34}$, face $F_v$ opposite vertex $v$), the rows are
//! $(F_3,E_1),(F_4,E_1),(F_2,E_2),(F_4,E_2),(F_2,E_3),(F_3,E_3),(F_1,E_4),(F_4,E_4),(F_1,E_5),(F_3,E_5),
//! (F_1,E_6),(F_2,E_6)$ ([`WORKBENCH_FACETS`]). Read as (edge, vertex opposite the face) this is the
//! order of [`crate::tessellation::FACET_TABLE`] for a tet whose vertex order is kept. It stops being
//! the identity when a tet is read negatively oriented: [`crate::mesh::TetMesh`] stores positive tets,
//! so vertices 3 and 4 are swapped and the rows move ([`facet_map`]).
//!
//! **Tessellation of imported tets** (spec §1.3, §1.6). Workbench tessellates with every boundary node
//! given the fictitious diameter $1.1\,d_0$ ($d_0$ the minimum aggregate size of the generation) while
//! its particle file lists them with $d=0$; $d_0$ is not stored. [`FacetSource::Retessellate`] takes
//! that boundary diameter as a parameter and runs the tessellation of spec §1.6 on the file's tets;
//! [`FacetSource::AsWritten`] takes the file's facets. [`estimate_boundary_diameter`] recovers the
//! diameter from the files: from the facets' edge points where a facet file exists (on an edge from a
//! particle $p$ to a boundary node $b$ the edge point lies at $|E-x_p|=\tfrac12(l+r_p-r_b)$, so
//! $d_b=2(l+r_p-2|E-x_p|)$; exact to print precision), otherwise $1.1\times$ the smallest particle
//! diameter — an estimate only, an upper bound since $d_0$ is at most the smallest drawn diameter.
//!
//! Where this deviates from the file: in [`FacetSource::AsWritten`] the facet frame is rebuilt from the
//! node positions ($n=(x_j-x_i)/l_e$ and the deterministic tangents of spec §1.7) after the file's
//! normal and tangents have been checked against the edge; Workbench draws its tangents at random and
//! the facet laws are isotropic in the tangent plane, so the response does not depend on them.
//!
//! **Size.** Before a family is parsed, [`measure`] counts its lines and [`FamilySize::check`]
//! refuses one whose estimate exceeds `[limits] max_memory_gb` (the scene does this first).
//!
//! Node positions come from the particle file, which Workbench prints with full precision, after
//! checking that the node file (printed with 10 significant digits) agrees within its precision.

mod check;
mod compare;
mod convert;
mod read;
mod size;
mod write;

pub use check::{ImportChecks, check};
pub use compare::{FacetComparison, compare};
pub use convert::{
    BoundaryDiameterEstimate, EstimateMethod, FacetSource, Import, ImportReport,
    estimate_boundary_diameter, import, to_mesh, to_tessellation,
};
pub use read::read;
pub use size::{FamilySize, count_lines, measure};
pub use write::{WriteOptions, write};

use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors of the Workbench files. A problem of the content names the file, the line (1-based) and
/// the column (1-based field number).
#[derive(Debug, Error)]
pub enum WorkbenchError {
    #[error("{file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}:{line}:{column}: {reason}")]
    Parse {
        file: String,
        line: usize,
        column: usize,
        reason: String,
    },
    /// A parameter of the conversion or the writer is out of range, or the data cannot be written in
    /// this layout.
    #[error("workbench: {0}")]
    Invalid(String),
    /// The re-tessellation fails with this boundary diameter and succeeds without it: the
    /// diameter, not the files, is at fault (a scene names `mesh.boundary_diameter`).
    #[error("boundary_diameter = {}: {reason}", short_number(*diameter))]
    BoundaryDiameter { diameter: f64, reason: String },
}

/// A number as written in a scene: plain in the usual range, in exponent form outside it (so that
/// 1e300 is not printed with 300 digits).
fn short_number(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        x.to_string()
    } else {
        format!("{x:e}")
    }
}

/// One row of `-data-particles.dat`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Particle {
    pub x: [f64; 3],
    /// Diameter, mm; 0 marks a boundary node.
    pub diameter: f64,
}

/// One row of `-data-facets.dat`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FacetRow {
    pub tet: u32,
    /// Rows of the triangle's vertices in `-data-facetsVertices.dat`.
    pub vertices: [u32; 3],
    /// Volume of the two sub-tets on the facet, mm³.
    pub volume: f64,
    /// Projected area, mm².
    pub area: f64,
    pub centroid: [f64; 3],
    /// Rows $p, q, s$: projected normal and the two tangents.
    pub frame: [[f64; 3]; 3],
    pub material: u32,
}

/// The facet data: rows and the vertex table they address.
#[derive(Clone, Debug, PartialEq)]
pub struct FacetData {
    pub rows: Vec<FacetRow>,
    pub vertices: Vec<[f64; 3]>,
}

/// The contents of one Workbench family, as read (indices checked, geometry not yet: see [`check`]).
#[derive(Clone, Debug, PartialEq)]
pub struct WorkbenchFiles {
    pub prefix: PathBuf,
    pub nodes: Vec<[f64; 3]>,
    pub tets: Vec<[u32; 4]>,
    pub particles: Vec<Particle>,
    /// `None` when neither `-data-facets.dat` nor `-data-facetsVertices.dat` exists.
    pub facets: Option<FacetData>,
    /// File line of every row, for located errors after reading.
    pub(crate) lines: Lines,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Lines {
    pub nodes: Vec<usize>,
    pub tets: Vec<usize>,
    pub particles: Vec<usize>,
    pub facets: Vec<usize>,
}

/// The file kinds of the family and their suffixes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Nodes,
    Tets,
    Particles,
    Facets,
    FacetVertices,
    MeshVtk,
}

impl Kind {
    pub fn suffix(self) -> &'static str {
        match self {
            Kind::Nodes => "-data-nodes.dat",
            Kind::Tets => "-data-tets.dat",
            Kind::Particles => "-data-particles.dat",
            Kind::Facets => "-data-facets.dat",
            Kind::FacetVertices => "-data-facetsVertices.dat",
            Kind::MeshVtk => "-para-mesh.000.vtk",
        }
    }
}

/// `DIR/name` + suffix of `kind`.
pub fn path_of(prefix: &Path, kind: Kind) -> PathBuf {
    let mut s = prefix.as_os_str().to_owned();
    s.push(kind.suffix());
    PathBuf::from(s)
}

impl WorkbenchFiles {
    /// Display name of one file of the family.
    pub fn file(&self, kind: Kind) -> String {
        path_of(&self.prefix, kind).display().to_string()
    }

    pub(crate) fn err(
        &self,
        kind: Kind,
        line: usize,
        column: usize,
        reason: String,
    ) -> WorkbenchError {
        WorkbenchError::Parse {
            file: self.file(kind),
            line,
            column,
            reason,
        }
    }
}

/// Cusatis 2011a edges $E_1..E_6$ as pairs of zero-based vertices.
const CUSATIS_EDGES: [[usize; 2]; 6] = [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]];

/// The Workbench facet order as (face $F_v$, edge $E_e$), both 1-based as in Cusatis 2011a.
const WORKBENCH_FACE_EDGE: [(usize, usize); 12] = [
    (3, 1),
    (4, 1),
    (2, 2),
    (4, 2),
    (2, 3),
    (3, 3),
    (1, 4),
    (4, 4),
    (1, 5),
    (3, 5),
    (1, 6),
    (2, 6),
];

/// The Workbench facet order as (edge, zero-based vertex opposite the face), in the file's vertex
/// numbering of the tet.
pub const WORKBENCH_FACETS: [([usize; 2], usize); 12] = {
    let mut out = [([0, 0], 0); 12];
    let mut k = 0;
    while k < 12 {
        let (f, e) = WORKBENCH_FACE_EDGE[k];
        out[k] = (CUSATIS_EDGES[e - 1], f - 1);
        k += 1;
    }
    out
};

/// The facet map of one tet: `map[k]` is the index in [`crate::tessellation::FACET_TABLE`] of the
/// facet in row `k` (Workbench order) of the tet, when our local vertex `perm[v]` is the file's
/// vertex `v`.
pub fn facet_map(perm: [usize; 4]) -> [usize; 12] {
    use crate::tessellation::FACET_TABLE;
    std::array::from_fn(|k| {
        let ([a, b], o) = WORKBENCH_FACETS[k];
        let (a, b, o) = (perm[a], perm[b], perm[o]);
        let (a, b) = (a.min(b), a.max(b));
        FACET_TABLE
            .iter()
            .position(|&(e, oo)| e == [a, b] && oo == o)
            .expect("every (edge, face) pair of a tet is in FACET_TABLE")
    })
}

/// Our local vertex of each file vertex: the identity for a positive tet, vertices 3 and 4 swapped for
/// a negative one (the reorientation of [`crate::mesh::TetMesh::new`]).
pub(crate) fn tet_perm(negative: bool) -> [usize; 4] {
    if negative { [0, 1, 3, 2] } else { [0, 1, 2, 3] }
}
