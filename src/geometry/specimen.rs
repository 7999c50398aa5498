//! Specimen shapes of the four validation experiments (spec §1.3, §1.5, §8) and their solids.
//!
//! Coordinates (mm). Box-like specimens occupy $\[0,L_x\]\times\[0,L_y\]\times\[0,L_z\]$. The notched beam of
//! three-point bending lies along x (length $L$), across y (thickness $b$), with z up (depth $D$);
//! its notch is the plane $x=L/2$ from the bottom face $z=0$ up to $z=a_0$, through the whole
//! thickness, of zero width (spec §1.5 PROPOSAL: lattice elements crossing it are cut after the
//! tessellation, see [`Notch`]). Cylinders and discs have their axis along z, the base at $z=0$ and
//! the centre of the cross-section at $x=y=0$; a disc is loaded along y.
//!
//! Curved surfaces are replaced by a prism over a convex polygon ([`Solid::Extruded`]): a circle of
//! diameter $D$ becomes a regular $N$-gon with $N=\max(12,\lceil\pi D/h\rceil)$ vertices on the circle
//! ($h$ = boundary node spacing), so its sides are at most $h$ long and the polygon lies inside the
//! circle by at most the sagitta $R\,(1-\cos(\pi/N))$. With bearing strips of width $b$ the disc is
//! cut flat at $y=\pm\sqrt{R^2-b^2/4}$: the two flats are the contact strips of the loading platens.
//! The volume of the polygonal prism is what is meshed (and what the cells sum to); the analytic
//! volume of the curved shape is reported beside it. Trigonometric functions come from the
//! pure-Rust `libm`, so polygon vertices are bit-identical on every platform.

use crate::error::GeometryError;

/// A specimen as described by a scene.
#[derive(Clone, Debug, PartialEq)]
pub enum Specimen {
    /// Rectangular prism (a cube when the three sizes agree), `size` = $[L_x, L_y, L_z]$.
    Prism { size: [f64; 3] },
    /// Thin plate for biaxial loading, `size` = $[L_x, L_y, t]$ (in-plane x, y).
    Plate { size: [f64; 3] },
    /// Circular cylinder, axis z.
    Cylinder { diameter: f64, height: f64 },
    /// Disc for the splitting (Brazilian) test, axis z, loaded along y; optional flat bearing strips.
    Disc {
        diameter: f64,
        thickness: f64,
        bearing_strip_width: Option<f64>,
    },
    /// Notched beam of three-point bending.
    NotchedBeam {
        depth: f64,
        thickness: f64,
        length: f64,
        span: f64,
        notch_depth: f64,
    },
}

/// The notch of a beam: plane $x = x_n$, from $z=0$ up to $z = a_0$ (zero width).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Notch {
    pub x: f64,
    pub depth: f64,
}

impl Notch {
    /// Whether the lattice element $x_i x_j$ crosses the notch: its end points lie on opposite sides
    /// of the plane ($x<x_n$ versus $x\ge x_n$) and it meets the plane below the notch tip.
    pub fn cuts(&self, xi: &[f64; 3], xj: &[f64; 3]) -> bool {
        if (xi[0] < self.x) == (xj[0] < self.x) {
            return false;
        }
        let t = (self.x - xi[0]) / (xj[0] - xi[0]);
        let z = xi[2] + t * (xj[2] - xi[2]);
        z < self.depth
    }
}

/// The solid that is meshed.
#[derive(Clone, Debug, PartialEq)]
pub enum Solid {
    /// Axis-aligned box $\[0, h_0\]\times\[0,h_1\]\times\[0,h_2\]$.
    Box { hi: [f64; 3] },
    /// Prism of height `height` (z from 0) over a convex counter-clockwise polygon in the xy plane.
    Extruded { outline: Vec<[f64; 2]>, height: f64 },
}

fn positive(name: &'static str, v: f64) -> Result<f64, GeometryError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(GeometryError::BadParameter {
            name,
            value: v,
            reason: "must be finite and > 0 (mm)".into(),
        })
    }
}

