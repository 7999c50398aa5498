//! Exact geometric predicates in the crate's orientation convention, with a symbolic perturbation
//! that resolves every cospherical tie consistently.
//!
//! Convention: `orient(a, b, c, d) > 0` exactly when the signed volume
//! $V = \tfrac16 (b-a)\cdot[(c-a)\times(d-a)]$ is positive (the convention of
//! [`crate::mesh::signed_volume`]). The `robust` crate (Shewchuk's adaptive predicates) uses the
//! opposite sign for `orient3d`, so the wrappers below negate it and swap two vertices before
//! `insphere`.
//!
//! **Symbolic perturbation of the lifting.** Lift every point to $(x, |x|^2 + \varepsilon^{\,k})$,
//! where $k$ is the point's rank in lexicographic $(x, y, z)$ order and $0<\varepsilon\ll 1$. The
//! insphere determinant of the perturbed points is a polynomial in $\varepsilon$ whose constant term is
//! the unperturbed determinant; when that vanishes the sign is the sign of the coefficient of the
//! highest-ranked point's monomial, which is (up to sign) the orientation of the other four points.
//! Walking down the ranks until a coefficient is non-zero gives a sign for every input, so no five
//! points are ever cospherical and the Delaunay tetrahedralization is unique. The rule is independent
//! of insertion order because the ranks depend only on coordinates.

use robust::Coord3D;

#[inline(always)]
fn c(p: &[f64; 3]) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Exact orientation: positive if (a, b, c, d) has positive signed volume, zero if coplanar.
#[inline]
pub fn orient(a: &[f64; 3], b: &[f64; 3], cc: &[f64; 3], d: &[f64; 3]) -> f64 {
    -robust::orient3d(c(a), c(b), c(cc), c(d))
}

/// Exact insphere for a positively oriented tet (a, b, c, d): positive if e is strictly inside the
/// circumsphere, negative if outside, zero if cospherical (no perturbation).
#[inline]
pub fn insphere_exact(
    a: &[f64; 3],
    b: &[f64; 3],
    cc: &[f64; 3],
    d: &[f64; 3],
    e: &[f64; 3],
) -> f64 {
    // (b, a, c, d) is positively oriented in the convention of `robust`.
    robust::insphere(c(b), c(a), c(cc), c(d), c(e))
}

/// Lexicographic order of coordinates (a total order on distinct points).
#[inline]
fn lex_less(p: &[f64; 3], q: &[f64; 3]) -> bool {
    (p[0], p[1], p[2]) < (q[0], q[1], q[2])
}

/// Whether `e` lies inside the circumsphere of the positively oriented tet `t`, with ties broken by
/// the symbolic perturbation described in the module docs. Never returns "on the sphere".
///
/// `t` holds the four vertex positions; `e` must differ from each of them.
#[inline]
pub fn in_sphere(t: [&[f64; 3]; 4], e: &[f64; 3]) -> bool {
    let s = insphere_exact(t[0], t[1], t[2], t[3], e);
    if s != 0.0 {
        return s > 0.0;
    }
    in_sphere_tie(t, e)
}

#[cold]
fn in_sphere_tie(t: [&[f64; 3]; 4], e: &[f64; 3]) -> bool {
    // Ranks: indices 0..4 are the tet vertices, 4 is the query point. Sort by decreasing order.
    let pts = [t[0], t[1], t[2], t[3], e];
    let mut idx = [0usize, 1, 2, 3, 4];
    idx.sort_by(|&i, &j| {
        if lex_less(pts[j], pts[i]) {
            std::cmp::Ordering::Less
        } else if lex_less(pts[i], pts[j]) {
            std::cmp::Ordering::Greater
        } else {
            std::cmp::Ordering::Equal
        }
    });
    for &k in &idx[..3] {
        if k == 4 {
            // The query point carries the dominant perturbation: it is lifted above the sphere.
            return false;
        }
        // Replace vertex k by e; the orientation of the result is the sign of the coefficient.
        let mut q = t;
        q[k] = e;
        let o = orient(q[0], q[1], q[2], q[3]);
        if o != 0.0 {
            return o > 0.0;
        }
    }
    // Unreachable for a non-degenerate tet and e distinct from its vertices (see the module docs);
    // answer "outside", which keeps the cavity smaller and the algorithm well defined.
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signs_match_the_signed_volume_convention() {
        let a = [0.0, 0.0, 0.0];
        let b = [1.0, 0.0, 0.0];
        let cc = [0.0, 1.0, 0.0];
        let d = [0.0, 0.0, 1.0];
        assert!(crate::mesh::signed_volume(&a, &b, &cc, &d) > 0.0);
        assert!(orient(&a, &b, &cc, &d) > 0.0);
        assert!(orient(&b, &a, &cc, &d) < 0.0);
        assert!(insphere_exact(&a, &b, &cc, &d, &[0.3, 0.3, 0.3]) > 0.0);
        assert!(insphere_exact(&a, &b, &cc, &d, &[3.0, 3.0, 3.0]) < 0.0);
        assert_eq!(insphere_exact(&a, &b, &cc, &d, &[1.0, 1.0, 0.0]), 0.0);
    }

    #[test]
    fn perturbation_is_antisymmetric_for_the_two_tets_of_a_cospherical_set() {
        // Five cospherical points (unit-cube corners): the two ways of tetrahedralizing them must give
        // opposite answers, i.e. exactly one of the two candidate flips is Delaunay.
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
        ];
        let t1 = [&p[0], &p[1], &p[2], &p[3]];
        assert!(orient(t1[0], t1[1], t1[2], t1[3]) > 0.0);
        let e = &p[4];
        let a = in_sphere(t1, e);
        // Swap roles: tet (1, 2, 3, 4) and query 0.
        let mut t2 = [&p[1], &p[2], &p[3], &p[4]];
        if orient(t2[0], t2[1], t2[2], t2[3]) < 0.0 {
            t2.swap(0, 1);
        }
        let b = in_sphere(t2, &p[0]);
        assert_eq!(insphere_exact(t1[0], t1[1], t1[2], t1[3], e), 0.0);
        // Under the perturbation the 5 points are in general position: e in sphere(0123) iff 0 in
        // sphere(1234) (both say whether the 4-simplex's lifted facet pair is locally convex).
        assert_eq!(a, b);
    }
}
