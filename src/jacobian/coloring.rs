//! Column coloring for compressed Jacobian evaluation (spec §6.4; Gebremedhin, Manne & Pothen 2005).
//!
//! Columns $j,k$ are *structurally orthogonal* if no row has nonzeros in both; a group of mutually
//! orthogonal columns is obtained from one seed $\sum_{j\in c}e_j$. A partition into such groups is a
//! distance-1 coloring of the column intersection graph $G_c$ (edge $j$–$k$ iff the columns share a
//! row). Any valid coloring needs at least $\max_i \mathrm{nnz}(\text{row } i)$ colors (the columns of
//! one row are pairwise adjacent).
//!
//! Greedy sequential coloring visits the columns in an order and gives each the smallest color not
//! used by its colored neighbours (at most $\Delta(G_c)+1$ colors). Orders: natural; largest-first
//! (Welsh–Powell, the talk's choice); smallest-last (Matula–Beck degeneracy order); incidence-degree
//! (next: most already-ordered neighbours); DSATUR (dynamic: largest number of distinct neighbour
//! colors). A recoloring pass (Culberson's iterated greedy) re-runs greedy with the vertices grouped
//! by their current color class; it never increases the number of colors.
//!
//! LDPM tangents have 6×6 node blocks, so the columns of one node's free DOFs have identical
//! patterns (*indistinguishable* columns). Two schemes work on the quotient graph of those groups
//! (a node graph at distance 2, spec §6.4), which is ~36× smaller:
//! - [`Scheme::Blocks`]: color the groups, DOF $k$ of a group with color $c$ gets color $s\,c+k$
//!   ($s$ = largest group size) — the spec's "node colors ×6";
//! - [`Scheme::Multi`]: greedy multicoloring, each group takes the $|g|$ smallest colors free among
//!   its neighbours' (never worse than `Blocks` for the same order, often better on irregular
//!   lattices because the DOF colors of different nodes may interleave).

use super::ordering::order_vertices;
use super::tabu::tabu_reduce;
use crate::assembly::SparsityPattern;

/// Vertex orders for greedy coloring.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Order {
    Natural,
    LargestFirst,
    SmallestLast,
    IncidenceDegree,
    Dsatur,
}

impl Order {
    pub const ALL: [Order; 5] = [
        Order::Natural,
        Order::LargestFirst,
        Order::SmallestLast,
        Order::IncidenceDegree,
        Order::Dsatur,
    ];

    /// Name used on the command line and in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Order::Natural => "natural",
            Order::LargestFirst => "largest_first",
            Order::SmallestLast => "smallest_last",
            Order::IncidenceDegree => "incidence_degree",
            Order::Dsatur => "dsatur",
        }
    }

    /// Parses [`Order::name`].
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|o| o.name() == s)
    }
}

/// Granularity of the graph that is colored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Scheme {
    /// The column intersection graph itself.
    Columns,
    /// Groups of indistinguishable columns, colored once, DOF colors $s\,c+k$.
    Blocks,
    /// Groups of indistinguishable columns, greedy multicoloring.
    Multi,
}

impl Scheme {
    pub const ALL: [Scheme; 3] = [Scheme::Columns, Scheme::Blocks, Scheme::Multi];
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Columns => "columns",
            Scheme::Blocks => "blocks",
            Scheme::Multi => "multi",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|o| o.name() == s)
    }
}

/// How to color: graph granularity, vertex order, recoloring passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ColoringOptions {
    pub scheme: Scheme,
    pub order: Order,
    /// Iterated-greedy recoloring passes after the first greedy coloring (0: none).
    pub recolor_passes: usize,
    /// Tabu-search iterations spent removing colors afterwards (0: none; `Columns` and `Blocks`
    /// schemes only — see [`super::tabu`]).
    pub tabu_iterations: usize,
}

impl Default for ColoringOptions {
    /// The talk's choice: largest-first greedy on the column intersection graph.
    fn default() -> Self {
        Self {
            scheme: Scheme::Columns,
            order: Order::LargestFirst,
            recolor_passes: 0,
            tabu_iterations: 0,
        }
    }
}

impl ColoringOptions {
    /// The best combination measured on generated LDPM meshes (1k–11k nodes): DSATUR on the node
    /// groups, then 200 000 tabu iterations — it reached the lower bound (largest row count) on
    /// every mesh tried, where largest-first greedy leaves a gap of about 40 %.
    pub fn best() -> Self {
        Self {
            scheme: Scheme::Blocks,
            order: Order::Dsatur,
            recolor_passes: 0,
            tabu_iterations: 200_000,
        }
    }
}

/// A column coloring: `colors[j]` in `0..n_colors`, every color used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Coloring {
    pub colors: Vec<u32>,
    pub n_colors: usize,
}

