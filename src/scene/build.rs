//! The composition root of a run: scene → mesh → model inputs → constraints → loads and measures.
//! [`Setup::new`] does everything that does not depend on the law's type; [`crate::run`] then
//! builds the model, the problem, the stepper, the driver and the observers from it. The CLI, the
//! examples, the benches and the tests all start here.
//!
//! What is resolved here (spec §2.6, §5.1):
//! - node sets of every support, platen, prescribed displacement, control and CMOD region
//!   ([`crate::boundary::Region::select`]); a region that selects no node is an error naming it;
//! - the DOF map $u=\bar u+\lambda\hat u+Tu_r$ with supports (fixed), prescribed displacements
//!   (pattern $\hat u$), platen ties and held master DOFs; a DOF constrained twice is an error naming
//!   both items;
//! - the reduced reference load $q_r$ (forces on platen master DOFs);
//! - the control displacement as weights on full DOFs and unknowns
//!   ([`crate::solve::lattice::Control`]); the CMOD as weights on full DOFs;
//! - reaction measures: per support and per fixed translation, $\sum f_{int}$ over its DOFs; per
//!   platen, the resultant along its normal over its tied nodes.

use crate::assembly::DofMap;
use crate::boundary::{Constraints, Dof, MasterInfo};
use crate::error::SceneError;
use crate::experiments::RunTables;
use crate::io::workbench::{FacetSource, WorkbenchError};
use crate::material::LawSpec;
use crate::scene::Scene;
use crate::scene::tables::StepperName;
use crate::scene::tables::WorkbenchFacets;
use crate::solve::lattice::{Control, ControlDof};
use crate::tessellation::Tessellation;
use std::path::Path;
use std::time::Instant;

/// Mesh figures of a run.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct MeshStats {
    pub particles: usize,
    pub boundary_nodes: usize,
    pub nodes: usize,
    pub tets: usize,
    pub facets: usize,
    pub notch_facets_removed: usize,
    pub seconds: f64,
}

impl MeshStats {
    /// The counts of an imported mesh (CSV or Workbench): particles are its non-boundary nodes.
    fn of_imported(tess: &Tessellation, notch_facets_removed: usize, seconds: f64) -> Self {
        let boundary = tess.mesh.nodes.iter().filter(|n| n.is_boundary).count();
        Self {
            particles: tess.n_nodes() - boundary,
            boundary_nodes: boundary,
            nodes: tess.n_nodes(),
            tets: tess.n_tets(),
            facets: tess.n_facets(),
            notch_facets_removed,
            seconds,
        }
    }
}

/// A named linear measure $\sum_d w_d x_d$ on full DOFs (of displacements or internal forces).
#[derive(Clone, Debug, PartialEq)]
pub struct Measure {
    pub name: String,
    pub weights: Vec<(usize, f64)>,
}

impl Measure {
    pub fn eval(&self, x: &[f64]) -> f64 {
        self.weights.iter().map(|&(d, w)| w * x[d]).sum()
    }
}

/// Everything a run needs that does not depend on the law's type.
#[derive(Debug)]
pub struct Setup {
    pub scene: Scene,
    /// Where the scene came from (a path or `builtin:NAME`).
    pub source: String,
    pub tables: RunTables,
    pub tess: Tessellation,
    pub law: LawSpec,
    pub mesh: MeshStats,
    pub dofs: DofMap,
    pub masters: Vec<MasterInfo>,
    /// Reduced reference load $q_r$ (zero without forces).
    pub load: Vec<f64>,
    pub control: Control,
    /// CMOD weights on full displacements, where defined.
    pub cmod: Option<Measure>,
    /// Reactions: weights on full internal forces.
    pub reactions: Vec<Measure>,
    /// Seconds spent in [`Setup::new`] after the mesh.
    pub seconds: f64,
    /// What the import of a `[mesh]` reported (checks, facet comparison).
    pub mesh_import: Option<crate::io::workbench::ImportReport>,
}

