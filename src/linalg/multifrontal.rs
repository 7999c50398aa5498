//! Multifrontal LU on the symmetric structure of $B=QAQ^\top$ with pivoting restricted to each
//! supernode's diagonal block (spec §6.6; PROPOSAL where the spec names only "sparse LU").
//!
//! The tangent is structurally symmetric and nearly symmetric in value, so its LU with diagonal
//! pivots has the structure of the Cholesky factor of $B+B^\top$: $L$ and $U^\top$ share one pattern,
//! and a symmetric fill-reducing ordering $Q$ (nested dissection of the node graph,
//! [`super::ordering`]) bounds the fill. Partial pivoting over whole columns (faer's LU) leaves
//! that structure; here the row interchanges stay inside each supernode's block of fully summed
//! rows, as in Pardiso's supernodal pivoting, so the structure is static.
//!
//! Analysis (once per pattern):
//! 1. $Q$ is composed with a postorder of the elimination tree of $B$ (same fill, subtrees
//!    contiguous).
//! 2. Fundamental supernodes: column $j$ joins $j+1$ when $j+1$ is its only parent, $j$ is the only
//!    child of $j+1$ and $c_j=c_{j+1}+1$ ($c$: Cholesky column counts); then relaxed amalgamation
//!    merges a last child into its parent where few explicit zeros result (see
//!    `relax_supernodes`). Supernode $s$ has the columns
//!    $[b_s,e_s)$ and the rows $R_s$ below them; its front is indexed by $I_s=[b_s,e_s)\cup R_s$,
//!    $m_s=|I_s|$.
//! 3. The assembly map (front slot of every entry of $A$), the positions of each child's $R_c$ in
//!    its parent's $I_p$, the storage of the factors and the peaks of the two update stacks are
//!    computed once; a numeric factorization then allocates nothing.
//!
//! Numeric factorization, supernodes in postorder: the front $F$ ($m_s\times m_s$) receives the
//! entries $a_{ij}$ with $\min(i,j)\in[b_s,e_s)$ and the update matrices of the children
//! (extend-add, children in a fixed order). With $F=\begin{pmatrix}F_{11}&F_{12}\\F_{21}&F_{22}
//! \end{pmatrix}$: $\Pi_sF_{11}=L_{11}U_{11}$ (dense LU, row pivoting inside the block),
//! $U_{12}=L_{11}^{-1}\Pi_sF_{12}$, $L_{21}=F_{21}U_{11}^{-1}$, and the update
//! $F_{22}-L_{21}U_{12}$ goes to the parent. The solve runs $L$ forward and $U$ backward
//! supernode by supernode with faer's dense kernels on the stored panels (one product and one
//! scatter or gather per supernode and direction).
//!
//! Where the front lives: nowhere as one matrix. $\begin{pmatrix}F_{11}\\F_{21}\end{pmatrix}$ is
//! assembled and factorized in place in the factor storage of $L$ ($m_s\times n_s$, with $U_{11}$
//! above the diagonal), $F_{12}$ in that of $U_{12}$ ($n_s\times r_s$), and $F_{22}$ — the update —
//! directly in its slot on the update stack, where the parent reads it; no panel or update is
//! copied after the dense kernels. For that slot to be free while the children's updates are still
//! being read, there are two stacks: a supernode at depth $d$ of the supernodal tree pushes onto
//! stack $d\bmod2$ and reads its children from stack $(d+1)\bmod2$. Each stack stays last-in
//! first-out: in postorder, between a child's push and its parent's pops, every push onto the
//! same stack comes from a deeper node of another child's subtree and is popped by that subtree's
//! own nodes. (Measured before this layout on the default beam: the panel and update copies
//! were about half of the factorization's memory traffic.) Memory: the two stacks' peaks add up
//! to at most about twice the peak of a single update stack, and the $m_s\times m_s$ front buffer
//! of the largest supernode is no longer allocated.
//!
//! Precision ([`FactorScalar`]): the factors are stored in `f64`, or in `f32` for a
//! preconditioner (the matrix and the right-hand sides stay `f64` and are rounded on entry; the
//! pivot signs, hence the determinant sign, are those of the rounded factorization).
//!
//! Determinant: $\det A=\det B=\prod_s\mathrm{sign}(\Pi_s)\prod_j u_{jj}$, so the sign and the
//! number of negative pivots are known after every factorization.
//!
//! Stability: restricted pivoting bounds growth inside a block only; an entry of $R_s$ that would
//! be a better pivot is not used. The caller checks the backward error of a probe solve
//! ([`super::FaerLu`] reports [`super::LinearSolveError::Unstable`]); a pivoting variant is the
//! fallback. A zero pivot is [`super::LinearSolveError::Singular`].
//!
//! Threads: fronts are processed one after another; inside a front the dense LU, products and
//! triangular solves of faer run on `par`. faer 0.24 splits them over output blocks — the LU's
//! recursion and its blocks do not depend on `par`, its matrix products hand out output tiles
//! with the same depth blocking and microkernel on any number of threads — without changing the
//! order of any sum, so the factors are the same for every thread count. The one threaded
//! kernel that does split a sum, the product of a column-major matrix with a single column
//! (parts of the inner dimension summed at the end, from 256×256 entries on), is reached only
//! by a front with a single row below its block (its triangular solves then have one
//! right-hand side); such fronts stay on one thread. Checked bitwise in
//! `tests/linalg_ordering.rs` (1 and 2 threads, three orderings, f64 and f32 factors, and an
//! arrow matrix whose 600-column block has one row below it). The ordering in front of it must
//! be reproducible too: see `nested_dissection_blocks`.
//!
//! The solve (memory-bound: one read of the panels per sweep, small dense kernels) uses the
//! tree instead, on two threads when `par` has more than one. Below the root's chain of single
//! children the first supernode with several children (nested dissection's top separator) has
//! subtrees that are contiguous in the postorder; they are split into two groups $A$ (supernodes
//! `0..a`) and $B$ (`a..b`) of the most even panel sizes, and `b..` is the chain $T$ above them.
//! A column of $A$ has its rows in $A\cup T$, one of $B$ in $B\cup T$. Forward, $A$ and $B$ are
//! swept at once: $A$ subtracts its updates of $T$'s rows in place, $B$ writes its own into a log
//! (the rows are known at analysis), replayed after both in $B$'s order; then $T$. Every entry of
//! $w$ thus receives the same subtractions in the same order as in the one-thread sweep (all of
//! $A$'s before all of $B$'s, as in the postorder), so the result is the same bit for bit.
//! Backward, $T$ first, then $A$ and $B$ at once: they read $T$ and write only their own columns.
//! The split is used where the smaller group has at least a quarter of the panels and the
//! panels are large enough to pay for the join (`SPLIT_MIN_ENTRIES`).

