//! Topological sparsity of the reduced tangent and the tet → CSC slot map (spec §6.3, §6.5).
//!
//! With per-tet volumetric strain every facet force depends only on the 24 DOFs of its tet, so the
//! full tangent $K$ has a structurally nonzero 6×6 block $(a,b)$ exactly when nodes $a$ and $b$ share
//! a tet (including $a=b$). The reduced tangent is $K_r=T^TKT$ (see [`DofMap`]):
//! $$K_{r,rs}=\sum_{d,e}T_{dr}\,K_{de}\,T_{es},$$
//! so its pattern is the image of the node-pair blocks through the rows of $T$. Both are built once.
//!
//! Block pairs: the directed node pairs $(a,b)$ that share a tet, numbered by position in a CSR node
//! adjacency (sorted neighbours, self included). For each block pair the map stores, for its 36
//! entries $(c_a,c_b)$, the CSC value slot of $K_r$ that receives $K_{6a+c_a,\,6b+c_b}$:
//! - `direct`: one slot with coefficient 1 (both DOFs free), or [`NO_SLOT`] (a fixed DOF or a tie);
//! - `ties`: for entries whose rows of $T$ are not a single 1 (tied DOFs), a list of
//!   (entry, slot, coefficient $T_{dr}T_{es}$).
//!
//! Each tet stores its 16 block-pair ids, so scattering an element matrix is a table walk: no search,
//! no allocation.

use super::dof_map::DofMap;
use super::pattern::SparsityPattern;
use crate::error::ModelError;

/// Marks an entry that has no direct slot (fixed DOF, or handled by the tie list).
pub const NO_SLOT: u32 = u32::MAX;

/// One tied contribution: entry `local` ($6c_a+c_b$) of a block adds `coef ×` value into `slot`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TieSlot {
    pub local: u8,
    pub slot: u32,
    pub coef: f64,
}

/// Reduced-tangent pattern plus the block/tet slot maps.
#[derive(Clone, Debug)]
pub struct TetAssembly {
    pattern: SparsityPattern,
    n_nodes: usize,
    node_ptr: Vec<u32>,
    node_adj: Vec<u32>,
    tet_blocks: Vec<[u32; 16]>,
    direct: Vec<u32>,
    /// Per block, the first slot of each of its six columns when every column is one contiguous
    /// run of six direct slots (all twelve DOFs free): the common case, scattered as six
    /// six-entry slices. `[NO_SLOT; 6]` for any other block.
    runs: Vec<[u32; 6]>,
    tie_ptr: Vec<u32>,
    ties: Vec<TieSlot>,
}

impl TetAssembly {
    /// Builds the pattern of $T^TKT$ and the slot maps from the tets (node ids) and the DOF map
    /// (whose full DOFs must be $6\times$ `n_nodes`).
    pub fn new(tets: &[[u32; 4]], n_nodes: usize, dofs: &DofMap) -> Result<Self, ModelError> {
        if dofs.n_full() != 6 * n_nodes {
            return Err(ModelError::Dimension {
                what: "DOF map (6 per node)",
                expected: 6 * n_nodes,
                got: dofs.n_full(),
            });
        }
        // Node adjacency (self included), sorted.
        let mut adj: Vec<Vec<u32>> = (0..n_nodes as u32).map(|a| vec![a]).collect();
        for (t, tet) in tets.iter().enumerate() {
            for &a in tet {
                if a as usize >= n_nodes {
                    return Err(ModelError::Pattern(format!(
                        "tet {t}: node {a} out of range"
                    )));
                }
                for &b in tet {
                    if a != b {
                        adj[a as usize].push(b);
                    }
                }
            }
        }
        let mut node_ptr = Vec::with_capacity(n_nodes + 1);
        let mut node_adj = Vec::new();
        node_ptr.push(0u32);
        for list in &mut adj {
            list.sort_unstable();
            list.dedup();
            node_adj.extend_from_slice(list);
            node_ptr.push(node_adj.len() as u32);
        }
        drop(adj);
        let block_id = |a: u32, b: u32| -> u32 {
            let (s, e) = (
                node_ptr[a as usize] as usize,
                node_ptr[a as usize + 1] as usize,
            );
            s as u32
                + node_adj[s..e]
                    .binary_search(&b)
                    .expect("tet nodes are adjacent") as u32
        };
        let tet_blocks: Vec<[u32; 16]> = tets
            .iter()
            .map(|tet| std::array::from_fn(|k| block_id(tet[k / 4], tet[k % 4])))
            .collect();

        // Pattern: image of every block pair through the rows of T.
        let nr = dofs.n_reduced();
        let mut cols: Vec<Vec<u32>> = vec![Vec::new(); nr];
        for a in 0..n_nodes {
            for &b in &node_adj[node_ptr[a] as usize..node_ptr[a + 1] as usize] {
                for ca in 0..6 {
                    for cb in 0..6 {
                        for (r, _) in dofs.row(6 * a + ca) {
                            for (s, _) in dofs.row(6 * b as usize + cb) {
                                cols[s].push(r as u32);
                            }
                        }
                    }
                }
            }
        }
        let pattern = SparsityPattern::from_columns(nr, cols)?;

        // Slot maps.
        let n_blocks = node_adj.len();
        let mut direct = vec![NO_SLOT; 36 * n_blocks];
        let mut tie_ptr = Vec::with_capacity(n_blocks + 1);
        let mut ties = Vec::new();
        tie_ptr.push(0u32);
        for a in 0..n_nodes {
            for k in node_ptr[a] as usize..node_ptr[a + 1] as usize {
                let b = node_adj[k] as usize;
                for ca in 0..6 {
                    for cb in 0..6 {
                        let (d, e) = (6 * a + ca, 6 * b + cb);
                        let local = 6 * ca + cb;
                        match (dofs.direct(d), dofs.direct(e)) {
                            (Some(r), Some(s)) => {
                                direct[36 * k + local] =
                                    pattern.slot(r, s).expect("pattern holds the block") as u32;
                            }
                            _ => {
                                for (r, tr) in dofs.row(d) {
                                    for (s, ts) in dofs.row(e) {
                                        ties.push(TieSlot {
                                            local: local as u8,
                                            slot: pattern.slot(r, s).expect("pattern holds the tie")
                                                as u32,
                                            coef: tr * ts,
                                        });
                                    }
                                }
                            }
                        }
                    }
                }
                tie_ptr.push(ties.len() as u32);
            }
        }
        let runs = (0..n_blocks)
            .map(|k| {
                let d = &direct[36 * k..36 * k + 36];
                let contiguous = (0..6).all(|cb| {
                    d[cb] != NO_SLOT && (1..6).all(|ca| d[6 * ca + cb] == d[cb] + ca as u32)
                });
                if contiguous {
                    std::array::from_fn(|cb| d[cb])
                } else {
                    [NO_SLOT; 6]
                }
            })
            .collect();
        Ok(Self {
            pattern,
            n_nodes,
            node_ptr,
            node_adj,
            tet_blocks,
            direct,
            runs,
            tie_ptr,
            ties,
        })
    }