impl Coloring {
    /// Columns of each color, CSR: `(ptr, cols)` with `cols[ptr[c]..ptr[c+1]]` of color `c`.
    pub fn groups(&self) -> (Vec<usize>, Vec<u32>) {
        let mut ptr = vec![0usize; self.n_colors + 1];
        for &c in &self.colors {
            ptr[c as usize + 1] += 1;
        }
        for c in 0..self.n_colors {
            ptr[c + 1] += ptr[c];
        }
        let mut next = ptr.clone();
        let mut cols = vec![0u32; self.colors.len()];
        for (j, &c) in self.colors.iter().enumerate() {
            cols[next[c as usize]] = j as u32;
            next[c as usize] += 1;
        }
        (ptr, cols)
    }

    /// Renumbers colors to `0..k` in order of first use, dropping unused ones.
    fn compacted(colors: Vec<u32>) -> Self {
        let max = colors.iter().copied().max().map_or(0, |m| m as usize + 1);
        let mut map = vec![u32::MAX; max];
        let mut k = 0u32;
        let mut sorted: Vec<u32> = colors.clone();
        sorted.sort_unstable();
        sorted.dedup();
        for c in sorted {
            map[c as usize] = k;
            k += 1;
        }
        Self {
            colors: colors.into_iter().map(|c| map[c as usize]).collect(),
            n_colors: k as usize,
        }
    }
}

/// An undirected graph in CSR form without self loops.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Graph {
    pub ptr: Vec<usize>,
    pub adj: Vec<u32>,
}

impl Graph {
    pub fn n(&self) -> usize {
        self.ptr.len() - 1
    }
    #[inline]
    pub fn neighbours(&self, v: usize) -> &[u32] {
        &self.adj[self.ptr[v]..self.ptr[v + 1]]
    }
    #[inline]
    pub fn degree(&self, v: usize) -> usize {
        self.ptr[v + 1] - self.ptr[v]
    }
    pub fn max_degree(&self) -> usize {
        (0..self.n()).map(|v| self.degree(v)).max().unwrap_or(0)
    }
}

/// Column intersection graph of a pattern (columns sharing a row are adjacent).
pub fn column_intersection_graph(p: &SparsityPattern) -> Graph {
    let (row_ptr, row_cols) = p.rows();
    let n = p.n();
    let mut mark = vec![u32::MAX; n];
    let mut ptr = Vec::with_capacity(n + 1);
    let mut adj = Vec::new();
    ptr.push(0);
    for j in 0..n {
        mark[j] = j as u32;
        let start = adj.len();
        for &r in p.col(j) {
            for &k in &row_cols[row_ptr[r]..row_ptr[r + 1]] {
                if mark[k as usize] != j as u32 {
                    mark[k as usize] = j as u32;
                    adj.push(k);
                }
            }
        }
        adj[start..].sort_unstable();
        ptr.push(adj.len());
    }
    Graph { ptr, adj }
}

/// Groups of indistinguishable columns (identical row sets), in order of their first column:
/// `(group_of_column, members)`.
pub fn indistinguishable_groups(p: &SparsityPattern) -> (Vec<u32>, Vec<Vec<u32>>) {
    use std::collections::HashMap;
    let mut index: HashMap<&[usize], u32> = HashMap::new();
    let mut group = vec![0u32; p.n()];
    let mut members: Vec<Vec<u32>> = Vec::new();
    for (j, g) in group.iter_mut().enumerate() {
        let id = *index.entry(p.col(j)).or_insert_with(|| {
            members.push(Vec::new());
            (members.len() - 1) as u32
        });
        members[id as usize].push(j as u32);
        *g = id;
    }
    (group, members)
}

/// Quotient of the column intersection graph over column groups.
fn quotient_graph(p: &SparsityPattern, group: &[u32], members: &[Vec<u32>]) -> Graph {
    let (row_ptr, row_cols) = p.rows();
    let ng = members.len();
    let mut mark = vec![u32::MAX; ng];
    let mut ptr = Vec::with_capacity(ng + 1);
    let mut adj = Vec::new();
    ptr.push(0);
    for (g, m) in members.iter().enumerate() {
        mark[g] = g as u32;
        let start = adj.len();
        for &r in p.col(m[0] as usize) {
            for &k in &row_cols[row_ptr[r]..row_ptr[r + 1]] {
                let h = group[k as usize];
                if mark[h as usize] != g as u32 {
                    mark[h as usize] = g as u32;
                    adj.push(h);
                }
            }
        }
        adj[start..].sort_unstable();
        ptr.push(adj.len());
    }
    Graph { ptr, adj }
}

/// Greedy (multi)coloring in the given order: vertex `v` takes the `weights[v]` smallest colors not
/// used by its colored neighbours. Returns the list of colors of each vertex.
fn greedy_multi(g: &Graph, weights: &[u32], order: &[u32]) -> Vec<Vec<u32>> {
    let n = g.n();
    let mut colors: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut stamp: Vec<u32> = Vec::new();
    for (step, &v) in order.iter().enumerate() {
        let v = v as usize;
        let s = step as u32;
        for &u in g.neighbours(v) {
            for &c in &colors[u as usize] {
                let c = c as usize;
                if c >= stamp.len() {
                    stamp.resize(c + 1, u32::MAX);
                }
                stamp[c] = s;
            }
        }
        let mut c = 0usize;
        let need = weights[v] as usize;
        let mut mine = Vec::with_capacity(need);
        while mine.len() < need {
            if c >= stamp.len() || stamp[c] != s {
                mine.push(c as u32);
            }
            c += 1;
        }
        colors[v] = mine;
    }
    colors
}

