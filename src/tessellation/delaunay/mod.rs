//! Delaunay tetrahedralization in pure Rust (spec §1.5): Bowyer–Watson insertion on exact predicates.
//!
//! Algorithm.
//! - Points are inserted in a biased randomized order sorted along a Hilbert curve ([`hilbert`]).
//! - The convex hull is closed by *ghost* tets $(a, b, c, \infty)$, one per hull triangle, so no
//!   bounding super-tet is needed and the result tiles exactly the convex hull of the input.
//! - A new point $p$ is located by a visibility walk from the last created tet (exact `orient`).
//! - The cavity (all tets whose circumsphere contains $p$) is grown by depth-first search over the
//!   adjacency arrays; a finite tet conflicts if [`predicates::in_sphere`] holds (exact insphere with
//!   the symbolic perturbation that makes every five points non-cospherical); a ghost tet
//!   $(a,b,c,\infty)$ conflicts if $p$ lies strictly beyond the hull face $abc$, or on its plane and in
//!   conflict with the finite tet behind that face (the two answers then agree by construction).
//! - The cavity is re-triangulated as the star of $p$ over its boundary faces; the new tets are glued
//!   together through a small open-addressing table keyed by their shared edges and back to the
//!   outside through the stored face indices. Freed slots are reused; nothing is allocated per point
//!   once the buffers have grown.
//!
//! Every finite tet is positively oriented ($\mathrm{orient}>0$, see [`predicates`]). Because the
//! perturbation removes all cospherical ties, exactly coplanar or cospherical input (grids, boundary
//! nodes on box faces) yields no flat tet; tets of relative volume below
//! [`DelaunayOptions::sliver_ratio`] are still counted and listed as slivers.
//!
//! Limitations: the result is the Delaunay tetrahedralization of the convex hull. Non-convex domains
//! need a constrained method; the notched beam is handled by facet removal instead (spec §1.5).

pub mod hilbert;
pub mod predicates;

use crate::error::MeshError;
use predicates::{in_sphere, orient};

/// The ghost vertex (the point at infinity).
const GHOST: u32 = u32::MAX;
/// Marker of a freed tet slot.
const DEAD: u32 = u32::MAX - 1;
/// No neighbour (never present in a finished triangulation).
const NONE: u32 = u32::MAX;

/// Options of [`tetrahedralize`].
#[derive(Clone, Copy, Debug)]
pub struct DelaunayOptions {
    /// Seed of the insertion order (the triangulation itself does not depend on it).
    pub seed: u64,
    /// A tet is a sliver if its volume is below `sliver_ratio` × the mean tet volume (spec §1.5).
    pub sliver_ratio: f64,
}

impl Default for DelaunayOptions {
    fn default() -> Self {
        Self {
            seed: 0x5eed,
            sliver_ratio: 1e-10,
        }
    }
}

/// Result of [`tetrahedralize`].
#[derive(Clone, Debug, Default)]
pub struct Delaunay {
    /// Positively oriented tets (indices into the input points), in the canonical order of
    /// [`canonicalize`] applied by [`tetrahedralize`].
    pub tets: Vec<[u32; 4]>,
    /// Number of triangles of the convex hull.
    pub hull_faces: usize,
    /// Indices of the tets whose volume is below `sliver_ratio` × the mean.
    pub slivers: Vec<u32>,
    /// Smallest and mean tet volume.
    pub min_volume: f64,
    pub mean_volume: f64,
}

