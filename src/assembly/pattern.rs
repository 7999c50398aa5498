//! Compressed sparse column (CSC) sparsity patterns (spec §6.3).
//!
//! A pattern stores, for each column $j$, the sorted row indices of its structural nonzeros:
//! `col_ptr[j]..col_ptr[j+1]` indexes `row_idx`. The values of a matrix with this pattern live in a
//! separate `&[f64]` of length `nnz`, in the same order ("CSC value slots"), so the pattern is built
//! once and every Jacobian only overwrites values.

use crate::error::ModelError;

/// A square CSC sparsity pattern with sorted, unique row indices per column.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SparsityPattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl SparsityPattern {
    /// Validating constructor: `col_ptr` has `n+1` non-decreasing entries starting at 0 and ending at
    /// `row_idx.len()`; row indices are `< n` and strictly increasing within each column.
    pub fn new(n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>) -> Result<Self, ModelError> {
        let bad = |reason: String| Err(ModelError::Pattern(reason));
        if col_ptr.len() != n + 1 {
            return bad(format!(
                "col_ptr has {} entries, expected n + 1 = {}",
                col_ptr.len(),
                n + 1
            ));
        }
        if col_ptr[0] != 0 || col_ptr[n] != row_idx.len() {
            return bad(format!(
                "col_ptr must start at 0 and end at nnz = {} (got {} … {})",
                row_idx.len(),
                col_ptr[0],
                col_ptr[n]
            ));
        }
        for j in 0..n {
            if col_ptr[j] > col_ptr[j + 1] {
                return bad(format!("col_ptr decreases at column {j}"));
            }
            let col = &row_idx[col_ptr[j]..col_ptr[j + 1]];
            if let Some(&r) = col.iter().find(|&&r| r >= n) {
                return bad(format!("column {j}: row {r} out of range (n = {n})"));
            }
            if col.windows(2).any(|w| w[0] >= w[1]) {
                return bad(format!(
                    "column {j}: row indices are not strictly increasing"
                ));
            }
        }
        Ok(Self {
            n,
            col_ptr,
            row_idx,
        })
    }

    /// Pattern from per-column row lists (sorted and deduplicated here).
    pub fn from_columns(n: usize, mut cols: Vec<Vec<u32>>) -> Result<Self, ModelError> {
        if cols.len() != n {
            return Err(ModelError::Pattern(format!(
                "{} columns given, expected {n}",
                cols.len()
            )));
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        let nnz: usize = cols.iter().map(Vec::len).sum();
        let mut row_idx = Vec::with_capacity(nnz);
        for c in &mut cols {
            c.sort_unstable();
            c.dedup();
            row_idx.extend(c.iter().map(|&r| r as usize));
            col_ptr.push(row_idx.len());
        }
        Self::new(n, col_ptr, row_idx)
    }

    /// Pattern of a dense row-major matrix's nonzero entries (tests and tiny problems).
    pub fn from_dense(a: &[Vec<f64>]) -> Result<(Self, Vec<f64>), ModelError> {
        let n = a.len();
        let mut cols = vec![Vec::new(); n];
        for (i, row) in a.iter().enumerate() {
            if row.len() != n {
                return Err(ModelError::Pattern(format!(
                    "row {i} has {} entries, expected {n}",
                    row.len()
                )));
            }
            for (j, &v) in row.iter().enumerate() {
                if v != 0.0 {
                    cols[j].push(i as u32);
                }
            }
        }
        let p = Self::from_columns(n, cols)?;
        let vals = (0..n)
            .flat_map(|j| p.col(j).iter().map(move |&i| (i, j)))
            .map(|(i, j)| a[i][j])
            .collect();
        Ok((p, vals))
    }

    /// Dimension (rows = columns).
    #[inline]
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of structural nonzeros.
    #[inline]
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    #[inline]
    pub fn col_ptr(&self) -> &[usize] {
        &self.col_ptr
    }

    #[inline]
    pub fn row_idx(&self) -> &[usize] {
        &self.row_idx
    }

    /// Row indices of column `j`.
    #[inline]
    pub fn col(&self, j: usize) -> &[usize] {
        &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]]
    }

    /// Value slot of entry `(i, j)`, if structurally nonzero (binary search; setup use only).
    pub fn slot(&self, i: usize, j: usize) -> Option<usize> {
        self.col(j)
            .binary_search(&i)
            .ok()
            .map(|k| self.col_ptr[j] + k)
    }

    /// The column of every slot (length `nnz`).
    pub fn slot_cols(&self) -> Vec<u32> {
        let mut c = Vec::with_capacity(self.nnz());
        for j in 0..self.n {
            c.extend(std::iter::repeat_n(
                j as u32,
                self.col_ptr[j + 1] - self.col_ptr[j],
            ));
        }
        c
    }

    /// Row-wise view: `(row_ptr, cols)` with the sorted column indices of each row.
    pub fn rows(&self) -> (Vec<usize>, Vec<u32>) {
        let mut count = vec![0usize; self.n + 1];
        for &r in &self.row_idx {
            count[r + 1] += 1;
        }
        for i in 0..self.n {
            count[i + 1] += count[i];
        }
        let mut next = count.clone();
        let mut cols = vec![0u32; self.nnz()];
        for j in 0..self.n {
            for &r in self.col(j) {
                cols[next[r]] = j as u32;
                next[r] += 1;
            }
        }
        (count, cols)
    }

    /// Largest number of nonzeros in a row: a lower bound on the number of colors of any
    /// structurally orthogonal column partition.
    pub fn max_row_nnz(&self) -> usize {
        let mut count = vec![0usize; self.n];
        for &r in &self.row_idx {
            count[r] += 1;
        }
        count.into_iter().max().unwrap_or(0)
    }

    /// $y = A x$ for values `vals` in this pattern.
    pub fn mul_vec(&self, vals: &[f64], x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for (j, &xj) in x.iter().enumerate().take(self.n) {
            for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                y[self.row_idx[k]] += vals[k] * xj;
            }
        }
    }

    /// The row-wise view with the CSC value slot of every entry, for [`RowSlots::mul_vec_par`].
    pub fn row_slots(&self) -> RowSlots {
        let (row_ptr, cols) = self.rows();
        let mut next = row_ptr.clone();
        let mut slots = vec![0usize; self.nnz()];
        for j in 0..self.n {
            for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                let r = self.row_idx[k];
                slots[next[r]] = k;
                next[r] += 1;
            }
        }
        RowSlots {
            row_ptr,
            cols,
            slots,
        }
    }

    /// Dense row-major copy of a matrix with this pattern (tests and tiny problems).
    pub fn to_dense(&self, vals: &[f64]) -> Vec<Vec<f64>> {
        let mut a = vec![vec![0.0; self.n]; self.n];
        for j in 0..self.n {
            for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                a[self.row_idx[k]][j] = vals[k];
            }
        }
        a
    }
}