impl Specimen {
    /// The three-point-bending beam of Grégoire et al. (spec §8.5) for depth D: thickness 50 mm,
    /// length 3.5 D, span 2.5 D, notch depth `notch_ratio` · D.
    pub fn gregoire_beam(depth: f64, notch_ratio: f64) -> Self {
        Specimen::NotchedBeam {
            depth,
            thickness: 50.0,
            length: 3.5 * depth,
            span: 2.5 * depth,
            notch_depth: notch_ratio * depth,
        }
    }

    /// Checks every dimension; the error names the parameter.
    pub fn validate(&self) -> Result<(), GeometryError> {
        match *self {
            Specimen::Prism { size } | Specimen::Plate { size } => {
                for v in size {
                    positive("size", v)?;
                }
            }
            Specimen::Cylinder { diameter, height } => {
                positive("diameter", diameter)?;
                positive("height", height)?;
            }
            Specimen::Disc {
                diameter,
                thickness,
                bearing_strip_width,
            } => {
                positive("diameter", diameter)?;
                positive("thickness", thickness)?;
                if let Some(b) = bearing_strip_width {
                    positive("bearing_strip_width", b)?;
                    if b >= 0.5 * diameter {
                        return Err(GeometryError::BadParameter {
                            name: "bearing_strip_width",
                            value: b,
                            reason: format!("must be below half the diameter ({})", 0.5 * diameter),
                        });
                    }
                }
            }
            Specimen::NotchedBeam {
                depth,
                thickness,
                length,
                span,
                notch_depth,
            } => {
                positive("depth", depth)?;
                positive("thickness", thickness)?;
                positive("length", length)?;
                positive("span", span)?;
                if span > length {
                    return Err(GeometryError::BadParameter {
                        name: "span",
                        value: span,
                        reason: format!("must not exceed the length {length}"),
                    });
                }
                if !(notch_depth.is_finite() && (0.0..depth).contains(&notch_depth)) {
                    return Err(GeometryError::BadParameter {
                        name: "notch_depth",
                        value: notch_depth,
                        reason: format!("must lie in [0, depth = {depth})"),
                    });
                }
            }
        }
        Ok(())
    }

    /// Name of the shape as written in scenes.
    pub fn shape_name(&self) -> &'static str {
        match self {
            Specimen::Prism { .. } => "prism",
            Specimen::Plate { .. } => "plate",
            Specimen::Cylinder { .. } => "cylinder",
            Specimen::Disc { .. } => "disc",
            Specimen::NotchedBeam { .. } => "notched_beam",
        }
    }

    /// The notch, for a notched beam with a notch depth > 0.
    pub fn notch(&self) -> Option<Notch> {
        match *self {
            Specimen::NotchedBeam {
                length,
                notch_depth,
                ..
            } if notch_depth > 0.0 => Some(Notch {
                x: 0.5 * length,
                depth: notch_depth,
            }),
            _ => None,
        }
    }

    /// Volume of the exact (curved) shape, mm³.
    pub fn analytic_volume(&self) -> f64 {
        use std::f64::consts::PI;
        match *self {
            Specimen::Prism { size } | Specimen::Plate { size } => size[0] * size[1] * size[2],
            Specimen::Cylinder { diameter, height } => PI * diameter * diameter / 4.0 * height,
            Specimen::Disc {
                diameter,
                thickness,
                bearing_strip_width,
            } => {
                let r = 0.5 * diameter;
                let mut a = PI * r * r;
                if let Some(b) = bearing_strip_width {
                    // Two circular segments of half-chord b/2 are cut off.
                    let phi = (0.5 * b / r).asin();
                    a -= 2.0 * r * r * (phi - phi.sin() * phi.cos());
                }
                a * thickness
            }
            Specimen::NotchedBeam {
                depth,
                thickness,
                length,
                ..
            } => length * thickness * depth,
        }
    }

    /// The solid that is meshed, with boundary node spacing `h` fixing the polygon of curved shapes.
    pub fn solid(&self, h: f64) -> Solid {
        match *self {
            Specimen::Prism { size } | Specimen::Plate { size } => Solid::Box { hi: size },
            Specimen::NotchedBeam {
                depth,
                thickness,
                length,
                ..
            } => Solid::Box {
                hi: [length, thickness, depth],
            },
            Specimen::Cylinder { diameter, height } => Solid::Extruded {
                outline: circle(0.5 * diameter, h),
                height,
            },
            Specimen::Disc {
                diameter,
                thickness,
                bearing_strip_width,
            } => {
                let outline = match bearing_strip_width {
                    None => circle(0.5 * diameter, h),
                    Some(b) => flattened_circle(0.5 * diameter, b, h),
                };
                Solid::Extruded {
                    outline,
                    height: thickness,
                }
            }
        }
    }
}

