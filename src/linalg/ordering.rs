//! Fill-reducing orderings of the tangent for the sparse LU (spec §6.6).
//!
//! The LDPM tangent $K_T$ is structurally symmetric (a facet couples the six DOFs of its two nodes in
//! both directions) and nearly symmetric in value, and it is made of dense node blocks: all free
//! DOFs of a node share one column structure. Three column orderings $Q$ are offered
//! ([`LuOrdering`]):
//!
//! - **COLAMD** on the columns of $A$ (faer's default): approximately minimises the fill of the
//!   Cholesky factor of $Q^\top A^\top A Q$, the bound on $L$ and $U$ for any row pivoting. It does not
//!   use the symmetric structure.
//! - **AMD** on the node graph of $A+A^\top$ (faer's `amd`), expanded to DOFs.
//! - **Nested dissection** of the node graph by METIS (`METIS_NodeND`, multilevel vertex separators,
//!   minimum-degree ordering of the small leaf parts), expanded to DOFs. For a 3D lattice of $N$
//!   nodes nested dissection gives $O(N^{4/3})$ fill and $O(N^2)$ flops, against the larger constants
//!   of local orderings.
//!
//! Node graph (supervariables): two consecutive DOFs $j-1, j$ belong to one block when their columns
//! of $S=A+A^\top$, each with its own diagonal added, have the same row set. The blocks are the
//! vertices of the compressed graph, with an edge wherever $S$ couples them; METIS gets the block
//! sizes as vertex weights. A block permutation $\pi$ expands to the DOF permutation that lists the
//! DOFs of block $\pi_0$, then of $\pi_1$, …, so a node's DOFs stay contiguous and the LU's supernodes
//! align with nodes. A matrix without repeated structure simply has blocks of one DOF.
//!
//! The orderings are computed once per pattern (in `analyze`) and are deterministic: METIS runs with
//! its default options and fixed seed, AMD and the block detection have no randomness, so the same
//! pattern gives the same permutation on every machine and for every thread count.
//!
//! Permutation convention (faer's): `fwd[k]` is the original index placed at position $k$,
//! `inv[fwd[k]] = k`.

use super::LinearSolveError;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::amd;
use faer::sparse::linalg::cholesky::simplicial::prefactorize_symbolic_cholesky;

/// Column ordering of the sparse LU.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LuOrdering {
    /// faer's COLAMD on the columns of $A$ (bound by the Cholesky factor of $A^\top A$).
    #[default]
    Colamd,
    /// Approximate minimum degree of the node graph of $A+A^\top$.
    Amd,
    /// METIS nested dissection of the node graph of $A+A^\top$.
    NestedDissection,
}

/// The compressed (node) graph of a square CSC pattern: block `b` holds DOFs
/// `block_ptr[b]..block_ptr[b+1]`; `xadj`/`adjncy` is its adjacency without self loops, rows sorted.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NodeGraph {
    pub block_ptr: Vec<usize>,
    pub xadj: Vec<usize>,
    pub adjncy: Vec<usize>,
}

impl NodeGraph {
    pub fn n_blocks(&self) -> usize {
        self.block_ptr.len() - 1
    }
}

/// Sorted, deduplicated CSC pattern of $S=A+A^\top$ with the full diagonal.
pub fn symmetrized(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let mut count = vec![1usize; n]; // the diagonal
    for j in 0..n {
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            if i != j {
                count[j] += 1;
                count[i] += 1;
            }
        }
    }
    let mut ptr = vec![0usize; n + 1];
    for j in 0..n {
        ptr[j + 1] = ptr[j] + count[j];
    }
    let mut fill = ptr[..n].to_vec();
    let mut idx = vec![0usize; ptr[n]];
    for j in 0..n {
        idx[fill[j]] = j;
        fill[j] += 1;
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            if i != j {
                idx[fill[j]] = i;
                fill[j] += 1;
                idx[fill[i]] = j;
                fill[i] += 1;
            }
        }
    }
    // sort and deduplicate each column in place, then compact
    let mut out_ptr = vec![0usize; n + 1];
    let mut w = 0usize;
    for j in 0..n {
        let (a, b) = (ptr[j], ptr[j + 1]);
        idx[a..b].sort_unstable();
        let mut last = usize::MAX;
        for k in a..b {
            let i = idx[k];
            if i != last {
                idx[w] = i;
                w += 1;
                last = i;
            }
        }
        out_ptr[j + 1] = w;
    }
    idx.truncate(w);
    (out_ptr, idx)
}

