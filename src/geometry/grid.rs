//! Uniform hash grid for neighbour queries during boundary-node and particle placement (spec §1.4).
//!
//! Cells are cubes of side $c$; a query for interactions shorter than $c$ looks at the 27 cells around
//! the query point. Entries are chained through `next` (no per-cell vectors), so inserting and
//! querying allocate nothing once the grid is built.

const EMPTY: u32 = u32::MAX;

/// Points with a radius, bucketed in cubic cells.
pub struct HashGrid {
    lo: [f64; 3],
    inv: f64,
    dims: [usize; 3],
    head: Vec<u32>,
    next: Vec<u32>,
    /// Inserted points.
    pub points: Vec<[f64; 3]>,
    /// Their radii (0 for boundary nodes).
    pub radii: Vec<f64>,
}

impl HashGrid {
    /// A grid covering the box `[lo, hi]` (padded by one cell) with cell side `cell`.
    pub fn new(lo: [f64; 3], hi: [f64; 3], cell: f64) -> Self {
        let lo = lo.map(|v| v - cell);
        let mut dims = [0usize; 3];
        for k in 0..3 {
            dims[k] = (((hi[k] + cell - lo[k]) / cell).ceil() as usize).max(1);
        }
        Self {
            lo,
            inv: 1.0 / cell,
            dims,
            head: vec![EMPTY; dims[0] * dims[1] * dims[2]],
            next: Vec::new(),
            points: Vec::new(),
            radii: Vec::new(),
        }
    }

    #[inline]
    fn cell_of(&self, x: &[f64; 3]) -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            c[k] =
                (((x[k] - self.lo[k]) * self.inv).floor().max(0.0) as usize).min(self.dims[k] - 1);
        }
        c
    }

    /// Adds a point.
    pub fn insert(&mut self, x: [f64; 3], r: f64) {
        let c = self.cell_of(&x);
        let idx = (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0];
        let id = self.points.len() as u32;
        self.points.push(x);
        self.radii.push(r);
        self.next.push(self.head[idx]);
        self.head[idx] = id;
    }

    /// Whether any stored point `(y, r)` in the 27 cells around `x` satisfies `hit(y, r)`.
    #[inline]
    pub fn any_near(&self, x: &[f64; 3], mut hit: impl FnMut(&[f64; 3], f64) -> bool) -> bool {
        let c = self.cell_of(x);
        for k in c[2].saturating_sub(1)..=(c[2] + 1).min(self.dims[2] - 1) {
            for j in c[1].saturating_sub(1)..=(c[1] + 1).min(self.dims[1] - 1) {
                for i in c[0].saturating_sub(1)..=(c[0] + 1).min(self.dims[0] - 1) {
                    let mut e = self.head[(k * self.dims[1] + j) * self.dims[0] + i];
                    while e != EMPTY {
                        if hit(&self.points[e as usize], self.radii[e as usize]) {
                            return true;
                        }
                        e = self.next[e as usize];
                    }
                }
            }
        }
        false
    }
}

#[inline]
pub(crate) fn dist2(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}