/// Regular polygon inscribed in the circle of radius r with sides ≤ h (at least 12).
pub fn circle(r: f64, h: f64) -> Vec<[f64; 2]> {
    let n = ((2.0 * std::f64::consts::PI * r / h).ceil() as usize).max(12);
    (0..n)
        .map(|k| {
            let t = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            [r * libm::cos(t), r * libm::sin(t)]
        })
        .collect()
}

/// Circle of radius r cut flat at y = ±√(r² − b²/4), counter-clockwise, vertices ≤ h apart. Points of
/// a flat share their y coordinate exactly, so each flat is exactly straight.
pub fn flattened_circle(r: f64, b: f64, h: f64) -> Vec<[f64; 2]> {
    use std::f64::consts::PI;
    let hb = 0.5 * b;
    let ys = (r * r - hb * hb).sqrt();
    let phi = libm::atan2(ys, hb); // angle of the flat's right end point
    let mut out = Vec::new();
    // Right arc from −φ to φ (end points are the flat ends, written exactly below).
    let arc = |from: f64, to: f64, out: &mut Vec<[f64; 2]>| {
        let n = (((to - from) * r / h).ceil() as usize).max(2);
        for k in 1..n {
            let t = from + (to - from) * k as f64 / n as f64;
            out.push([r * libm::cos(t), r * libm::sin(t)]);
        }
    };
    let flat = |y: f64, x0: f64, x1: f64, out: &mut Vec<[f64; 2]>| {
        let n = (((x1 - x0).abs() / h).ceil() as usize).max(1);
        for k in 0..n {
            out.push([x0 + (x1 - x0) * k as f64 / n as f64, y]);
        }
    };
    // Counter-clockwise from the bottom flat's right end: right arc, top flat (right to left), left
    // arc, bottom flat (left to right).
    out.push([hb, -ys]);
    arc(-phi, phi, &mut out);
    flat(ys, hb, -hb, &mut out);
    out.push([-hb, ys]);
    arc(PI - phi, PI + phi, &mut out);
    flat(-ys, -hb, hb, &mut out);
    out
}

impl Solid {
    /// Bounding box (low, high corners).
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        match self {
            Solid::Box { hi } => ([0.0; 3], *hi),
            Solid::Extruded { outline, height } => {
                let mut lo = [f64::INFINITY, f64::INFINITY, 0.0];
                let mut hi = [f64::NEG_INFINITY, f64::NEG_INFINITY, *height];
                for p in outline {
                    for k in 0..2 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                }
                (lo, hi)
            }
        }
    }

    /// Volume of the meshed solid.
    pub fn volume(&self) -> f64 {
        match self {
            Solid::Box { hi } => hi[0] * hi[1] * hi[2],
            Solid::Extruded { outline, height } => polygon_area(outline) * height,
        }
    }

    /// Distance from `x` to the surface, positive inside (for convex solids, the smallest distance to
    /// the planes of the faces).
    pub fn inner_distance(&self, x: &[f64; 3]) -> f64 {
        match self {
            Solid::Box { hi } => {
                let mut d = f64::INFINITY;
                for k in 0..3 {
                    d = d.min(x[k]).min(hi[k] - x[k]);
                }
                d
            }
            Solid::Extruded { outline, height } => {
                let mut d = x[2].min(height - x[2]);
                let n = outline.len();
                for i in 0..n {
                    let a = outline[i];
                    let b = outline[(i + 1) % n];
                    let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                    let len = (ex * ex + ey * ey).sqrt();
                    // Inward (left) normal of a counter-clockwise edge.
                    let dist = (-(ey) * (x[0] - a[0]) + ex * (x[1] - a[1])) / len;
                    d = d.min(dist);
                }
                d
            }
        }
    }

    /// Largest distance between the polygon and the circle it approximates (0 for a box).
    pub fn chord_deviation(&self, r: f64) -> f64 {
        match self {
            Solid::Box { .. } => 0.0,
            Solid::Extruded { outline, .. } => {
                let n = outline.len();
                (0..n)
                    .map(|i| {
                        let a = outline[i];
                        let b = outline[(i + 1) % n];
                        let m = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
                        let dm = (m[0] * m[0] + m[1] * m[1]).sqrt();
                        // Flats (far inside the circle by design) are not chords of the circle.
                        let on_circle =
                            |p: [f64; 2]| ((p[0] * p[0] + p[1] * p[1]).sqrt() - r).abs() < 1e-9 * r;
                        if on_circle(a) && on_circle(b) && (a[1] - b[1]).abs() > 0.0 {
                            r - dm
                        } else {
                            0.0
                        }
                    })
                    .fold(0.0, f64::max)
            }
        }
    }
}