/// Node graph of a square CSC pattern (see the module docs for the block rule).
pub fn node_graph(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> NodeGraph {
    let (sp, si) = symmetrized(n, col_ptr, row_idx);
    let col = |j: usize| &si[sp[j]..sp[j + 1]];
    let mut block_ptr = vec![0usize];
    for j in 1..n {
        // the diagonal is in every column of S, so equal row sets also contain j−1 and j
        if col(j) != col(j - 1) {
            block_ptr.push(j);
        }
    }
    if n > 0 {
        block_ptr.push(n);
    }
    let nb = block_ptr.len() - 1;
    let mut block_of = vec![0usize; n];
    for b in 0..nb {
        block_of[block_ptr[b]..block_ptr[b + 1]].fill(b);
    }
    let mut xadj = vec![0usize; nb + 1];
    let mut adjncy = Vec::new();
    let mut mark = vec![usize::MAX; nb];
    for b in 0..nb {
        mark[b] = b;
        let start = adjncy.len();
        for &i in col(block_ptr[b]) {
            let c = block_of[i];
            if mark[c] != b {
                mark[c] = b;
                adjncy.push(c);
            }
        }
        adjncy[start..].sort_unstable();
        xadj[b + 1] = adjncy.len();
    }
    NodeGraph {
        block_ptr,
        xadj,
        adjncy,
    }
}

/// Inverse of a forward permutation; errors if `fwd` is not a permutation of `0..fwd.len()`.
pub fn inverse_permutation(fwd: &[usize]) -> Result<Vec<usize>, LinearSolveError> {
    let n = fwd.len();
    let mut inv = vec![usize::MAX; n];
    for (k, &i) in fwd.iter().enumerate() {
        if i >= n || inv[i] != usize::MAX {
            return Err(LinearSolveError::Backend(format!(
                "ordering is not a permutation: entry {k} = {i}"
            )));
        }
        inv[i] = k;
    }
    Ok(inv)
}

/// Expands a block permutation (forward) to the DOF permutation (forward).
pub fn expand(graph: &NodeGraph, block_fwd: &[usize]) -> Vec<usize> {
    let mut fwd = Vec::with_capacity(*graph.block_ptr.last().unwrap_or(&0));
    for &b in block_fwd {
        fwd.extend(graph.block_ptr[b]..graph.block_ptr[b + 1]);
    }
    fwd
}

/// AMD ordering of the node graph (forward block permutation).
pub fn amd_blocks(graph: &NodeGraph) -> Result<Vec<usize>, LinearSolveError> {
    let nb = graph.n_blocks();
    if nb == 0 {
        return Ok(Vec::new());
    }
    let mut fwd = vec![0usize; nb];
    let mut inv = vec![0usize; nb];
    let a = SymbolicSparseColMatRef::new_checked(nb, nb, &graph.xadj, None, &graph.adjncy);
    let mut mem = MemBuffer::try_new(amd::order_scratch::<usize>(nb, graph.adjncy.len()))
        .map_err(|e| LinearSolveError::Backend(format!("AMD scratch: {e:?}")))?;
    amd::order(
        &mut fwd,
        &mut inv,
        a,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| LinearSolveError::Backend(format!("AMD: {e:?}")))?;
    Ok(fwd)
}

/// METIS nested dissection of the node graph (forward block permutation), block sizes as vertex
/// weights. Deterministic: METIS reseeds its generator at every call (seed 4321 by default), and
/// calls are serialized process-wide because that generator's state is shared by all threads.
pub fn nested_dissection_blocks(graph: &NodeGraph) -> Result<Vec<usize>, LinearSolveError> {
    use metis_sys::idx_t;
    let nb = graph.n_blocks();
    if nb == 0 {
        return Ok(Vec::new());
    }
    let too_big = || LinearSolveError::Backend("graph too large for METIS 32-bit indices".into());
    let to_idx = |x: usize| idx_t::try_from(x).map_err(|_| too_big());
    let mut nvtxs = to_idx(nb)?;
    let mut xadj = graph
        .xadj
        .iter()
        .map(|&x| to_idx(x))
        .collect::<Result<Vec<_>, _>>()?;
    let mut adjncy = graph
        .adjncy
        .iter()
        .map(|&x| to_idx(x))
        .collect::<Result<Vec<_>, _>>()?;
    let mut vwgt = (0..nb)
        .map(|b| to_idx(graph.block_ptr[b + 1] - graph.block_ptr[b]))
        .collect::<Result<Vec<_>, _>>()?;
    let mut options = [0 as idx_t; metis_sys::METIS_NOPTIONS as usize];
    let mut perm = vec![0 as idx_t; nb];
    let mut iperm = vec![0 as idx_t; nb];
    if adjncy.is_empty() {
        // METIS rejects an edgeless graph; any order is optimal there
        return Ok((0..nb).collect());
    }
    // METIS draws its random numbers from one process-wide generator (GKlib's `mt` state, not
    // thread-local) and reseeds it at the start of every call: two calls at once on two threads
    // race on it and may return other orderings than either alone (seen as a different
    // factorization under concurrent tests). One call at a time keeps the ordering a function of
    // the graph only.
    static METIS: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = METIS
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    // SAFETY: every array has the length METIS_NodeND reads (nvtxs+1 for xadj, xadj[nvtxs] for
    // adjncy, nvtxs for vwgt/perm/iperm, METIS_NOPTIONS for options), and all stay alive for the call.
    // The one FFI call of the crate (`#![deny(unsafe_code)]` in lib.rs), audited here.
    #[allow(unsafe_code)]
    let status = unsafe {
        metis_sys::METIS_SetDefaultOptions(options.as_mut_ptr());
        metis_sys::METIS_NodeND(
            &mut nvtxs,
            xadj.as_mut_ptr(),
            adjncy.as_mut_ptr(),
            vwgt.as_mut_ptr(),
            options.as_mut_ptr(),
            perm.as_mut_ptr(),
            iperm.as_mut_ptr(),
        )
    };
    if status != metis_sys::rstatus_et_METIS_OK {
        return Err(LinearSolveError::Backend(format!(
            "METIS_NodeND failed with status {status}"
        )));
    }
    // METIS: row k of the permuted matrix is row perm[k] of the original (faer's forward array)
    Ok(perm.into_iter().map(|p| p as usize).collect())
}

/// Forward DOF permutation of `ordering` for a square CSC pattern (`None` for COLAMD, which faer
/// computes inside its symbolic LU).
pub fn dof_ordering(
    ordering: LuOrdering,
    n: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
) -> Result<Option<Vec<usize>>, LinearSolveError> {
    let block_fwd = match ordering {
        LuOrdering::Colamd => return Ok(None),
        LuOrdering::Amd | LuOrdering::NestedDissection => {
            let g = node_graph(n, col_ptr, row_idx);
            let b = if ordering == LuOrdering::Amd {
                amd_blocks(&g)?
            } else {
                nested_dissection_blocks(&g)?
            };
            expand(&g, &b)
        }
    };
    inverse_permutation(&block_fwd)?;
    Ok(Some(block_fwd))
}

/// Factor size and work of a symmetric-structure LU ($P A P^\top = LU$ with diagonal pivots) from the
/// column counts $c_j$ of the Cholesky factor of $P(A+A^\top)P^\top$ (diagonal included):
/// $\mathrm{nnz}(L+U)=2\sum_j c_j-n$ and flops $=\sum_j (c_j-1)+2(c_j-1)^2$ (one division per
/// sub-diagonal entry, one multiply-add per entry of each rank-one update).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FactorCounts {
    pub nnz_lu: f64,
    pub flops: f64,
}