use super::LinearSolveError;
use super::ordering::inverse_permutation;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::factor::{lu_in_place, lu_in_place_scratch};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_unit_lower_triangular_in_place,
    solve_upper_triangular_in_place,
};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::cholesky::simplicial::prefactorize_symbolic_cholesky;
use faer::sparse::linalg::qr;
use faer::{Accum, MatMut, MatRef, Par};

/// Precision of the stored factors: `f64`, or `f32` for a preconditioner (half the memory
/// traffic of a solve and twice the dense-kernel rate of a factorization, at single-precision
/// accuracy). The input matrix and the right-hand sides stay `f64`; they are rounded on entry.
pub trait FactorScalar:
    faer::traits::RealField
    + Copy
    + Default
    + std::ops::AddAssign
    + std::ops::SubAssign
    + std::ops::Div<Output = Self>
    + std::ops::Mul<Output = Self>
    + Send
    + Sync
    + 'static
{
    /// Machine epsilon of the type.
    const EPS: f64;
    fn of(x: f64) -> Self;
    fn f64(self) -> f64;
}

impl FactorScalar for f64 {
    const EPS: f64 = f64::EPSILON;
    fn of(x: f64) -> Self {
        x
    }
    fn f64(self) -> f64 {
        self
    }
}

impl FactorScalar for f32 {
    const EPS: f64 = f32::EPSILON as f64;
    fn of(x: f64) -> Self {
        x as f32
    }
    fn f64(self) -> f64 {
        self as f64
    }
}

/// Analysed structure and factors (stored in `T`).
pub struct Multifrontal<T: FactorScalar = f64> {
    n: usize,
    /// DOF ordering after the postorder: position k of B holds DOF fwd[k].
    pub(crate) fwd: Vec<usize>,
    /// Supernode s has the columns sup_ptr[s]..sup_ptr[s+1] of B.
    sup_ptr: Vec<usize>,
    /// Rows below the block: pattern[pat_ptr[s]..pat_ptr[s+1]] (sorted, indices of B).
    pat_ptr: Vec<usize>,
    pattern: Vec<usize>,
    /// Children of supernode s, last one first (the order their updates leave the stack):
    /// child[child_ptr[s]..child_ptr[s+1]]; whether s has a parent (pushes an update).
    child_ptr: Vec<usize>,
    child: Vec<usize>,
    has_parent: Vec<bool>,
    /// Positions of R_s in the parent's index list I_p (same layout as `pattern`), increasing;
    /// `split[s]`: how many of them fall in the parent's block columns (the rest in its R_p).
    rel: Vec<usize>,
    split: Vec<usize>,
    /// Which update stack supernode s pushes onto: its depth in the supernodal tree mod 2.
    parity: Vec<u8>,
    /// Assembly: entries asm[asm_ptr[s]..asm_ptr[s+1]] = (slot in the L and U12 panels of s,
    /// read as one slab from l_off[s], slot in A's values). An entry of A never falls in F22.
    asm_ptr: Vec<usize>,
    asm: Vec<(usize, usize)>,
    /// Factor storage: L panel (m_s × n_s, with U11 above the unit diagonal) at l_off[s], U12
    /// (n_s × r_s) at u_off[s].
    l_off: Vec<usize>,
    u_off: Vec<usize>,
    lu: Vec<T>,
    /// Local row permutation of every block (forward, within the block) and its inverse scratch.
    piv: Vec<usize>,
    piv_inv: Vec<usize>,
    /// Scratch of one front's index range (the solve), and a second one for the second sweep of
    /// a split solve.
    front: Vec<T>,
    front_b: Vec<T>,
    /// The two-subtree split of the solve (module docs, *Threads*), where it pays.
    split_solve: Option<SolveSplit>,
    /// The logged updates of the split's second subtree to the rows above it.
    far_log: Vec<T>,
    /// The two update stacks (module docs).
    stacks: [Vec<T>; 2],
    work: Vec<T>,
    mem: MemBuffer,
    /// Flops of one numeric factorization (from the supernode sizes).
    pub(crate) flops: f64,
    /// nnz(L+U), diagonal once.
    pub(crate) nnz_lu: usize,
}