/// Area of a counter-clockwise polygon (shoelace formula).
pub fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    0.5 * (0..n)
        .map(|i| p[i][0] * p[(i + 1) % n][1] - p[(i + 1) % n][0] * p[i][1])
        .sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygons_are_convex_counter_clockwise_with_short_sides() {
        for outline in [circle(50.0, 4.4), flattened_circle(50.0, 10.0, 4.4)] {
            let n = outline.len();
            for i in 0..n {
                let (a, b, c) = (outline[i], outline[(i + 1) % n], outline[(i + 2) % n]);
                let cr = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
                assert!(cr >= 0.0, "not convex at vertex {i}");
                let side = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
                assert!(side <= 4.4 + 1e-12, "side {side}");
            }
        }
    }

    #[test]
    fn polygon_volume_approaches_the_circle() {
        // The area of a regular N-gon inscribed in a circle is (N/2) r² sin(2π/N).
        let s = Specimen::Cylinder {
            diameter: 100.0,
            height: 200.0,
        };
        let solid = s.solid(4.4);
        let Solid::Extruded { outline, .. } = &solid else {
            panic!("expected a prism")
        };
        let n = outline.len() as f64;
        let exact = 0.5 * n * 50.0 * 50.0 * (2.0 * std::f64::consts::PI / n).sin() * 200.0;
        assert!((solid.volume() - exact).abs() < 1e-9 * exact);
        assert!(solid.volume() < s.analytic_volume());
        assert!((solid.volume() / s.analytic_volume() - 1.0).abs() < 2e-3);
    }

    #[test]
    fn flattened_disc_area_matches_the_segment_formula() {
        let s = Specimen::Disc {
            diameter: 100.0,
            thickness: 50.0,
            bearing_strip_width: Some(10.0),
        };
        let v = s.solid(0.5).volume();
        // Fine polygon (h = 0.5 mm): relative deficit ≈ (π²/6)(h/πD)²·… < 1e-4.
        assert!(
            (v / s.analytic_volume() - 1.0).abs() < 1e-4,
            "{v} vs {}",
            s.analytic_volume()
        );
    }

    #[test]
    fn notch_cuts_only_elements_crossing_below_the_tip() {
        let n = Notch {
            x: 50.0,
            depth: 10.0,
        };
        assert!(n.cuts(&[45.0, 0.0, 5.0], &[55.0, 0.0, 5.0]));
        assert!(!n.cuts(&[45.0, 0.0, 15.0], &[55.0, 0.0, 15.0]));
        assert!(n.cuts(&[45.0, 0.0, 0.0], &[55.0, 0.0, 19.0])); // crosses at z = 9.5
        assert!(!n.cuts(&[45.0, 0.0, 2.0], &[48.0, 0.0, 2.0]));
    }
}