/// A pattern read by rows: row $i$ has the columns `cols[row_ptr[i]..row_ptr[i+1]]` (increasing)
/// and their CSC value slots `slots[…]`.
#[derive(Clone, Debug, Default)]
pub struct RowSlots {
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    slots: Vec<usize>,
}

/// Rows per rayon task of [`RowSlots::mul_vec_par`].
const ROW_CHUNK: usize = 256;

impl RowSlots {
    /// $y=Ax$ for the CSC values `vals`, rows in parallel on rayon's current pool. Each
    /// $y_i=\sum_j a_{ij}x_j$ is summed from zero in increasing $j$, the order in which
    /// [`SparsityPattern::mul_vec`] adds into $y_i$, so the result is the same bit for bit, for
    /// any number of threads.
    pub fn mul_vec_par(&self, vals: &[f64], x: &[f64], y: &mut [f64]) {
        use rayon::prelude::*;
        y.par_chunks_mut(ROW_CHUNK).enumerate().for_each(|(c, ys)| {
            for (o, yi) in ys.iter_mut().enumerate() {
                let i = c * ROW_CHUNK + o;
                let mut acc = 0.0;
                for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                    acc += vals[self.slots[k]] * x[self.cols[k] as usize];
                }
                *yi = acc;
            }
        });
    }
}
