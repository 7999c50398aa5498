//! The four experiments of the talk as presets (spec §8): each derives supports, platens and
//! loading from the specimen, so a shipped scene needs only `[experiment] preset = "…"`.
//! `ldpm scene expand` prints the generic tables a preset stands for; a scene may write those out
//! instead (research set-ups).
//!
//! Loading follows the stepper. Static arc-length runs use the talk's formulation $F^{ext}=\lambda q$
//! (spec §5.1): a force on a rigid platen's master, whose displacement is the control. The
//! displacement stepper and the explicit solver drive displacements instead (spec §5.8, §7.2:
//! the explicit solver needs a prescribed motion, and a platen master has no mass of its own): the
//! loaded nodes move by $\lambda\cdot$`value` and the control is their mean displacement. Both forms
//! load the same nodes in the same direction; a force-loaded platen may tilt where its holds allow,
//! a prescribed motion may not.
//!
//! Coordinates: $h$ is the boundary-node spacing (default $1.1\,d_0$, spec §1.3); strips are
//! $\pm h$ wide so that they hold a few boundary nodes across the thickness.
//!
//! | preset | specimen | supports | loaded | control | curve |
//! |---|---|---|---|---|---|
//! | `three_point_bending` | notched beam (x length, y thickness, z depth) | bottom lines at $x=(L\mp S)/2$: $u_{x,y,z}$ (left), $u_{y,z}$ (right) | top strip at $x=L/2$, $-z$ | deflection; CMOD at the notch mouth | load–deflection, load–CMOD |
//! | `unconfined_compression` | prism or cylinder (z axis) | bottom face: $u_z$, and $u_{x,y}$ when bonded | top face, $-z$ | shortening | σ = P/A vs ε = δ/H |
//! | `biaxial` | plate (loaded in x–y) | faces x−, y−: normal DOF; one node $u_z$ | faces x+, y+ (frictionless platens), stresses in `ratio` | major displacement | σ₁ vs ε₁ |
//! | `tensile_splitting` | disc with bearing flats (z axis, loaded along y) | bottom flat: $u_{x,y}$, one node $u_z$ | top flat, $-y$ | diametral displacement | σ_N = 2P/(πDt) |

use crate::boundary::{Axis, Dof, Face, Region, Strip, Tie};
use crate::geometry::Specimen;
use crate::scene::tables::{
    CmodTable, ControlTable, DisplacementTable, ExperimentTable, ForceTable, LoadingTable,
    PlatenKind, PlatenTable, PlotKind, Preset, StepperName, SupportTable,
};

/// The generic tables of a run: what a preset expands to, or what a scene writes out.
#[derive(Clone, Debug, PartialEq)]
pub struct RunTables {
    pub supports: Vec<SupportTable>,
    pub platens: Vec<PlatenTable>,
    pub loading: LoadingTable,
}

/// A preset that does not fit the scene: (key, reason).
pub type PresetProblem = (String, String);

fn strip(axis: Axis, at: f64, half_width: f64) -> Option<Strip> {
    Some(Strip {
        axis,
        at,
        half_width,
    })
}