impl<T: FactorScalar> std::fmt::Debug for Multifrontal<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Multifrontal")
            .field("n", &self.n)
            .field("supernodes", &(self.sup_ptr.len() - 1))
            .field("nnz_lu", &self.nnz_lu)
            .field("flops", &self.flops)
            .finish()
    }
}

/// Dense-kernel threads only where the front is large enough to pay for them, and never for a
/// front with one row below its block: its two triangular solves would reach faer's
/// matrix–vector product, which on threads splits the inner dimension and sums the parts
/// (module docs, *Threads*).
fn front_par(par: Par, ns: usize, m: usize) -> Par {
    if ns * m * m >= 64 * 64 * 64 && m != ns + 1 {
        par
    } else {
        Par::Seq
    }
}

impl<T: FactorScalar> Multifrontal<T> {
    /// Structure for the square CSC pattern under the DOF ordering `order` (forward).
    pub fn analyze(
        n: usize,
        col_ptr: &[usize],
        row_idx: &[usize],
        order: &[usize],
    ) -> Result<Self, LinearSolveError> {
        let backend = |e: &dyn std::fmt::Debug| LinearSolveError::Backend(format!("{e:?}"));
        let (sp, si) = super::ordering::symmetrized(n, col_ptr, row_idx);
        // 1. elimination tree of B = Q S Qᵀ and a postorder of it
        let upper = |fwd: &[usize]| -> Result<(Vec<usize>, Vec<usize>), LinearSolveError> {
            let inv = inverse_permutation(fwd)?;
            let mut ptr = vec![0usize; n + 1];
            for j in 0..n {
                for &i in &si[sp[j]..sp[j + 1]] {
                    if inv[i] <= inv[j] {
                        ptr[inv[j] + 1] += 1;
                    }
                }
            }
            for k in 0..n {
                ptr[k + 1] += ptr[k];
            }
            let mut next = ptr[..n].to_vec();
            let mut idx = vec![0usize; ptr[n]];
            for j in 0..n {
                for &i in &si[sp[j]..sp[j + 1]] {
                    if inv[i] <= inv[j] {
                        idx[next[inv[j]]] = inv[i];
                        next[inv[j]] += 1;
                    }
                }
            }
            for k in 0..n {
                idx[ptr[k]..ptr[k + 1]].sort_unstable();
            }
            Ok((ptr, idx))
        };
        let mut mem = MemBuffer::try_new(StackReq::any_of(&[
            StackReq::new::<usize>(n).array(4),
            qr::postorder_scratch::<usize>(n),
        ]))
        .map_err(|e| backend(&e))?;
        let (ptr, idx) = upper(order)?;
        let mut etree = vec![0isize; n];
        let mut counts = vec![0usize; n];
        let mut post = vec![0usize; n];
        {
            let a = SymbolicSparseColMatRef::new_checked(n, n, &ptr, None, &idx);
            let et =
                prefactorize_symbolic_cholesky(&mut etree, &mut counts, a, MemStack::new(&mut mem));
            qr::postorder(&mut post, et, MemStack::new(&mut mem));
        }
        let fwd: Vec<usize> = post.iter().map(|&k| order[k]).collect();
        let (ptr, idx) = upper(&fwd)?;
        {
            let a = SymbolicSparseColMatRef::new_checked(n, n, &ptr, None, &idx);
            prefactorize_symbolic_cholesky(&mut etree, &mut counts, a, MemStack::new(&mut mem));
        }
        let parent = |j: usize| (etree[j] >= 0).then(|| etree[j] as usize);
        let mut n_child_col = vec![0usize; n];
        for j in 0..n {
            if let Some(p) = parent(j) {
                n_child_col[p] += 1;
            }
        }
        // 2. fundamental supernodes
        let mut sup_ptr = vec![0usize];
        for j in 0..n.saturating_sub(1) {
            let same = parent(j) == Some(j + 1)
                && n_child_col[j + 1] == 1
                && counts[j] == counts[j + 1] + 1;
            if !same {
                sup_ptr.push(j + 1);
            }
        }
        if n > 0 {
            sup_ptr.push(n);
        }
        let sup_ptr = relax_supernodes(&sup_ptr, &counts, &etree);
        let ns = sup_ptr.len() - 1;
        let mut sup_of = vec![0usize; n];
        for s in 0..ns {
            sup_of[sup_ptr[s]..sup_ptr[s + 1]].fill(s);
        }
        let sup_parent = |s: usize| parent(sup_ptr[s + 1] - 1).map(|p| sup_of[p]);
        // full pattern of B by column (lower part: rows > column)
        let inv = inverse_permutation(&fwd)?;
        let mut lower: Vec<Vec<usize>> = vec![Vec::new(); n];
        for j in 0..n {
            for &i in &si[sp[j]..sp[j + 1]] {
                if inv[i] > inv[j] {
                    lower[inv[j]].push(inv[i]);
                }
            }
        }
        // row patterns R_s in postorder: B's lower entries of the block's columns and the
        // children's patterns, rows ≥ e_s
        let mut pat_ptr = vec![0usize; ns + 1];
        let mut pattern = Vec::new();
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); ns];
        for s in 0..ns {
            if let Some(p) = sup_parent(s) {
                children[p].push(s);
            }
        }
        let mut mark = vec![usize::MAX; n];
        for s in 0..ns {
            let (b, e) = (sup_ptr[s], sup_ptr[s + 1]);
            let start = pattern.len();
            for j in b..e {
                for &i in &lower[j] {
                    if i >= e && mark[i] != s {
                        mark[i] = s;
                        pattern.push(i);
                    }
                }
            }
            for &c in &children[s] {
                for k in pat_ptr[c]..pat_ptr[c + 1] {
                    let i = pattern[k];
                    if i >= e && mark[i] != s {
                        mark[i] = s;
                        pattern.push(i);
                    }
                }
            }
            pattern[start..].sort_unstable();
            pat_ptr[s + 1] = pattern.len();
        }
        drop(lower);
        // relative positions of R_c in I_p
        let mut pos = vec![usize::MAX; n];
        let mut rel = vec![0usize; pattern.len()];
        for p in 0..ns {
            let (b, e) = (sup_ptr[p], sup_ptr[p + 1]);
            for j in b..e {
                pos[j] = j - b;
            }
            for (k, &i) in pattern[pat_ptr[p]..pat_ptr[p + 1]].iter().enumerate() {
                pos[i] = e - b + k;
            }
            for &c in &children[p] {
                for k in pat_ptr[c]..pat_ptr[c + 1] {
                    let q = pos[pattern[k]];
                    debug_assert!(q != usize::MAX);
                    rel[k] = q;
                }
            }
        }
        // assembly map: entry (i, j) of A → front of supernode of min(inv i, inv j)
        let mut asm_count = vec![0usize; ns + 1];
        for j in 0..n {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                asm_count[sup_of[inv[i].min(inv[j])] + 1] += 1;
            }
        }
        for s in 0..ns {
            asm_count[s + 1] += asm_count[s];
        }
        let asm_ptr = asm_count.clone();
        let mut next = asm_count[..ns].to_vec();
        let mut asm = vec![(0usize, 0usize); row_idx.len()];
        // per-supernode position lookup: fill `pos` for the owner on demand; group by owner first
        let mut by_owner: Vec<(usize, usize, usize)> = Vec::with_capacity(row_idx.len());
        for j in 0..n {
            for k in col_ptr[j]..col_ptr[j + 1] {
                let (bi, bj) = (inv[row_idx[k]], inv[j]);
                by_owner.push((sup_of[bi.min(bj)], k, 0));
            }
        }
        by_owner.sort_unstable();
        let mut cur = usize::MAX;
        for &(s, k, _) in &by_owner {
            let (b, e) = (sup_ptr[s], sup_ptr[s + 1]);
            if s != cur {
                cur = s;
                for j in b..e {
                    pos[j] = j - b;
                }
                for (q, &i) in pattern[pat_ptr[s]..pat_ptr[s + 1]].iter().enumerate() {
                    pos[i] = e - b + q;
                }
            }
            let nsz = e - b;
            let m = nsz + pat_ptr[s + 1] - pat_ptr[s];
            let col = col_of_slot(col_ptr, k);
            let (li, lj) = (pos[inv[row_idx[k]]], pos[inv[col]]);
            if li == usize::MAX || lj == usize::MAX || (li >= nsz && lj >= nsz) {
                return Err(LinearSolveError::Backend(
                    "multifrontal assembly: entry outside its front's panels".into(),
                ));
            }
            // L panel (m × n_s, column-major) then U12 (n_s × r_s), one slab.
            let slot = if lj < nsz {
                li + lj * m
            } else {
                m * nsz + li + (lj - nsz) * nsz
            };
            asm[next[s]] = (slot, k);
            next[s] += 1;
        }
        drop(by_owner);
        // storage, flops, stack peak
        let (mut l_off, mut u_off) = (vec![0usize; ns], vec![0usize; ns]);
        let mut total = 0usize;
        let (mut flops, mut nnz_lu) = (0.0f64, 0usize);
        let (mut max_front, mut max_ns) = (0usize, 0usize);
        let (mut tops, mut peaks) = ([0usize; 2], [0usize; 2]);
        let mut child_ptr = vec![0usize; ns + 1];
        let mut child = Vec::new();
        for s in 0..ns {
            child.extend(children[s].iter().rev());
            child_ptr[s + 1] = child.len();
        }
        let has_parent: Vec<bool> = (0..ns).map(|s| sup_parent(s).is_some()).collect();
        // depth parity (parents come after their children in postorder)
        let mut parity = vec![0u8; ns];
        for s in (0..ns).rev() {
            if let Some(p) = sup_parent(s) {
                parity[s] = parity[p] ^ 1;
            }
        }
        let mut split = vec![0usize; ns];
        for s in 0..ns {
            if let Some(p) = sup_parent(s) {
                let np = sup_ptr[p + 1] - sup_ptr[p];
                split[s] = rel[pat_ptr[s]..pat_ptr[s + 1]].partition_point(|&q| q < np);
            } else if pat_ptr[s + 1] > pat_ptr[s] {
                return Err(LinearSolveError::Backend(
                    "multifrontal analysis: a root supernode with rows below it".into(),
                ));
            }
        }
        for s in 0..ns {
            let nsz = sup_ptr[s + 1] - sup_ptr[s];
            let r = pat_ptr[s + 1] - pat_ptr[s];
            let m = nsz + r;
            l_off[s] = total;
            total += m * nsz;
            u_off[s] = total;
            total += nsz * r;
            max_front = max_front.max(m);
            max_ns = max_ns.max(nsz);
            let (f, rr) = (nsz as f64, r as f64);
            flops += 2.0 / 3.0 * f * f * f + 2.0 * f * f * rr + 2.0 * f * rr * rr;
            nnz_lu += nsz * nsz + 2 * nsz * r;
            let own = parity[s] as usize;
            for &c in &children[s] {
                let rc = pat_ptr[c + 1] - pat_ptr[c];
                tops[own ^ 1] -= rc * rc;
            }
            if sup_parent(s).is_some() {
                tops[own] += r * r;
                peaks[own] = peaks[own].max(tops[own]);
            }
        }
        let split_solve = SolveSplit::find(&sup_ptr, &pat_ptr, &pattern, &children, &has_parent);
        let mem = MemBuffer::try_new(StackReq::any_of(&[lu_in_place_scratch::<usize, T>(
            max_ns,
            max_ns,
            Par::rayon(0),
            Default::default(),
        )]))
        .map_err(|e| backend(&e))?;
        Ok(Self {
            n,
            fwd,
            sup_ptr,
            pat_ptr,
            pattern,
            child_ptr,
            child,
            has_parent,
            rel,
            split,
            parity,
            asm_ptr,
            asm,
            l_off,
            u_off,
            lu: vec![T::of(0.0); total],
            piv: vec![0usize; n],
            piv_inv: vec![0usize; max_ns],
            front: vec![T::of(0.0); max_front],
            front_b: match &split_solve {
                Some(_) => vec![T::of(0.0); max_front],
                None => Vec::new(),
            },
            far_log: vec![T::of(0.0); split_solve.as_ref().map_or(0, |p| p.far_rows.len())],
            split_solve,
            stacks: [vec![T::of(0.0); peaks[0]], vec![T::of(0.0); peaks[1]]],
            work: vec![T::of(0.0); n.max(1)],
            mem,
            flops,
            nnz_lu,
        })
    }

    /// Numeric factorization of the values of A (CSC, analysed pattern). Returns the sign of
    /// det A and the number of negative pivots.
    pub fn factorize(&mut self, values: &[f64], par: Par) -> Result<(i8, usize), LinearSolveError> {
        let Self {
            sup_ptr,
            pat_ptr,
            child_ptr,
            child,
            has_parent,
            rel,
            split,
            parity,
            asm_ptr,
            asm,
            l_off,
            lu,
            piv,
            piv_inv,
            stacks,
            work,
            mem,
            ..
        } = self;
        let ns_total = sup_ptr.len() - 1;
        // stack tops (in entries); a supernode's update has r² entries
        let mut tops = [0usize; 2];
        let (mut negative, mut odd) = (0usize, false);
        for s in 0..ns_total {
            let (b, e) = (sup_ptr[s], sup_ptr[s + 1]);
            let nsz = e - b;
            let r = pat_ptr[s + 1] - pat_ptr[s];
            let m = nsz + r;
            let own = parity[s] as usize;
            let (mine, theirs) = {
                let [s0, s1] = stacks;
                if own == 0 { (s0, s1) } else { (s1, s0) }
            };
            // the L and U12 panels (one slab) and F22 in its slot on the stack
            let slab = &mut lu[l_off[s]..l_off[s] + m * nsz + nsz * r];
            slab.fill(T::of(0.0));
            let f22 = &mut mine[tops[own]..tops[own] + r * r];
            f22.fill(T::of(0.0));
            for &(dst, k) in &asm[asm_ptr[s]..asm_ptr[s + 1]] {
                slab[dst] += T::of(values[k]);
            }
            // children in postorder before s: their updates are on top of the other stack, the
            // last child topmost
            let ctop = &mut tops[own ^ 1];
            for &c in &child[child_ptr[s]..child_ptr[s + 1]] {
                let rc = pat_ptr[c + 1] - pat_ptr[c];
                let upd = &theirs[*ctop - rc * rc..*ctop];
                let rel = &rel[pat_ptr[c]..pat_ptr[c + 1]];
                let sp = split[c];
                for bcol in 0..rc {
                    let uc = &upd[bcol * rc..(bcol + 1) * rc];
                    let pc = rel[bcol];
                    if bcol < sp {
                        // a block column of s: every row lies in its L panel column
                        let base = pc * m;
                        for (a, &u) in uc.iter().enumerate() {
                            slab[base + rel[a]] += u;
                        }
                    } else {
                        // a column of R_s: block rows into U12, the others into F22
                        let j = pc - nsz;
                        let ub = m * nsz + j * nsz;
                        for a in 0..sp {
                            slab[ub + rel[a]] += uc[a];
                        }
                        let fb = j * r;
                        for a in sp..rc {
                            f22[fb + rel[a] - nsz] += uc[a];
                        }
                    }
                }
                *ctop -= rc * rc;
            }
            // dense LU of the block, pivots inside it
            let fp = front_par(par, nsz, m);
            let (lpanel, upanel) = slab.split_at_mut(m * nsz);
            let mut lm = MatMut::from_column_major_slice_mut(lpanel, m, nsz);
            let (mut f11, mut f21) = lm.rb_mut().split_at_row_mut(nsz);
            let piv = &mut piv[b..e];
            let piv_inv = &mut piv_inv[..nsz];
            let (info, _) = lu_in_place(
                f11.rb_mut(),
                piv,
                piv_inv,
                fp,
                MemStack::new(mem),
                Default::default(),
            );
            odd ^= info.transposition_count % 2 == 1;
            for t in 0..nsz {
                let d = f11[(t, t)].f64();
                if d == 0.0 || !d.is_finite() {
                    return Err(LinearSolveError::Singular { step: b + t });
                }
                negative += (d < 0.0) as usize;
            }
            if r > 0 {
                let mut f12 = MatMut::from_column_major_slice_mut(upanel, nsz, r);
                // Π F12: rows of the block in pivot order
                let w = &mut work[..nsz];
                for col in 0..r {
                    for t in 0..nsz {
                        w[t] = f12[(piv[t], col)];
                    }
                    for t in 0..nsz {
                        f12[(t, col)] = w[t];
                    }
                }
                let f11r = f11.rb();
                solve_unit_lower_triangular_in_place(f11r, f12.rb_mut(), fp);
                // L21 U11 = F21  ⇔  U11ᵀ L21ᵀ = F21ᵀ
                solve_lower_triangular_in_place(f11r.transpose(), f21.rb_mut().transpose_mut(), fp);
                let f22 = MatMut::from_column_major_slice_mut(f22, r, r);
                matmul(f22, Accum::Add, f21.rb(), f12.rb(), T::of(-1.0), fp);
            }
            // the update stays where it was computed
            if has_parent[s] {
                tops[own] += r * r;
            }
        }
        let sign = if odd != (negative % 2 == 1) { -1 } else { 1 };
        Ok((sign, negative))
    }

    /// Solves A x = rhs in place (`work`: the permuted vector), on one thread. Supernode by
    /// supernode with faer's dense kernels on the stored panels: forward, $y=\Pi_s w_{[b_s,e_s)}$,
    /// $L_{11}y=y$ (unit lower), $w_{R_s}\mathrel{-}=L_{21}y$ (one product, one scatter);
    /// backward, $y=w_{[b_s,e_s)}-U_{12}w_{R_s}$ (one gather, one product), $U_{11}y=y$. The
    /// panels are read once, contiguously, per solve.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        self.solve_in_place_par(rhs, Par::Seq);
    }

    /// [`Self::solve_in_place`] with the two-subtree split on two threads of rayon's current
    /// pool when `par` has more than one thread and the factors have a split (module docs,
    /// *Threads*): the same result, bit for bit, as one thread.
    pub fn solve_in_place_par(&mut self, rhs: &mut [f64], par: Par) {
        let n = self.n;
        let nsup = self.sup_ptr.len() - 1;
        let w = &mut self.work[..n];
        for k in 0..n {
            w[k] = T::of(rhs[self.fwd[k]]);
        }
        let panels = Panels {
            sup_ptr: &self.sup_ptr,
            pat_ptr: &self.pat_ptr,
            pattern: &self.pattern,
            l_off: &self.l_off,
            u_off: &self.u_off,
            lu: &self.lu,
            piv: &self.piv,
        };
        let tmp = &mut self.front;
        match (&self.split_solve, par.degree() > 1) {
            (Some(sp), true) => {
                let tmp_b = &mut self.front_b;
                let log = &mut self.far_log;
                // forward: the two subtrees at once, the second one's updates above it logged
                let (wa, rest) = w.split_at_mut(sp.col_a);
                let (wb, wt) = rest.split_at_mut(sp.col_b - sp.col_a);
                rayon::join(
                    || {
                        let mut far = Far::Direct {
                            w: &mut *wt,
                            base: sp.col_b,
                        };
                        panels.forward(0..sp.sup_a, wa, 0, &mut far, tmp);
                    },
                    || {
                        let mut far = Far::Log {
                            log: &mut log[..],
                            next: 0,
                        };
                        panels.forward(sp.sup_a..sp.sup_b, wb, sp.col_a, &mut far, tmp_b);
                    },
                );
                for (&row, &v) in sp.far_rows.iter().zip(log.iter()) {
                    wt[row - sp.col_b] -= v;
                }
                panels.forward(sp.sup_b..nsup, w, 0, &mut Far::None, tmp);
                // backward: the rows above the subtrees first, then both subtrees at once
                panels.backward(sp.sup_b..nsup, w, 0, &[], 0, tmp);
                let (wa, rest) = w.split_at_mut(sp.col_a);
                let (wb, wt) = rest.split_at_mut(sp.col_b - sp.col_a);
                let wt = &*wt;
                rayon::join(
                    || panels.backward(0..sp.sup_a, wa, 0, wt, sp.col_b, tmp),
                    || panels.backward(sp.sup_a..sp.sup_b, wb, sp.col_a, wt, sp.col_b, tmp_b),
                );
            }
            _ => {
                panels.forward(0..nsup, w, 0, &mut Far::None, tmp);
                panels.backward(0..nsup, w, 0, &[], 0, tmp);
            }
        }
        for k in 0..n {
            rhs[self.fwd[k]] = w[k].f64();
        }
    }

    /// Whether the solve splits into two subtrees on two threads (module docs, *Threads*).
    pub fn solve_splits(&self) -> bool {
        self.split_solve.is_some()
    }
}