/// The boundary conditions of a run on a tessellation: the DOF map with supports, platens and
/// prescribed displacements, the reference load, the control, the CMOD and the reaction measures.
/// The one place where the regions of [`RunTables`] become node sets and constraints (runs and the
/// uniaxial elastic test, [`crate::uniaxial`], both build theirs here).
#[derive(Debug)]
pub struct BoundaryConditions {
    pub dofs: DofMap,
    pub masters: Vec<MasterInfo>,
    /// Reduced reference load $q_r$ (zero without forces).
    pub load: Vec<f64>,
    pub control: Control,
    pub cmod: Option<Measure>,
    pub reactions: Vec<Measure>,
}

impl BoundaryConditions {
    /// Resolves `tables` on `tess`; errors name `source` and the table key.
    pub fn build(
        tables: &RunTables,
        tess: &Tessellation,
        source: &str,
    ) -> Result<Self, SceneError> {
        let mesh = &tess.mesh;
        let n_nodes = tess.n_nodes();
        let sel = |r: &crate::boundary::Region, what: &str| {
            r.select(mesh, what)
                .map_err(|e| build_err(source, what, e.to_string()))
        };
        let mut c = Constraints::new(n_nodes);
        let mut reactions = Vec::new();
        for s in &tables.supports {
            let key = format!("supports.{}", s.name);
            let nodes = sel(&s.region, &format!("{key}.region"))?;
            c.fix(&nodes, &s.fix, &key)
                .map_err(|e| build_err(source, &key, e.to_string()))?;
            for d in s.fix.iter().filter(|d| d.index() < 3) {
                reactions.push(Measure {
                    name: format!("reaction_{}_{}", s.name, d.name()),
                    weights: nodes.iter().map(|&i| (6 * i + d.index(), 1.0)).collect(),
                });
            }
        }
        let mut platen_index = Vec::new();
        for p in &tables.platens {
            let key = format!("platens.{}", p.name);
            let nodes = sel(&p.region, &format!("{key}.region"))?;
            let normal = p
                .normal
                .map(|a| a.index())
                .or(p.region.face.map(|f| f.axis_side().0))
                .unwrap_or(2);
            let master = p.master.unwrap_or_else(|| {
                let mut x = [0.0; 3];
                for &i in &nodes {
                    for k in 0..3 {
                        x[k] += mesh.nodes[i].x[k] / nodes.len() as f64;
                    }
                }
                x
            });
            let m = c
                .platen(mesh, &nodes, p.tie, normal, master, &key)
                .map_err(|e| build_err(source, &key, e.to_string()))?;
            for d in &p.fix {
                c.hold_master(m, d.index());
            }
            let axis = Dof::translation(normal);
            reactions.push(Measure {
                name: format!("reaction_{}_{}", p.name, axis.name()),
                weights: nodes.iter().map(|&i| (6 * i + normal, 1.0)).collect(),
            });
            platen_index.push((p.name.clone(), m));
        }
        let l = &tables.loading;
        let mut displaced = Vec::new();
        for d in &l.displacements {
            let key = format!("loading.displacements.{}", d.name);
            let nodes = sel(&d.region, &format!("{key}.region"))?;
            c.prescribe(&nodes, d.dof, d.value, &key)
                .map_err(|e| build_err(source, &key, e.to_string()))?;
            if d.dof.index() < 3 {
                reactions.push(Measure {
                    name: format!("reaction_{}_{}", d.name, d.dof.name()),
                    weights: nodes
                        .iter()
                        .map(|&i| (6 * i + d.dof.index(), 1.0))
                        .collect(),
                });
            }
            displaced.push((d.name.clone(), nodes));
        }
        let (dofs, masters) = c
            .build()
            .map_err(|e| build_err(source, "boundary conditions", e.to_string()))?;
        let master_of = |name: &str| platen_index.iter().find(|(n, ..)| n == name).map(|x| x.1);
        // Reference load on platen masters.
        let mut load = vec![0.0; dofs.n_reduced()];
        for f in &l.forces {
            let key = format!("loading.forces.{}", f.platen);
            let m = master_of(&f.platen).ok_or_else(|| {
                build_err(source, &key, format!("no platen named `{}`", f.platen))
            })?;
            let r = dofs.master_unknown(m, f.dof.index()).ok_or_else(|| {
                build_err(
                    source,
                    &key,
                    format!(
                        "DOF {} of platen `{}` is held (fixed or reached by no tie): a force on \
                         it does nothing",
                        f.dof.name(),
                        f.platen
                    ),
                )
            })?;
            load[r] += f.value;
        }
        // Control displacement.
        let ctl = &l.control;
        let control = if let Some(p) = &ctl.platen {
            let dof = ctl.dof.unwrap_or(Dof::Uz);
            let m = master_of(p).ok_or_else(|| {
                build_err(source, "loading.control.platen", format!("no platen `{p}`"))
            })?;
            let r = dofs.master_unknown(m, dof.index()).ok_or_else(|| {
                build_err(
                    source,
                    "loading.control.dof",
                    format!(
                        "DOF {} of platen `{p}` is held: it cannot measure the control",
                        dof.name()
                    ),
                )
            })?;
            Control(vec![(ControlDof::Unknown(r), ctl.scale)])
        } else if let Some(r) = &ctl.region {
            let dof = ctl.dof.unwrap_or(Dof::Uz);
            let nodes = sel(r, "loading.control.region")?;
            let fixed = nodes.iter().all(|&i| {
                let d = 6 * i + dof.index();
                dofs.row(d).next().is_none() && dofs.u_hat()[d] == 0.0
            });
            if fixed {
                return Err(build_err(
                    source,
                    "loading.control",
                    format!(
                        "DOF {} of every node of the control region is fixed: the control would \
                         never move",
                        dof.name()
                    ),
                ));
            }
            let w = ctl.scale / nodes.len() as f64;
            Control(
                nodes
                    .iter()
                    .map(|&i| (ControlDof::Full(6 * i + dof.index()), w))
                    .collect(),
            )
        } else {
            Control(Vec::new())
        };
        let cmod = match &l.cmod {
            Some(cm) => {
                let a = sel(&cm.a, "loading.cmod.a")?;
                let b = sel(&cm.b, "loading.cmod.b")?;
                let c = cm.dof.index();
                let mut w: Vec<(usize, f64)> = a
                    .iter()
                    .map(|&i| (6 * i + c, -1.0 / a.len() as f64))
                    .collect();
                w.extend(b.iter().map(|&i| (6 * i + c, 1.0 / b.len() as f64)));
                Some(Measure {
                    name: "cmod".into(),
                    weights: w,
                })
            }
            None => None,
        };
        let control = if ctl.measure.is_some() {
            let cm = cmod.as_ref().ok_or_else(|| {
                build_err(source, "loading.control.measure", "needs [loading.cmod]")
            })?;
            Control(
                cm.weights
                    .iter()
                    .map(|&(d, w)| (ControlDof::Full(d), ctl.scale * w))
                    .collect(),
            )
        } else {
            control
        };
        Ok(Self {
            dofs,
            masters,
            load,
            control,
            cmod,
            reactions,
        })
    }