/// Expands `[experiment]` for `specimen` with boundary spacing `h` and bounding box `(lo, hi)` of
/// the solid, for the given stepper.
pub fn expand(
    e: &ExperimentTable,
    specimen: &Specimen,
    h: f64,
    (lo, hi): ([f64; 3], [f64; 3]),
    stepper: StepperName,
) -> Result<RunTables, PresetProblem> {
    let force = stepper == StepperName::ArcLength;
    let centre = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
    let size = [0, 1, 2].map(|k| hi[k] - lo[k]);
    let wrong_shape = |want: &str| {
        Err((
            "experiment.preset".to_string(),
            format!(
                "preset \"{}\" needs a {want} specimen (shape = \"{}\")",
                e.preset.name(),
                specimen.shape_name()
            ),
        ))
    };
    // A loaded node set: a platen with a force (arc-length) or a prescribed displacement.
    let loaded = |name: &str,
                  region: Region,
                  tie: Tie,
                  normal: usize,
                  master: [f64; 3],
                  hold: Vec<Dof>,
                  sign: f64,
                  value: f64|
     -> (Option<PlatenTable>, LoadingPart) {
        let dof = Dof::translation(normal);
        if force {
            (
                Some(PlatenTable {
                    name: name.into(),
                    region,
                    tie,
                    normal: Some(Axis::of(normal)),
                    master: Some(master),
                    fix: hold,
                }),
                LoadingPart {
                    force: Some(ForceTable {
                        platen: name.into(),
                        dof,
                        value: sign * value,
                    }),
                    displacement: None,
                    control: ControlTable {
                        platen: Some(name.into()),
                        region: None,
                        measure: None,
                        dof: Some(dof),
                        scale: sign,
                    },
                },
            )
        } else {
            (
                None,
                LoadingPart {
                    force: None,
                    displacement: Some(DisplacementTable {
                        name: name.into(),
                        region: region.clone(),
                        dof,
                        value: sign,
                    }),
                    control: ControlTable {
                        platen: None,
                        region: Some(region),
                        measure: None,
                        dof: Some(dof),
                        scale: sign,
                    },
                },
            )
        }
    };
    let mut supports = Vec::new();
    let mut acc = Acc::default();
    let loading = |acc: Acc, control, target, cmod, stress, strain, plot| {
        (
            acc.platens,
            LoadingTable {
                forces: acc.forces,
                displacements: acc.displacements,
                control,
                target,
                cycles: e.cycles.clone(),
                cmod,
                stress_per_load: stress,
                strain_per_control: strain,
                plot: Some(plot),
            },
        )
    };
    let (platens, tables) = match e.preset {
        Preset::ThreePointBending => {
            let Specimen::NotchedBeam {
                depth,
                thickness,
                length,
                span,
                ..
            } = *specimen
            else {
                return wrong_shape("notched_beam");
            };
            let bottom = |x: f64, w: f64| Region {
                face: Some(Face::ZMin),
                strip: strip(Axis::X, x, w),
                ..Default::default()
            };
            supports.push(SupportTable {
                name: "left".into(),
                region: bottom(0.5 * (length - span), 0.6 * h),
                fix: vec![Dof::Ux, Dof::Uy, Dof::Uz],
            });
            supports.push(SupportTable {
                name: "right".into(),
                region: bottom(0.5 * (length + span), 0.6 * h),
                fix: vec![Dof::Uy, Dof::Uz],
            });
            let top = Region {
                face: Some(Face::ZMax),
                strip: strip(Axis::X, 0.5 * length, h),
                ..Default::default()
            };
            let control = acc.push(loaded(
                "load",
                top,
                Tie::Bonded,
                2,
                [0.5 * length, 0.5 * thickness, depth],
                Vec::new(),
                -1.0,
                1.0,
            ));
            let mid = 0.5 * length;
            let cmod = CmodTable {
                a: bottom(mid - 0.75 * h, 0.75 * h),
                b: bottom(mid + 0.75 * h, 0.75 * h),
                dof: Dof::Ux,
            };
            loading(
                acc,
                control,
                e.target.unwrap_or(0.15),
                Some(cmod),
                None,
                None,
                PlotKind::LoadDisplacement,
            )
        }
        Preset::UnconfinedCompression => {
            let area = match *specimen {
                Specimen::Prism { size } => size[0] * size[1],
                Specimen::Cylinder { diameter, .. } => {
                    0.25 * std::f64::consts::PI * diameter.powi(2)
                }
                _ => return wrong_shape("prism or cylinder"),
            };
            let height = size[2];
            let bonded = e.platens.unwrap_or(PlatenKind::Bonded) == PlatenKind::Bonded;
            let base = Region::face(Face::ZMin);
            if bonded {
                supports.push(SupportTable {
                    name: "base".into(),
                    region: base,
                    fix: vec![Dof::Ux, Dof::Uy, Dof::Uz],
                });
            } else {
                supports.push(SupportTable {
                    name: "base".into(),
                    region: base,
                    fix: vec![Dof::Uz],
                });
                supports.push(SupportTable {
                    name: "pin".into(),
                    region: Region {
                        face: Some(Face::ZMin),
                        nearest: Some([centre[0], centre[1], lo[2]]),
                        ..Default::default()
                    },
                    fix: vec![Dof::Ux, Dof::Uy],
                });
                supports.push(SupportTable {
                    name: "guide".into(),
                    region: Region {
                        face: Some(Face::ZMin),
                        nearest: Some([hi[0], centre[1], lo[2]]),
                        ..Default::default()
                    },
                    fix: vec![Dof::Uy],
                });
            }
            let top = Region::face(Face::ZMax);
            if bonded && !force {
                supports.push(SupportTable {
                    name: "top_bond".into(),
                    region: top.clone(),
                    fix: vec![Dof::Ux, Dof::Uy],
                });
            }
            let (tie, hold) = if bonded {
                (
                    Tie::Bonded,
                    vec![Dof::Ux, Dof::Uy, Dof::Rx, Dof::Ry, Dof::Rz],
                )
            } else {
                (Tie::Normal, vec![Dof::Rx, Dof::Ry])
            };
            let control = acc.push(loaded(
                "top",
                top,
                tie,
                2,
                [centre[0], centre[1], hi[2]],
                hold,
                -1.0,
                1.0,
            ));
            loading(
                acc,
                control,
                e.target.unwrap_or(0.005 * height),
                None,
                Some(1.0 / area),
                Some(1.0 / height),
                PlotKind::StressStrain,
            )
        }
        Preset::Biaxial => {
            if !matches!(specimen, Specimen::Plate { .. }) {
                return wrong_shape("plate");
            }
            let r = e.ratio.unwrap_or([-1.0, 0.0]);
            let rmax = r[0].abs().max(r[1].abs());
            let r = [r[0] / rmax, r[1] / rmax];
            supports.push(SupportTable {
                name: "x0".into(),
                region: Region::face(Face::XMin),
                fix: vec![Dof::Ux],
            });
            supports.push(SupportTable {
                name: "y0".into(),
                region: Region::face(Face::YMin),
                fix: vec![Dof::Uy],
            });
            supports.push(SupportTable {
                name: "z0".into(),
                region: Region {
                    face: Some(Face::ZMin),
                    nearest: Some([centre[0], centre[1], lo[2]]),
                    ..Default::default()
                },
                fix: vec![Dof::Uz],
            });
            // Force per unit of λ (MPa): stress ratio × face area.
            let areas = [size[1] * size[2], size[0] * size[2]];
            let major = if r[0].abs() >= r[1].abs() { 0 } else { 1 };
            let mut control = None;
            for a in 0..2 {
                let face = Face::of(a, true);
                let mut master = centre;
                master[a] = hi[a];
                let hold = if a == 0 {
                    vec![Dof::Ry, Dof::Rz]
                } else {
                    vec![Dof::Rx, Dof::Rz]
                };
                let name = ["px", "py"][a];
                if r[a] == 0.0 {
                    // A frictionless platen that carries no load: the face stays plane.
                    acc.platens.push(PlatenTable {
                        name: name.into(),
                        region: Region::face(face),
                        tie: Tie::Normal,
                        normal: Some(Axis::of(a)),
                        master: Some(master),
                        fix: hold,
                    });
                    continue;
                }
                let sign = r[a].signum();
                let value = if force {
                    r[a].abs() * areas[a]
                } else {
                    r[a].abs()
                };
                let c = acc.push(loaded(
                    name,
                    Region::face(face),
                    Tie::Normal,
                    a,
                    master,
                    hold,
                    sign,
                    value,
                ));
                if a == major {
                    control = Some(c);
                }
            }
            let control = control.expect("the major axis has a nonzero ratio");
            let tension = r[major] > 0.0;
            let target = e
                .target
                .unwrap_or(if tension { 0.0005 } else { 0.005 } * size[major]);
            let stress = if force {
                1.0 / (r[0].abs() * areas[0] + r[1].abs() * areas[1])
            } else {
                1.0 / areas[major]
            };
            loading(
                acc,
                control,
                target,
                None,
                Some(stress),
                Some(1.0 / size[major]),
                PlotKind::StressStrain,
            )
        }
        Preset::TensileSplitting => {
            let Specimen::Disc {
                diameter,
                thickness,
                bearing_strip_width,
            } = *specimen
            else {
                return wrong_shape("disc");
            };
            if bearing_strip_width.is_none() {
                return Err((
                    "specimen.bearing_strip_width".into(),
                    "preset \"tensile_splitting\" loads the disc through its bearing flats: give \
                     bearing_strip_width"
                        .into(),
                ));
            }
            supports.push(SupportTable {
                name: "bottom".into(),
                region: Region::face(Face::YMin),
                fix: vec![Dof::Ux, Dof::Uy],
            });
            supports.push(SupportTable {
                name: "z0".into(),
                region: Region {
                    face: Some(Face::YMin),
                    nearest: Some([centre[0], lo[1], centre[2]]),
                    ..Default::default()
                },
                fix: vec![Dof::Uz],
            });
            let control = acc.push(loaded(
                "top",
                Region::face(Face::YMax),
                Tie::Bonded,
                1,
                [centre[0], hi[1], centre[2]],
                vec![Dof::Ux, Dof::Uz, Dof::Rx, Dof::Ry, Dof::Rz],
                -1.0,
                1.0,
            ));
            loading(
                acc,
                control,
                e.target.unwrap_or(0.002 * diameter),
                None,
                Some(2.0 / (std::f64::consts::PI * diameter * thickness)),
                None,
                PlotKind::StressDisplacement,
            )
        }
    };
    Ok(RunTables {
        supports,
        platens,
        loading: tables,
    })
}

#[derive(Default)]
struct Acc {
    platens: Vec<PlatenTable>,
    forces: Vec<ForceTable>,
    displacements: Vec<DisplacementTable>,
}

impl Acc {
    fn push(&mut self, (p, part): (Option<PlatenTable>, LoadingPart)) -> ControlTable {
        self.platens.extend(p);
        self.forces.extend(part.force);
        self.displacements.extend(part.displacement);
        part.control
    }
}

struct LoadingPart {
    force: Option<ForceTable>,
    displacement: Option<DisplacementTable>,
    control: ControlTable,
}