/// Delaunay tetrahedralization of `points` (at least 4, not all coplanar, pairwise distinct).
pub fn tetrahedralize(points: &[[f64; 3]], opts: &DelaunayOptions) -> Result<Delaunay, MeshError> {
    for (i, p) in points.iter().enumerate() {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(MeshError::BadNode {
                node: i,
                reason: "coordinate is not finite".into(),
            });
        }
    }
    if points.len() < 4 {
        return Err(MeshError::Invalid(format!(
            "Delaunay needs at least 4 points, got {}",
            points.len()
        )));
    }
    let order = hilbert::brio_order(points, opts.seed);
    // Store the points in insertion order: consecutive insertions then touch neighbouring memory.
    let local: Vec<[f64; 3]> = order.iter().map(|&i| points[i as usize]).collect();
    let seq: Vec<u32> = (0..local.len() as u32).collect();
    let mut b = Builder::new(&local, &order);
    b.insert_all(&seq)?;
    let (mut tets, hull_faces, sum, min_volume) = b.finish();
    canonicalize(&mut tets);
    let mean_volume = sum / tets.len().max(1) as f64;
    let limit = opts.sliver_ratio * mean_volume;
    // Slivers are rare: list them (second pass, in the final order) only if the smallest is one.
    let slivers = if min_volume < limit {
        let vol = |t: &[u32; 4]| {
            let p = t.map(|v| &points[v as usize]);
            crate::mesh::signed_volume(p[0], p[1], p[2], p[3])
        };
        (0..tets.len() as u32)
            .filter(|&i| vol(&tets[i as usize]) < limit)
            .collect()
    } else {
        Vec::new()
    };
    Ok(Delaunay {
        tets,
        hull_faces,
        slivers,
        min_volume,
        mean_volume,
    })
}

/// Puts every tet in a canonical form (smallest vertex first, orientation kept by an even
/// permutation) and sorts the list, so the output depends only on the triangulation, not on the
/// insertion history.
pub fn canonicalize(tets: &mut [[u32; 4]]) {
    for t in tets.iter_mut() {
        let k = (0..4).min_by_key(|&k| t[k]).unwrap_or(0);
        // Even permutations bringing slot k to the front.
        *t = match k {
            0 => *t,
            1 => [t[1], t[0], t[3], t[2]],
            2 => [t[2], t[3], t[0], t[1]],
            _ => [t[3], t[2], t[1], t[0]],
        };
        // Among the remaining three, rotate (even) so the smallest comes second.
        let r = [t[1], t[2], t[3]];
        let m = (0..3).min_by_key(|&i| r[i]).unwrap_or(0);
        t[1] = r[m];
        t[2] = r[(m + 1) % 3];
        t[3] = r[(m + 2) % 3];
    }
    // Counting sort by the first vertex (linear), then the short buckets by the rest.
    let nv = tets.iter().map(|t| t[0] as usize + 1).max().unwrap_or(0);
    let mut start = vec![0usize; nv + 1];
    for t in tets.iter() {
        start[t[0] as usize + 1] += 1;
    }
    for v in 0..nv {
        start[v + 1] += start[v];
    }
    let mut sorted = vec![[0u32; 4]; tets.len()];
    let mut fill = start.clone();
    for t in tets.iter() {
        let s = &mut fill[t[0] as usize];
        sorted[*s] = *t;
        *s += 1;
    }
    for v in 0..nv {
        sorted[start[v]..start[v + 1]].sort_unstable();
    }
    tets.copy_from_slice(&sorted);
}

#[derive(Clone, Copy)]
struct Tet {
    v: [u32; 4],
    /// Neighbour across the face opposite `v[k]`.
    n: [u32; 4],
}

/// One boundary face of a cavity: the cavity tet's vertices with `p` already substituted, the
/// slot `k` holding `p`, the outside tet and the index of the shared face in it.
#[derive(Clone, Copy)]
struct Bface {
    verts: [u32; 4],
    k: u8,
    outside: u32,
    outside_face: u8,
}

struct Builder<'a> {
    pts: &'a [[f64; 3]],
    /// Tet records (vertices and neighbours side by side for cache locality).
    tets: Vec<Tet>,
    /// Input index of each local point (points are stored in insertion order).
    orig: &'a [u32],
    /// Per tet: 4·stamp if in the current cavity, +1 if tested and not in conflict, +2 if tested and
    /// in conflict but not yet reached by the cavity search.
    state: Vec<u32>,
    stamp: u32,
    free: Vec<u32>,
    last: u32,
    stack: Vec<u32>,
    cavity: Vec<u32>,
    bfaces: Vec<Bface>,
    edge_keys: Vec<u64>,
    edge_vals: Vec<u64>,
    edge_used: Vec<usize>,
    rng: u32,
}

impl<'a> Builder<'a> {
    fn new(pts: &'a [[f64; 3]], orig: &'a [u32]) -> Self {
        let cap = 7 * pts.len() + 16;
        Self {
            pts,
            tets: Vec::with_capacity(cap),
            orig,
            state: Vec::with_capacity(cap),
            stamp: 0,
            free: Vec::new(),
            last: 0,
            stack: Vec::new(),
            cavity: Vec::new(),
            bfaces: Vec::new(),
            edge_keys: vec![u64::MAX; 256],
            edge_vals: vec![0; 256],
            edge_used: Vec::new(),
            rng: 0x9e37_79b9,
        }
    }