    /// The reaction measure named `name`, if any.
    pub fn reaction(&self, name: &str) -> Option<&Measure> {
        self.reactions.iter().find(|m| m.name == name)
    }
}

/// The mesh of `[mesh] nodes`, `tets` (CSV): sized from the line counts against `[limits]
/// max_memory_gb` before it is read (a node per line, about 6 tets per node:
/// [`crate::io::workbench::FamilySize`] sizes it the same way), read and validated by
/// [`TetMesh::read_csv`](crate::mesh::TetMesh::read_csv), tessellated with the node diameters as
/// written and cut by the specimen's notch, as a generated mesh is.
fn csv_mesh(
    scene: &Scene,
    source: &str,
    nodes: &Path,
    tets: &Path,
) -> Result<(Tessellation, usize), SceneError> {
    let lines = |p: &Path, key: &str| {
        crate::io::workbench::count_lines(p)
            .map(|c| c.unwrap_or((0, 0)))
            .map_err(|e| build_err(source, key, e.to_string()))
    };
    let (n_lines, n_bytes) = lines(nodes, "mesh.nodes")?;
    let (t_lines, t_bytes) = lines(tets, "mesh.tets")?;
    let size = crate::io::workbench::FamilySize {
        node_lines: n_lines,
        tet_lines: t_lines,
        largest_file_bytes: n_bytes.max(t_bytes),
        ..Default::default()
    };
    let explicit = scene.solver.stepper == crate::scene::tables::StepperName::Explicit;
    size.check(!explicit, scene.limits.max_memory_gb)
        .map_err(|r| {
            build_err(
                source,
                crate::limits::KEY,
                format!("{} and {}: {r}", nodes.display(), tets.display()),
            )
        })?;
    let key = |e: &crate::error::MeshError| {
        if e.to_string().contains(&tets.display().to_string()) {
            "mesh.tets"
        } else {
            "mesh.nodes"
        }
    };
    let mesh = crate::mesh::TetMesh::read_csv(nodes, tets)
        .map_err(|e| build_err(source, key(&e), e.to_string()))?;
    let mut tess = Tessellation::new(mesh, &crate::tessellation::TessellationOptions::default())
        .map_err(|e| build_err(source, "mesh.tets", e.to_string()))?;
    let spec = scene
        .geometry_spec()
        .map_err(|e| build_err(source, "specimen", e.to_string()))?;
    let removed = match spec.specimen.notch() {
        Some(n) => crate::geometry::notch_facets(&mut tess, &n),
        None => 0,
    };
    Ok((tess, removed))
}