    /// Pattern of the reduced tangent.
    #[inline]
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }

    /// Number of mesh nodes.
    pub fn n_nodes(&self) -> usize {
        self.n_nodes
    }

    /// Number of directed node-pair blocks (mesh node adjacency, self included).
    pub fn n_blocks(&self) -> usize {
        self.node_adj.len()
    }

    /// Sorted neighbours of node `a` (self included).
    pub fn node_neighbours(&self, a: usize) -> &[u32] {
        &self.node_adj[self.node_ptr[a] as usize..self.node_ptr[a + 1] as usize]
    }

    /// Block-pair id of (local node `la`, local node `lb`) of tet `t`.
    #[inline]
    pub fn tet_block(&self, t: usize, la: usize, lb: usize) -> usize {
        self.tet_blocks[t][4 * la + lb] as usize
    }

    /// Adds the 6×6 block `blk` (rows: DOFs of the block's first node, columns: of its second)
    /// into the reduced values through $T$.
    #[inline]
    pub fn scatter_block(&self, block: usize, blk: &[[f64; 6]; 6], values: &mut [f64]) {
        let slots: &[u32; 36] = self.direct[36 * block..36 * block + 36]
            .try_into()
            .expect("36 slots");
        for (ca, row) in blk.iter().enumerate() {
            for (cb, &v) in row.iter().enumerate() {
                let s = slots[6 * ca + cb];
                if s != NO_SLOT {
                    values[s as usize] += v;
                }
            }
        }
        for tie in &self.ties[self.tie_ptr[block] as usize..self.tie_ptr[block + 1] as usize] {
            let (ca, cb) = (tie.local as usize / 6, tie.local as usize % 6);
            values[tie.slot as usize] += tie.coef * blk[ca][cb];
        }
    }

    /// Adds the 24×24 element matrix `ke` of tet `t` (local DOF order of `Model::tet_dofs`, row =
    /// force DOF, column = displacement DOF) into the reduced values.
    ///
    /// A block whose columns are contiguous runs (see `runs`) is added column by column as six
    /// six-entry slices; every slot still receives the same single addition as through
    /// [`Self::scatter_block`], so the values are bit-identical.
    pub fn scatter_tet(&self, t: usize, ke: &[[f64; 24]; 24], values: &mut [f64]) {
        for la in 0..4 {
            for lb in 0..4 {
                let block = self.tet_block(t, la, lb);
                let run = &self.runs[block];
                if run[0] == NO_SLOT {
                    let blk: [[f64; 6]; 6] = std::array::from_fn(|ca| {
                        std::array::from_fn(|cb| ke[6 * la + ca][6 * lb + cb])
                    });
                    self.scatter_block(block, &blk, values);
                    continue;
                }
                for (cb, &s) in run.iter().enumerate() {
                    let s = s as usize;
                    let col = &mut values[s..s + 6];
                    for (ca, v) in col.iter_mut().enumerate() {
                        *v += ke[6 * la + ca][6 * lb + cb];
                    }
                }
                // A block with all twelve DOFs free has no tied entries.
                debug_assert_eq!(self.tie_ptr[block], self.tie_ptr[block + 1]);
            }
        }
    }
}