    #[inline]
    fn p(&self, v: u32) -> &[f64; 3] {
        &self.pts[v as usize]
    }

    fn alloc(&mut self, verts: [u32; 4]) -> u32 {
        if let Some(t) = self.free.pop() {
            self.tets[t as usize] = Tet {
                v: verts,
                n: [NONE; 4],
            };
            t
        } else {
            self.tets.push(Tet {
                v: verts,
                n: [NONE; 4],
            });
            self.state.push(0);
            (self.tets.len() - 1) as u32
        }
    }

    fn insert_all(&mut self, order: &[u32]) -> Result<(), MeshError> {
        // Initial tet: the first point, then the first points that are not coincident, collinear,
        // coplanar with it.
        let a = order[0];
        let pa = *self.p(a);
        let ib = (1..order.len()).find(|&i| *self.p(order[i]) != pa);
        let Some(ib) = ib else {
            return Err(MeshError::Invalid("all points coincide".into()));
        };
        let b = order[ib];
        let pb = *self.p(b);
        let ic = (ib + 1..order.len()).find(|&i| {
            let pc = self.p(order[i]);
            // Collinear exactly when all three coordinate projections are collinear.
            !(robust::orient2d(c2(&pa, 0, 1), c2(&pb, 0, 1), c2(pc, 0, 1)) == 0.0
                && robust::orient2d(c2(&pa, 1, 2), c2(&pb, 1, 2), c2(pc, 1, 2)) == 0.0
                && robust::orient2d(c2(&pa, 0, 2), c2(&pb, 0, 2), c2(pc, 0, 2)) == 0.0)
        });
        let Some(ic) = ic else {
            return Err(MeshError::Invalid("all points are collinear".into()));
        };
        let cidx = order[ic];
        let pc = *self.p(cidx);
        let id = (ic + 1..order.len()).find(|&i| orient(&pa, &pb, &pc, self.p(order[i])) != 0.0);
        let Some(id) = id else {
            return Err(MeshError::Invalid("all points are coplanar".into()));
        };
        let d = order[id];
        let mut t0 = [a, b, cidx, d];
        if orient(&pa, &pb, &pc, self.p(d)) < 0.0 {
            t0.swap(0, 1);
        }
        self.start(t0);
        for (i, &v) in order.iter().enumerate() {
            if i == 0 || i == ib || i == ic || i == id {
                continue;
            }
            self.insert(v)?;
        }
        Ok(())
    }

    /// The initial finite tet and its four ghosts.
    fn start(&mut self, t: [u32; 4]) {
        let f = self.alloc(t);
        for k in 0..4 {
            // Ghost opposite vertex k: G at slot k, then an odd transposition (slots k and 3, or 0 and
            // 1 if k = 3) so that (face, p) is positive for p beyond the face.
            let mut g = t;
            g[k] = GHOST;
            if k == 3 {
                g.swap(0, 1);
            } else {
                g.swap(k, 3);
            }
            let gi = self.alloc(g);
            self.tets[f as usize].n[k] = gi;
            self.tets[gi as usize].n[3] = f;
        }
        // Ghost-ghost adjacency: two ghosts share the face (edge, G). Link by matching edges.
        let ghosts: Vec<u32> = (1..5).collect();
        for &g in &ghosts {
            for j in 0..3 {
                if self.tets[g as usize].n[j] != NONE {
                    continue;
                }
                let e = face_edge(&self.tets[g as usize].v, j);
                for &h in &ghosts {
                    if h == g {
                        continue;
                    }
                    for jj in 0..3 {
                        if face_edge(&self.tets[h as usize].v, jj) == e {
                            self.tets[g as usize].n[j] = h;
                            self.tets[h as usize].n[jj] = g;
                        }
                    }
                }
            }
        }
        self.last = f;
    }

