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
//!
//! **Filters.** Both predicates first evaluate their determinant in floating point, translated to
//! the last point, and accept its sign when it exceeds an error bound of the form $c\,M^k$, where
//! $M$ is the largest coordinate difference ($k=3$ for orient, $k=5$ for insphere). The sum of the
//! absolute values of the monomials is at most $6M^3$ (orient: 6 products of 3 differences) or
//! $72M^5$ (insphere: 4 lifts of 3 squares times 3×3 minors of 6 products, each monomial
//! $\le M^5$). Counting one rounding per difference and per operation on the longest path of the
//! evaluation, each monomial carries a relative error of at most $8\epsilon$ (orient: 3 differences,
//! 5 operations) resp. $17\epsilon$ (insphere: 5 differences, 12 operations), $\epsilon=2^{-53}$, so
//! the error is below $48\epsilon M^3\approx5.3\cdot10^{-15}M^3$ resp.
//! $1224\epsilon M^5\approx2.7\cdot10^{-13}M^5$. The constants used, $c = 5\cdot10^{-14}$ and
//! $c = 10^{-12}$, exceed these by a factor ≥ 3.7. Otherwise (and outside $10^{-50}<M<10^{50}$, where under- or overflow could
//! void the bound) the exact adaptive predicates of `robust` decide.

use robust::Coord3D;

#[inline(always)]
fn c(p: &[f64; 3]) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

const ORIENT_BOUND: f64 = 5e-14;
const INSPHERE_BOUND: f64 = 1e-12;

#[inline(always)]
fn diff(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn max_abs(v: &[[f64; 3]]) -> f64 {
    let mut m: f64 = 0.0;
    for p in v {
        m = m.max(p[0].abs()).max(p[1].abs()).max(p[2].abs());
    }
    m
}

#[inline(always)]
fn in_filter_range(m: f64) -> bool {
    m > 1e-50 && m < 1e50
}

/// Exact orientation: positive if (a, b, c, d) has positive signed volume, zero if coplanar.
#[inline]
pub fn orient(a: &[f64; 3], b: &[f64; 3], cc: &[f64; 3], d: &[f64; 3]) -> f64 {
    let (p, q, r) = (diff(a, d), diff(b, d), diff(cc, d));
    // det[a−d; b−d; c−d] = −6 V.
    let det = p[0] * (q[1] * r[2] - q[2] * r[1])
        + q[0] * (r[1] * p[2] - r[2] * p[1])
        + r[0] * (p[1] * q[2] - p[2] * q[1]);
    let m = max_abs(&[p, q, r]);
    let bound = ORIENT_BOUND * m * m * m;
    if in_filter_range(m) && det.abs() > bound {
        return -det;
    }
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
    let (pa, pb, pc, pd) = (diff(a, e), diff(b, e), diff(cc, e), diff(d, e));
    // xy minors
    let ab = pa[0] * pb[1] - pb[0] * pa[1];
    let bc = pb[0] * pc[1] - pc[0] * pb[1];
    let cd = pc[0] * pd[1] - pd[0] * pc[1];
    let ad = pa[0] * pd[1] - pd[0] * pa[1];
    let ac = pa[0] * pc[1] - pc[0] * pa[1];
    let bd = pb[0] * pd[1] - pd[0] * pb[1];
    // 3×3 minors (rows), expanded along z
    let abc = pa[2] * bc - pb[2] * ac + pc[2] * ab;
    let bcd = pb[2] * cd - pc[2] * bd + pd[2] * bc;
    let acd = pa[2] * cd - pc[2] * ad + pd[2] * ac;
    let abd = pa[2] * bd - pb[2] * ad + pd[2] * ab;
    let lift = |p: &[f64; 3]| p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    // 4×4 lifted determinant, expanded along the lift column.
    let det = -lift(&pa) * bcd + lift(&pb) * acd - lift(&pc) * abd + lift(&pd) * abc;
    let m = max_abs(&[pa, pb, pc, pd]);
    let bound = INSPHERE_BOUND * m * m * m * m * m;
    if in_filter_range(m) && det.abs() > bound {
        // For a positively oriented tet (−6V = det[a−d; b−d; c−d] < 0) the lifted determinant is
        // negative when e is inside.
        return -det;
    }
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
    use rand::{Rng, SeedableRng};

    #[test]
    fn filters_agree_with_the_exact_predicates() {
        // Random points, nearly degenerate ones (tiny offsets from planes and spheres) and exactly
        // degenerate grid points: the filtered sign must equal the adaptive exact sign.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut r = |s: f64| rng.random::<f64>() * s;
        for k in 0..20_000 {
            let scale = [1.0, 100.0, 1e-3][k % 3];
            let mut p: Vec<[f64; 3]> = (0..5).map(|_| [r(scale), r(scale), r(scale)]).collect();
            match k % 4 {
                // d nearly on the plane of a, b, c
                1 => {
                    let t = (r(1.0), r(1.0));
                    for i in 0..3 {
                        p[3][i] = p[0][i]
                            + t.0 * (p[1][i] - p[0][i])
                            + t.1 * (p[2][i] - p[0][i])
                            + (r(2.0) - 1.0) * 1e-15 * scale;
                    }
                }
                // all five on a sphere, up to rounding
                2 => {
                    for q in p.iter_mut() {
                        let (u, v) = (r(std::f64::consts::TAU), r(std::f64::consts::PI));
                        *q = [
                            scale * v.sin() * u.cos(),
                            scale * v.sin() * u.sin(),
                            scale * v.cos(),
                        ];
                    }
                }
                // integer grid: exact ties
                3 => {
                    for q in p.iter_mut() {
                        *q = [(r(3.0)).floor(), (r(3.0)).floor(), (r(3.0)).floor()];
                    }
                }
                _ => {}
            }
            let exact_o = -robust::orient3d(c(&p[0]), c(&p[1]), c(&p[2]), c(&p[3]));
            let sign = |x: f64| (x > 0.0) as i8 - (x < 0.0) as i8;
            assert_eq!(
                sign(orient(&p[0], &p[1], &p[2], &p[3])),
                sign(exact_o),
                "case {k}"
            );
            if exact_o > 0.0 {
                let exact_s = robust::insphere(c(&p[1]), c(&p[0]), c(&p[2]), c(&p[3]), c(&p[4]));
                let s = insphere_exact(&p[0], &p[1], &p[2], &p[3], &p[4]);
                assert_eq!(
                    (s > 0.0, s < 0.0),
                    (exact_s > 0.0, exact_s < 0.0),
                    "case {k}"
                );
            }
        }
    }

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