/// The stored panels, read by the solve's sweeps.
struct Panels<'a, T> {
    sup_ptr: &'a [usize],
    pat_ptr: &'a [usize],
    pattern: &'a [usize],
    l_off: &'a [usize],
    u_off: &'a [usize],
    lu: &'a [T],
    piv: &'a [usize],
}

/// Where a forward sweep puts its updates of rows past the columns it owns.
enum Far<'a, T> {
    /// There are none (the sweep owns every row it reaches).
    None,
    /// Subtracted in place from `w`, which holds the rows from `base` on.
    Direct { w: &'a mut [T], base: usize },
    /// Logged in order, for a replay after the other subtree's sweep.
    Log { log: &'a mut [T], next: usize },
}

impl<T: FactorScalar> Far<'_, T> {
    #[inline]
    fn sub(&mut self, row: usize, v: T) {
        match self {
            Far::None => unreachable!("a forward sweep reached row {row} outside its range"),
            Far::Direct { w, base } => w[row - *base] -= v,
            Far::Log { log, next } => {
                log[*next] = v;
                *next += 1;
            }
        }
    }
}

impl<T: FactorScalar> Panels<'_, T> {
    /// Forward sweep over the supernodes `sups` in order; `own` holds the rows from `own0` on
    /// (every column of `sups` among them), the rows past `own` go to `far`.
    fn forward(
        &self,
        sups: std::ops::Range<usize>,
        own: &mut [T],
        own0: usize,
        far: &mut Far<'_, T>,
        tmp: &mut [T],
    ) {
        let end = own0 + own.len();
        for s in sups {
            let (b, e) = (self.sup_ptr[s], self.sup_ptr[s + 1]);
            let nsz = e - b;
            let pat = &self.pattern[self.pat_ptr[s]..self.pat_ptr[s + 1]];
            let r = pat.len();
            let m = nsz + r;
            let l = MatRef::from_column_major_slice(
                &self.lu[self.l_off[s]..self.l_off[s] + m * nsz],
                m,
                nsz,
            );
            let (l11, l21) = l.split_at_row(nsz);
            let (y, z) = tmp[..m].split_at_mut(nsz);
            for t in 0..nsz {
                y[t] = own[b - own0 + self.piv[b + t]];
            }
            let mut yc = MatMut::from_column_major_slice_mut(y, nsz, 1);
            solve_unit_lower_triangular_in_place(l11, yc.rb_mut(), Par::Seq);
            if r > 0 {
                let zc = MatMut::from_column_major_slice_mut(z, r, 1);
                matmul(zc, Accum::Replace, l21, yc.rb(), T::of(1.0), Par::Seq);
                for (a, &row) in pat.iter().enumerate() {
                    if row < end {
                        own[row - own0] -= z[a];
                    } else {
                        far.sub(row, z[a]);
                    }
                }
            }
            own[b - own0..e - own0].copy_from_slice(y);
        }
    }

    /// Backward sweep over the supernodes `sups` in reverse order; `own` holds the rows from
    /// `own0` on (every column of `sups` among them), `top` the rows from `top0` on that the
    /// sweep reads past `own`.
    fn backward(
        &self,
        sups: std::ops::Range<usize>,
        own: &mut [T],
        own0: usize,
        top: &[T],
        top0: usize,
        tmp: &mut [T],
    ) {
        let end = own0 + own.len();
        for s in sups.rev() {
            let (b, e) = (self.sup_ptr[s], self.sup_ptr[s + 1]);
            let nsz = e - b;
            let pat = &self.pattern[self.pat_ptr[s]..self.pat_ptr[s + 1]];
            let r = pat.len();
            let m = nsz + r;
            let l11 = MatRef::from_column_major_slice(
                &self.lu[self.l_off[s]..self.l_off[s] + m * nsz],
                m,
                nsz,
            )
            .split_at_row(nsz)
            .0;
            let (y, z) = tmp[..m].split_at_mut(nsz);
            y.copy_from_slice(&own[b - own0..e - own0]);
            let mut yc = MatMut::from_column_major_slice_mut(y, nsz, 1);
            if r > 0 {
                for (a, &row) in pat.iter().enumerate() {
                    z[a] = if row < end {
                        own[row - own0]
                    } else {
                        top[row - top0]
                    };
                }
                let u12 = MatRef::from_column_major_slice(
                    &self.lu[self.u_off[s]..self.u_off[s] + nsz * r],
                    nsz,
                    r,
                );
                let zc = MatRef::from_column_major_slice(z, r, 1);
                matmul(yc.rb_mut(), Accum::Add, u12, zc, T::of(-1.0), Par::Seq);
            }
            solve_upper_triangular_in_place(l11, yc.rb_mut(), Par::Seq);
            own[b - own0..e - own0].copy_from_slice(y);
        }
    }
}