/// Iterated greedy (Culberson): recolor with vertices grouped by color class; the number of colors
/// never increases. Class orders cycle through: reverse, largest class first, smallest first.
fn recolor(g: &Graph, weights: &[u32], colors: Vec<Vec<u32>>, passes: usize) -> Vec<Vec<u32>> {
    let n_colors = |c: &[Vec<u32>]| {
        c.iter()
            .flatten()
            .copied()
            .max()
            .map_or(0, |m| m as usize + 1)
    };
    let mut best = colors;
    let mut cur = best.clone();
    for p in 0..passes {
        // Key of a vertex: its smallest color; vertices of one class stay together.
        let k = n_colors(&cur);
        let mut size = vec![0usize; k];
        for c in &cur {
            size[c[0] as usize] += 1;
        }
        let mut class_order: Vec<usize> = (0..k).collect();
        match p % 3 {
            0 => class_order.reverse(),
            1 => class_order.sort_by_key(|&c| std::cmp::Reverse(size[c])),
            _ => class_order.sort_by_key(|&c| size[c]),
        }
        let mut rank = vec![0usize; k];
        for (r, &c) in class_order.iter().enumerate() {
            rank[c] = r;
        }
        let mut order: Vec<u32> = (0..g.n() as u32).collect();
        order.sort_by_key(|&v| rank[cur[v as usize][0] as usize]);
        cur = greedy_multi(g, weights, &order);
        if n_colors(&cur) <= n_colors(&best) {
            best = cur.clone();
        }
    }
    best
}

/// Colors the columns of a pattern so that every color class is structurally orthogonal.
pub fn color_columns(p: &SparsityPattern, opts: &ColoringOptions) -> Coloring {
    if p.n() == 0 {
        return Coloring {
            colors: Vec::new(),
            n_colors: 0,
        };
    }
    match opts.scheme {
        Scheme::Columns => {
            let g = column_intersection_graph(p);
            let w = vec![1u32; g.n()];
            let order = order_vertices(&g, &w, opts.order);
            let c = recolor(&g, &w, greedy_multi(&g, &w, &order), opts.recolor_passes);
            let c: Vec<u32> = c.into_iter().map(|c| c[0]).collect();
            let c = if opts.tabu_iterations > 0 {
                tabu_reduce(&g, c, opts.tabu_iterations, 1)
            } else {
                c
            };
            Coloring::compacted(c)
        }
        Scheme::Blocks | Scheme::Multi => {
            let (group, members) = indistinguishable_groups(p);
            let g = quotient_graph(p, &group, &members);
            let colors: Vec<Vec<u32>> = if opts.scheme == Scheme::Blocks {
                let w = vec![1u32; g.n()];
                let order = order_vertices(&g, &w, opts.order);
                let c = recolor(&g, &w, greedy_multi(&g, &w, &order), opts.recolor_passes);
                let c: Vec<u32> = c.into_iter().map(|c| c[0]).collect();
                let c = if opts.tabu_iterations > 0 {
                    tabu_reduce(&g, c, opts.tabu_iterations, 1)
                } else {
                    c
                };
                let s = members.iter().map(Vec::len).max().unwrap_or(1) as u32;
                c.into_iter()
                    .map(|c| (0..s).map(|k| s * c + k).collect())
                    .collect()
            } else {
                let w: Vec<u32> = members.iter().map(|m| m.len() as u32).collect();
                let order = order_vertices(&g, &w, opts.order);
                recolor(&g, &w, greedy_multi(&g, &w, &order), opts.recolor_passes)
            };
            let mut col = vec![0u32; p.n()];
            for (gi, m) in members.iter().enumerate() {
                for (k, &j) in m.iter().enumerate() {
                    col[j as usize] = colors[gi][k];
                }
            }
            Coloring::compacted(col)
        }
    }
}

/// Independent check: in every row, the colors of its nonzero columns are pairwise distinct.
/// Returns the first violating `(row, col_a, col_b)`.
pub fn check_structurally_orthogonal(
    p: &SparsityPattern,
    c: &Coloring,
) -> Result<(), (usize, usize, usize)> {
    let (row_ptr, row_cols) = p.rows();
    let mut owner = vec![u32::MAX; c.n_colors];
    let mut stamp = vec![usize::MAX; c.n_colors];
    for r in 0..p.n() {
        for &j in &row_cols[row_ptr[r]..row_ptr[r + 1]] {
            let col = c.colors[j as usize] as usize;
            if stamp[col] == r {
                return Err((r, owner[col] as usize, j as usize));
            }
            stamp[col] = r;
            owner[col] = j;
        }
    }
    Ok(())
}
