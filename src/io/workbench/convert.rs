//! Conversion of a read family to a [`TetMesh`] and a [`Tessellation`] (facets re-tessellated or as
//! written), the boundary-diameter estimate, and [`import`], which does it all in one call.

use super::check::{ImportChecks, check, check_nodes, geometry_tol, norm, tfe};
use super::{Kind, WORKBENCH_FACETS, WorkbenchError, WorkbenchFiles, compare, facet_map, tet_perm};
use crate::error::MeshError;
use crate::mesh::{Node, TetMesh, signed_volume, sub};
use crate::tessellation::{
    Cell, FACET_TABLE, Facet, Tessellation, TessellationOptions, facet_frame,
};
use std::path::Path;

/// Where the facets of an imported mesh come from.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum FacetSource {
    /// Our tessellation (spec §1.6) of the file's tets, boundary nodes (d = 0 in the particle file)
    /// given the diameter `boundary_diameter` for the tessellation only: Workbench uses $1.1\,d_0$,
    /// our generator 0.
    Retessellate { boundary_diameter: f64 },
    /// The file's facets: areas, centroids and triangles as written.
    AsWritten,
}

/// How [`estimate_boundary_diameter`] found its value.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimateMethod {
    /// From the edge points of the facets on particle–boundary edges (exact to print precision).
    FacetEdgePoints,
    /// 1.1 × the smallest particle diameter (no facet file): an upper bound of $1.1\,d_0$.
    SmallestParticle,
}

/// The boundary-node diameter used by the tessellation that wrote the files.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct BoundaryDiameterEstimate {
    /// Estimated diameter, mm (the median of the samples).
    pub diameter: f64,
    pub method: EstimateMethod,
    /// Number of facet edge points used (0 for `SmallestParticle`).
    pub samples: usize,
    /// Smallest and largest sample, mm.
    pub min: f64,
    pub max: f64,
}

/// What an import reports (for `summary.json`): the facet source, the validation figures, the
/// boundary-diameter estimate and the facet comparison.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ImportReport {
    pub source: FacetSource,
    pub checks: ImportChecks,
    pub boundary_diameter: Option<BoundaryDiameterEstimate>,
    pub comparison: Option<super::FacetComparison>,
}

/// An imported mesh with its validation figures and the facet comparison, for `summary.json`.
#[derive(Clone, Debug)]
pub struct Import {
    pub source: FacetSource,
    pub tess: Tessellation,
    pub checks: ImportChecks,
    pub boundary_diameter: Option<BoundaryDiameterEstimate>,
    /// The file's facets against our tessellation of the same tets (with the given boundary
    /// diameter, or with the estimate for [`FacetSource::AsWritten`]); `None` without a facet file.
    pub comparison: Option<super::FacetComparison>,
}

/// The mesh and, per tet, whether it was read negatively oriented.
pub(super) fn mesh_and_orientation(
    files: &WorkbenchFiles,
) -> Result<(TetMesh, Vec<bool>), WorkbenchError> {
    let nodes: Vec<Node> = files
        .particles
        .iter()
        .map(|p| Node {
            x: p.x,
            diameter: p.diameter,
            is_boundary: p.diameter == 0.0,
        })
        .collect();
    let mut negative = Vec::with_capacity(files.tets.len());
    let mut tets = Vec::with_capacity(files.tets.len());
    for t in &files.tets {
        let x = t.map(|v| nodes[v as usize].x);
        let neg = signed_volume(&x[0], &x[1], &x[2], &x[3]) < 0.0;
        let p = tet_perm(neg);
        let mut ours = [0u32; 4];
        for v in 0..4 {
            ours[p[v]] = t[v];
        }
        negative.push(neg);
        tets.push(ours);
    }
    let mesh = TetMesh::new(nodes, tets).map_err(|e| mesh_err(files, e))?;
    crate::mesh_check::check_topology(&mesh).map_err(|e| mesh_err(files, e))?;
    Ok((mesh, negative))
}