/// [`FactorCounts`] of the symmetric structure of a square CSC pattern under the forward
/// permutation `fwd`.
pub fn symmetric_counts(
    n: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
    fwd: &[usize],
) -> FactorCounts {
    let (sp, si) = symmetrized(n, col_ptr, row_idx);
    let inv = inverse_permutation(fwd).expect("a permutation");
    // upper triangle of P S Pᵀ: column k = inv[j] holds rows inv[i] ≤ k
    let mut cnt = vec![0usize; n + 1];
    for j in 0..n {
        for &i in &si[sp[j]..sp[j + 1]] {
            let (r, c) = (inv[i], inv[j]);
            if r <= c {
                cnt[c + 1] += 1;
            }
        }
    }
    for k in 0..n {
        cnt[k + 1] += cnt[k];
    }
    let ptr = cnt.clone();
    let mut fill = cnt[..n].to_vec();
    let mut idx = vec![0usize; ptr[n]];
    for j in 0..n {
        for &i in &si[sp[j]..sp[j + 1]] {
            let (r, c) = (inv[i], inv[j]);
            if r <= c {
                idx[fill[c]] = r;
                fill[c] += 1;
            }
        }
    }
    for k in 0..n {
        idx[ptr[k]..ptr[k + 1]].sort_unstable();
    }
    let a = SymbolicSparseColMatRef::new_checked(n, n, &ptr, None, &idx);
    let mut etree = vec![0isize; n];
    let mut counts = vec![0usize; n];
    let mut mem = MemBuffer::new(StackReq::new::<usize>(n).array(4));
    prefactorize_symbolic_cholesky(&mut etree, &mut counts, a, MemStack::new(&mut mem));
    let mut out = FactorCounts {
        nnz_lu: 0.0,
        flops: 0.0,
    };
    for &c in &counts {
        let c = c as f64;
        out.nnz_lu += 2.0 * c - 1.0;
        out.flops += (c - 1.0) + 2.0 * (c - 1.0) * (c - 1.0);
    }
    out
}