fn build_err(file: &str, key: impl Into<String>, reason: impl Into<String>) -> SceneError {
    SceneError::Build {
        file: file.into(),
        key: key.into(),
        reason: reason.into(),
    }
}

impl Setup {
    /// Builds the setup of a validated scene (`source` names it in errors).
    pub fn new(scene: Scene, source: &str) -> Result<Self, SceneError> {
        let t0 = Instant::now();
        let tables = scene
            .run_tables()
            .map_err(|(k, r)| build_err(source, k, r))?;
        let law = match &scene.material {
            Some(m) => m
                .resolve()
                .map_err(|e| build_err(source, "material", e.to_string()))?,
            None => {
                return Err(build_err(
                    source,
                    "material",
                    "a run needs a [material] table",
                ));
            }
        };
        let base = Path::new(source)
            .parent()
            .filter(|_| Path::new(source).is_file())
            .unwrap_or(Path::new(""));
        let (tess, mesh, mesh_import) = match &scene.mesh {
            Some(m) if m.workbench.is_none() => {
                let (nodes, tets) = match (&m.nodes, &m.tets) {
                    (Some(n), Some(t)) => (base.join(n), base.join(t)),
                    _ => return Err(build_err(source, "mesh.nodes", "needs nodes and tets")),
                };
                let (tess, removed) = csv_mesh(&scene, source, &nodes, &tets)?;
                let stats = MeshStats::of_imported(&tess, removed, t0.elapsed().as_secs_f64());
                (tess, stats, None)
            }
            Some(m) => {
                let prefix = base.join(m.workbench.as_deref().unwrap_or_default());
                let facets = match m.facets.unwrap_or_default() {
                    WorkbenchFacets::AsWritten => FacetSource::AsWritten,
                    WorkbenchFacets::Retessellate => FacetSource::Retessellate {
                        boundary_diameter: m.boundary_diameter.unwrap_or(1.1 * scene.particles.d0),
                    },
                };
                // Sized from the files' line counts before any is parsed.
                let size = crate::io::workbench::measure(&prefix)
                    .map_err(|e| build_err(source, "mesh.workbench", e.to_string()))?;
                let explicit = scene.solver.stepper == crate::scene::tables::StepperName::Explicit;
                size.check(!explicit, scene.limits.max_memory_gb)
                    .map_err(|r| {
                        build_err(
                            source,
                            crate::limits::KEY,
                            format!("{}: {r}", prefix.display()),
                        )
                    })?;
                let imp = crate::io::workbench::import(&prefix, &facets).map_err(|e| {
                    let key = match e {
                        WorkbenchError::BoundaryDiameter { .. } => "mesh.boundary_diameter",
                        _ => "mesh.workbench",
                    };
                    build_err(source, key, e.to_string())
                })?;
                let report = imp.report();
                let tess = imp.tess;
                let stats = MeshStats::of_imported(&tess, 0, t0.elapsed().as_secs_f64());
                (tess, stats, Some(report))
            }
            None => {
                let spec = scene
                    .geometry_spec()
                    .map_err(|e| build_err(source, "particles", e.to_string()))?;
                let g = crate::geometry::generate(&spec, scene.seed)
                    .map_err(|e| build_err(source, "specimen", e.to_string()))?;
                let (tess, removed) = g
                    .tessellate()
                    .map_err(|e| build_err(source, "specimen", e.to_string()))?;
                let stats = MeshStats {
                    particles: g.stats.particles,
                    boundary_nodes: g.stats.boundary_nodes,
                    nodes: tess.n_nodes(),
                    tets: tess.n_tets(),
                    facets: tess.n_facets(),
                    notch_facets_removed: removed,
                    seconds: t0.elapsed().as_secs_f64(),
                };
                (tess, stats, None)
            }
        };
        let t1 = Instant::now();
        let mut s = Self::from_tessellation(scene, source, tables, tess, law)?;
        s.mesh = mesh;
        s.mesh_import = mesh_import;
        s.seconds = t1.elapsed().as_secs_f64();
        Ok(s)
    }