fn mesh_err(files: &WorkbenchFiles, e: MeshError) -> WorkbenchError {
    match e {
        MeshError::BadTet { tet, reason } => files.err(
            Kind::Tets,
            files.lines.tets[tet],
            1,
            format!("tet {tet}: {reason}"),
        ),
        MeshError::BadNode { node, reason } => files.err(
            Kind::Particles,
            files.lines.particles[node],
            2,
            format!("node {node}: {reason}"),
        ),
        other => WorkbenchError::Invalid(other.to_string()),
    }
}

/// The mesh of the files: node positions from the particle file, boundary nodes where d = 0, tets
/// positively oriented. Checks the node file against the particle file.
pub fn to_mesh(files: &WorkbenchFiles) -> Result<TetMesh, WorkbenchError> {
    check_nodes(files, &mut ImportChecks::default())?;
    Ok(mesh_and_orientation(files)?.0)
}

/// The tessellation of the files, validated by [`check`] first.
pub fn to_tessellation(
    files: &WorkbenchFiles,
    source: &FacetSource,
) -> Result<Tessellation, WorkbenchError> {
    check(files)?;
    match *source {
        FacetSource::Retessellate { boundary_diameter } => retessellate(files, boundary_diameter),
        FacetSource::AsWritten => as_written(files),
    }
}

fn retessellate(files: &WorkbenchFiles, bd: f64) -> Result<Tessellation, WorkbenchError> {
    if !(bd.is_finite() && bd >= 0.0) {
        return Err(WorkbenchError::Invalid(format!(
            "boundary_diameter = {bd}: must be finite and ≥ 0"
        )));
    }
    let (mesh, _) = mesh_and_orientation(files)?;
    let opts = TessellationOptions {
        boundary_radius: Some(0.5 * bd),
    };
    match Tessellation::new_allowing_boundary_overlap(mesh, &opts) {
        Ok(t) => Ok(t),
        Err(e) => {
            let e = mesh_err(files, e);
            // Whose fault: if the files tessellate with point-like boundary nodes, the diameter.
            let zero = TessellationOptions {
                boundary_radius: Some(0.0),
            };
            let fits_without = bd > 0.0
                && Tessellation::new_allowing_boundary_overlap(
                    mesh_and_orientation(files)?.0,
                    &zero,
                )
                .is_ok();
            if fits_without {
                Err(WorkbenchError::BoundaryDiameter {
                    diameter: bd,
                    reason: format!(
                        "too large for this mesh ({e}); Workbench uses 1.1 d0, and 0 keeps the \
                         boundary nodes point-like"
                    ),
                })
            } else {
                Err(e)
            }
        }
    }
}

fn as_written(files: &WorkbenchFiles) -> Result<Tessellation, WorkbenchError> {
    let Some(fd) = &files.facets else {
        return Err(WorkbenchError::Invalid(format!(
            "facets as written need {} and {}, which are missing",
            files.file(Kind::Facets),
            files.file(Kind::FacetVertices)
        )));
    };
    let (mesh, negative) = mesh_and_orientation(files)?;
    let gtol = geometry_tol(files);
    let nt = mesh.tets.len();
    let mut facets = Vec::with_capacity(12 * nt);
    let mut ptr = Vec::with_capacity(nt + 1);
    let mut cells = vec![Cell::default(); mesh.nodes.len()];
    let mut tet_volume = Vec::with_capacity(nt);
    ptr.push(0u32);
    for (t, tet) in mesh.tets.iter().enumerate() {
        tet_volume.push(mesh.tet_volume(tet));
        let x = tet.map(|v| mesh.nodes[v as usize].x);
        let map = facet_map(tet_perm(negative[t]));
        let mut ours = [None; 12];
        for (k, &kk) in map.iter().enumerate() {
            ours[kk] = Some(&fd.rows[12 * t + k]);
        }
        for (kk, &([a, b], _)) in FACET_TABLE.iter().enumerate() {
            let row = ours[kk].expect("facet_map is a permutation");
            let vertices = tfe(&fd.vertices, row, &x[a], &x[b], gtol)
                .expect("checked: a vertex lies on the facet's edge");
            let d = sub(&x[b], &x[a]);
            let length = norm(&d);
            let n = d.map(|c| c * (1.0 / length));
            let centroid = row.centroid;
            facets.push(Facet {
                tet: t as u32,
                i: tet[a],
                j: tet[b],
                local: [a as u8, b as u8],
                length,
                area: row.area,
                centroid,
                frame: facet_frame(&n),
                ri: sub(&centroid, &x[a]),
                rj: sub(&centroid, &x[b]),
                vertices,
            });
            cells[tet[a] as usize].add_subtet(&x[a], &vertices);
            cells[tet[b] as usize].add_subtet(&x[b], &vertices);
        }
        ptr.push(facets.len() as u32);
    }
    Ok(Tessellation {
        mesh,
        facets,
        tet_facet_ptr: ptr,
        cells,
        tet_volume,
    })
}