/// The solve's two-subtree split (module docs, *Threads*): supernodes `0..sup_a` (columns
/// `0..col_a`) and `sup_a..sup_b` (columns `col_a..col_b`) are two unions of disjoint subtrees of
/// the supernodal tree, `sup_b..` the chain above them.
#[derive(Clone, Debug)]
struct SolveSplit {
    sup_a: usize,
    sup_b: usize,
    col_a: usize,
    col_b: usize,
    /// Rows (≥ `col_b`) that the second subtree's forward sweep updates, in its order.
    far_rows: Vec<usize>,
}

/// The split is used when the smaller side has at least this share of the two sides' panels.
const SPLIT_MIN_SHARE: f64 = 0.25;
/// … and the two sides hold at least this many panel entries (below, the join costs more than
/// it saves).
const SPLIT_MIN_ENTRIES: usize = 1 << 18;

impl SolveSplit {
    /// Below the root, through the chain of single children, to the first supernode with
    /// several children (or the roots of a forest); its children's subtrees are contiguous in
    /// postorder and are split in two groups of the most even panel sizes.
    fn find(
        sup_ptr: &[usize],
        pat_ptr: &[usize],
        pattern: &[usize],
        children: &[Vec<usize>],
        has_parent: &[bool],
    ) -> Option<Self> {
        let ns = sup_ptr.len() - 1;
        let roots: Vec<usize> = (0..ns).filter(|&s| !has_parent[s]).collect();
        let mut kids = if roots.len() == 1 {
            let mut node = roots[0];
            while children[node].len() == 1 {
                node = children[node][0];
            }
            children[node].clone()
        } else {
            roots
        };
        if kids.len() < 2 {
            return None;
        }
        kids.sort_unstable();
        // panel entries up to and including supernode s
        let mut cum = vec![0usize; ns + 1];
        for s in 0..ns {
            let nsz = sup_ptr[s + 1] - sup_ptr[s];
            let r = pat_ptr[s + 1] - pat_ptr[s];
            cum[s + 1] = cum[s] + nsz * (nsz + 2 * r);
        }
        let last = *kids.last().expect("two kids");
        let total = cum[last + 1];
        let (mut best, mut best_max) = (0, usize::MAX);
        for (j, &k) in kids[..kids.len() - 1].iter().enumerate() {
            let a = cum[k + 1];
            let m = a.max(total - a);
            if m < best_max {
                (best, best_max) = (j, m);
            }
        }
        let sup_a = kids[best] + 1;
        let sup_b = last + 1;
        let small = total - best_max;
        if total < SPLIT_MIN_ENTRIES || (small as f64) < SPLIT_MIN_SHARE * total as f64 {
            return None;
        }
        let (col_a, col_b) = (sup_ptr[sup_a], sup_ptr[sup_b]);
        let far_rows = (sup_a..sup_b)
            .flat_map(|s| pattern[pat_ptr[s]..pat_ptr[s + 1]].iter().copied())
            .filter(|&row| row >= col_b)
            .collect();
        Some(Self {
            sup_a,
            sup_b,
            col_a,
            col_b,
            far_rows,
        })
    }
}