    /// Builds the setup on a given tessellation (an imported mesh, a test lattice).
    pub fn from_tessellation(
        scene: Scene,
        source: &str,
        tables: RunTables,
        tess: Tessellation,
        law: LawSpec,
    ) -> Result<Self, SceneError> {
        let t0 = Instant::now();
        let bc = BoundaryConditions::build(&tables, &tess, source)?;
        let explicit = scene.solver.stepper == StepperName::Explicit;
        if scene.solver.path_constraint == Some(crate::scene::tables::PathConstraintName::Cmod)
            && bc.cmod.is_none()
        {
            return Err(build_err(
                source,
                "solver.path_constraint",
                "\"cmod\" needs [loading.cmod] (the two node sets of the crack mouth)",
            ));
        }
        if explicit && tables.loading.displacements.is_empty() {
            return Err(build_err(
                source,
                "loading.displacements",
                "stepper = \"explicit\" needs prescribed displacements to drive",
            ));
        }
        Ok(Self {
            scene,
            source: source.into(),
            tables,
            mesh: MeshStats {
                nodes: tess.n_nodes(),
                tets: tess.n_tets(),
                facets: tess.n_facets(),
                ..Default::default()
            },
            tess,
            law,
            dofs: bc.dofs,
            masters: bc.masters,
            load: bc.load,
            control: bc.control,
            cmod: bc.cmod,
            reactions: bc.reactions,
            seconds: t0.elapsed().as_secs_f64(),
            mesh_import: None,
        })
    }

    /// Control displacement of a state: full displacements `u` and unknowns `u_r`.
    pub fn control_of(&self, u: &[f64], u_r: &[f64]) -> f64 {
        self.control
            .0
            .iter()
            .map(|&(d, w)| {
                w * match d {
                    ControlDof::Full(d) => u[d],
                    ControlDof::Unknown(r) => u_r[r],
                }
            })
            .sum()
    }
}