/// Estimates the boundary-node diameter of the tessellation that wrote the files (see the module
/// docs); `None` if the files have no boundary nodes (d = 0) or no particle.
pub fn estimate_boundary_diameter(files: &WorkbenchFiles) -> Option<BoundaryDiameterEstimate> {
    let is_b = |v: u32| files.particles[v as usize].diameter == 0.0;
    if !files.particles.iter().any(|p| p.diameter == 0.0) {
        return None;
    }
    let mut samples = Vec::new();
    if let Some(fd) = &files.facets {
        let gtol = geometry_tol(files);
        for (t, tet) in files.tets.iter().enumerate() {
            for (k, &([a, b], _)) in WORKBENCH_FACETS.iter().enumerate() {
                let (pa, pb) = (tet[a], tet[b]);
                let (p, q) = match (is_b(pa), is_b(pb)) {
                    (false, true) => (pa, pb),
                    (true, false) => (pb, pa),
                    _ => continue,
                };
                let xp = files.particles[p as usize].x;
                let xq = files.particles[q as usize].x;
                let row = &fd.rows[12 * t + k];
                let Some([_, _, e]) = tfe(&fd.vertices, row, &xp, &xq, gtol) else {
                    continue;
                };
                let l = norm(&sub(&xq, &xp));
                let rp = 0.5 * files.particles[p as usize].diameter;
                samples.push(2.0 * (l + rp - 2.0 * norm(&sub(&e, &xp))));
            }
        }
    }
    if !samples.is_empty() {
        samples.sort_by(f64::total_cmp);
        return Some(BoundaryDiameterEstimate {
            diameter: samples[samples.len() / 2],
            method: EstimateMethod::FacetEdgePoints,
            samples: samples.len(),
            min: samples[0],
            max: samples[samples.len() - 1],
        });
    }
    let dmin = files
        .particles
        .iter()
        .map(|p| p.diameter)
        .filter(|&d| d > 0.0)
        .fold(f64::INFINITY, f64::min);
    dmin.is_finite().then_some(BoundaryDiameterEstimate {
        diameter: 1.1 * dmin,
        method: EstimateMethod::SmallestParticle,
        samples: 0,
        min: 1.1 * dmin,
        max: 1.1 * dmin,
    })
}

impl Import {
    /// The serializable part of the import, for `summary.json`.
    pub fn report(&self) -> ImportReport {
        ImportReport {
            source: self.source,
            checks: self.checks.clone(),
            boundary_diameter: self.boundary_diameter,
            comparison: self.comparison.clone(),
        }
    }
}

/// Reads, validates and converts the family `prefix` in one call, with the comparison of the file's
/// facets against our tessellation of its tets.
pub fn import(prefix: &Path, source: &FacetSource) -> Result<Import, WorkbenchError> {
    let files = super::read(prefix)?;
    let checks = check(&files)?;
    let estimate = estimate_boundary_diameter(&files);
    let tess = match *source {
        FacetSource::Retessellate { boundary_diameter } => retessellate(&files, boundary_diameter)?,
        FacetSource::AsWritten => as_written(&files)?,
    };
    let comparison = match (&files.facets, source) {
        (None, _) => None,
        (Some(_), FacetSource::Retessellate { .. }) => Some(compare(&files, &tess)?),
        (Some(_), FacetSource::AsWritten) => {
            let bd = estimate.map_or(0.0, |e| e.diameter.max(0.0));
            Some(compare(&files, &retessellate(&files, bd)?)?)
        }
    };
    Ok(Import {
        source: *source,
        tess,
        checks,
        boundary_diameter: estimate,
        comparison,
    })
}