/// Relaxed amalgamation: a supernode $s$ that ends right before supernode $t$ and whose last
/// column's parent lies in $t$ (so $s$ is $t$'s last child in the postorder) is merged into $t$
/// when the merged trapezoid $[b_s,e_t)\times(I_t)$ keeps few explicit zeros: at most half for
/// merged blocks of up to 16 columns (small fronts cost mostly overhead), at most 5 % otherwise.
/// The merged front holds $R_t\supseteq R_s\setminus[b_t,e_t)$, so the structure stays closed.
fn relax_supernodes(sup_ptr: &[usize], counts: &[usize], etree: &[isize]) -> Vec<usize> {
    let ns = sup_ptr.len().saturating_sub(1);
    // merged supernodes so far: (begin, end, true nonzeros of the lower trapezoid)
    let mut out: Vec<(usize, usize, f64)> = Vec::with_capacity(ns);
    for t in 0..ns {
        let (bt, et) = (sup_ptr[t], sup_ptr[t + 1]);
        let nt = et - bt;
        let rt = counts[bt] - nt; // rows below the block (fundamental: column count of b_t)
        let true_t: f64 = counts[bt..et].iter().map(|&c| c as f64).sum();
        let mut cur = (bt, et, true_t);
        if let Some(&(bs, es, true_s)) = out.last() {
            let parent = etree[es - 1];
            if es == bt && parent >= bt as isize && (parent as usize) < et {
                let nm = et - bs;
                let nmf = nm as f64;
                let total = nmf * rt as f64 + nmf * (nmf + 1.0) / 2.0;
                let zeros = 1.0 - (true_s + true_t) / total;
                if (nm <= 16 && zeros <= 0.5) || zeros <= 0.05 {
                    out.pop();
                    cur = (bs, et, true_s + true_t);
                }
            }
        }
        out.push(cur);
    }
    let mut ptr: Vec<usize> = out.iter().map(|x| x.0).collect();
    ptr.push(*sup_ptr.last().unwrap_or(&0));
    if ns == 0 {
        ptr = vec![0];
    }
    ptr
}

/// Column of the CSC slot k (binary search in col_ptr).
fn col_of_slot(col_ptr: &[usize], k: usize) -> usize {
    col_ptr.partition_point(|&p| p <= k) - 1
}