    #[inline]
    fn next_rand(&mut self) -> u32 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 17;
        self.rng ^= self.rng << 5;
        self.rng
    }

    /// Walks from `self.last` to a tet in conflict with point `v` (a finite tet containing it or a
    /// ghost whose hull face it sees). Errors if `v` coincides with a vertex.
    fn locate(&mut self, v: u32) -> Result<u32, MeshError> {
        let p = *self.p(v);
        let mut t = self.last;
        let mut steps = 0usize;
        'walk: loop {
            steps += 1;
            if steps > 4 * self.tets.len() + 64 {
                return Err(MeshError::Invalid(
                    "point location did not terminate".into(),
                ));
            }
            let tv = self.tets[t as usize].v;
            let r = (self.next_rand() & 3) as usize;
            for s in 0..4 {
                let k = (r + s) & 3;
                let mut q = [self.p(tv[0]), self.p(tv[1]), self.p(tv[2]), self.p(tv[3])];
                q[k] = &p;
                if orient(q[0], q[1], q[2], q[3]) < 0.0 {
                    let n = self.tets[t as usize].n[k];
                    if self.tets[n as usize].v[3] == GHOST {
                        return Ok(n);
                    }
                    t = n;
                    continue 'walk;
                }
            }
            for &w in &tv {
                if *self.p(w) == p {
                    return Err(MeshError::Invalid(format!(
                        "point {} coincides with point {}",
                        self.orig[v as usize], self.orig[w as usize]
                    )));
                }
            }
            return Ok(t);
        }
    }

    /// Conflict test with caching in `state` (states of earlier insertions are below `4·stamp`).
    #[inline(always)]
    fn conflicts(&mut self, t: u32, p: &[f64; 3]) -> bool {
        let base = 4 * self.stamp;
        let s = self.state[t as usize];
        if s >= base {
            return s != base + 1;
        }
        let tv = self.tets[t as usize].v;
        let c = if tv[3] == GHOST {
            self.ghost_conflicts(t, &tv, p)
        } else {
            in_sphere(
                [self.p(tv[0]), self.p(tv[1]), self.p(tv[2]), self.p(tv[3])],
                p,
            )
        };
        self.state[t as usize] = base + if c { 2 } else { 1 };
        c
    }

    /// Ghost tet (a, b, c, ∞): p beyond the hull face, or on its plane and in conflict with the
    /// finite tet behind the face (whose answer is cached too, so the two always agree).
    #[inline(never)]
    fn ghost_conflicts(&mut self, t: u32, tv: &[u32; 4], p: &[f64; 3]) -> bool {
        let o = orient(self.p(tv[0]), self.p(tv[1]), self.p(tv[2]), p);
        if o != 0.0 {
            return o > 0.0;
        }
        let base = 4 * self.stamp;
        let f = self.tets[t as usize].n[3];
        let s = self.state[f as usize];
        if s >= base {
            return s != base + 1;
        }
        let fv = self.tets[f as usize].v;
        let c = in_sphere(
            [self.p(fv[0]), self.p(fv[1]), self.p(fv[2]), self.p(fv[3])],
            p,
        );
        self.state[f as usize] = base + if c { 2 } else { 1 };
        c
    }

    fn insert(&mut self, v: u32) -> Result<(), MeshError> {
        let p = *self.p(v);
        let t0 = self.locate(v)?;
        self.stamp += 1;
        if self.stamp >= u32::MAX / 4 - 1 {
            self.state.iter_mut().for_each(|s| *s = 0);
            self.stamp = 1;
        }
        let in_cavity = 4 * self.stamp;
        self.state[t0 as usize] = in_cavity;
        self.stack.clear();
        self.cavity.clear();
        self.bfaces.clear();
        self.stack.push(t0);
        self.cavity.push(t0);
        while let Some(t) = self.stack.pop() {
            for k in 0..4 {
                let n = self.tets[t as usize].n[k];
                if self.state[n as usize] == in_cavity {
                    continue;
                }
                if self.conflicts(n, &p) {
                    self.state[n as usize] = in_cavity;
                    self.stack.push(n);
                    self.cavity.push(n);
                } else {
                    let nn = self.tets[n as usize].n;
                    let m = (0..4).find(|&m| nn[m] == t).unwrap_or(0) as u8;
                    let mut verts = self.tets[t as usize].v;
                    verts[k] = v;
                    self.bfaces.push(Bface {
                        verts,
                        k: k as u8,
                        outside: n,
                        outside_face: m,
                    });
                }
            }
        }
        // Free the cavity, create the star of p.
        for i in 0..self.cavity.len() {
            let t = self.cavity[i];
            self.tets[t as usize].v = [DEAD; 4];
            self.free.push(t);
        }
        self.prepare_edges(self.bfaces.len() * 3);
        let mut last_finite = NONE;
        for i in 0..self.bfaces.len() {
            let bf = self.bfaces[i];
            let nt = self.alloc(bf.verts);
            // Fresh state so a reused slot is not taken for a cavity member of this round.
            self.state[nt as usize] = 0;
            self.tets[nt as usize].n[bf.k as usize] = bf.outside;
            self.tets[bf.outside as usize].n[bf.outside_face as usize] = nt;
            if bf.verts[3] != GHOST {
                last_finite = nt;
            }
            for j in 0..4 {
                if j == bf.k as usize {
                    continue;
                }
                let e = face_edge_without(&bf.verts, j, bf.k as usize);
                self.glue(e, nt, j as u8);
            }
        }
        self.clear_edges();
        if last_finite != NONE {
            self.last = last_finite;
        }
        Ok(())
    }

    fn prepare_edges(&mut self, n: usize) {
        let cap = (4 * n).next_power_of_two().max(256);
        if cap > self.edge_keys.len() {
            self.edge_keys = vec![u64::MAX; cap];
            self.edge_vals = vec![0; cap];
        }
        self.edge_used.clear();
    }

    fn clear_edges(&mut self) {
        for &s in &self.edge_used {
            self.edge_keys[s] = u64::MAX;
        }
        self.edge_used.clear();
    }

    /// Registers face j of new tet `t` (which contains p and the edge `e`); links it to the other
    /// new tet with the same edge when that one has been registered.
    #[inline]
    fn glue(&mut self, e: (u32, u32), t: u32, j: u8) {
        let key = (u64::from(e.0) << 32) | u64::from(e.1);
        let mask = self.edge_keys.len() - 1;
        let mut s = (key.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 40) as usize & mask;
        loop {
            let k = self.edge_keys[s];
            if k == u64::MAX {
                self.edge_keys[s] = key;
                self.edge_vals[s] = (u64::from(t) << 8) | u64::from(j);
                self.edge_used.push(s);
                return;
            }
            if k == key {
                let val = self.edge_vals[s];
                let (u, i) = ((val >> 8) as u32, (val & 0xff) as usize);
                self.tets[t as usize].n[j as usize] = u;
                self.tets[u as usize].n[i] = t;
                return;
            }
            s = (s + 1) & mask;
        }
    }

    /// Finite tets (compact) and the number of hull faces.
    /// Finite tets (compact, input indices), the number of hull faces, and the sum and minimum of
    /// the tet volumes (computed here, where the points are in memory order of insertion).
    fn finish(self) -> (Vec<[u32; 4]>, usize, f64, f64) {
        let mut tets = Vec::with_capacity(self.tets.len());
        let mut hull = 0;
        let (mut sum, mut min) = (0.0, f64::INFINITY);
        for t in self.tets.iter().map(|t| &t.v) {
            if t[0] == DEAD {
                continue;
            }
            if t[3] == GHOST {
                hull += 1;
            } else {
                let p = t.map(|v| &self.pts[v as usize]);
                let v = crate::mesh::signed_volume(p[0], p[1], p[2], p[3]);
                sum += v;
                min = f64::min(min, v);
                tets.push(t.map(|v| self.orig[v as usize]));
            }
        }
        (tets, hull, sum, min)
    }
}

#[inline]
fn c2(p: &[f64; 3], i: usize, j: usize) -> robust::Coord<f64> {
    robust::Coord { x: p[i], y: p[j] }
}

/// The (sorted) pair of vertices of the face opposite slot `j` of a ghost tet, without the ghost.
fn face_edge(t: &[u32; 4], j: usize) -> (u32, u32) {
    face_edge_without(t, j, 3)
}

/// The two vertices of tet `t` other than slots `j` and `k`, sorted.
#[inline]
fn face_edge_without(t: &[u32; 4], j: usize, k: usize) -> (u32, u32) {
    let mut e = [0u32; 2];
    let mut n = 0;
    for (s, &v) in t.iter().enumerate() {
        if s != j && s != k {
            e[n] = v;
            n += 1;
        }
    }
    if e[0] < e[1] {
        (e[0], e[1])
    } else {
        (e[1], e[0])
    }
}
