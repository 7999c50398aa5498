//! Matrix Market files (`coordinate real general`, 1-based indices) for CSC matrices: the exchange
//! format of `ldpm jacobian` (`jacobian.mtx`) and of the side-by-side LU comparisons.

use crate::assembly::SparsityPattern;
use crate::error::ModelError;
use std::io::Write;
use std::path::Path;

fn io_err(file: &Path, e: impl std::fmt::Display) -> ModelError {
    ModelError::Pattern(format!("{}: {e}", file.display()))
}

/// Writes a square CSC matrix (pattern + values) as `coordinate real general`, entries in column
/// order, values with 17 significant digits (exact round trip of f64).
pub fn write_matrix_market(
    path: &Path,
    p: &SparsityPattern,
    values: &[f64],
    comment: &str,
) -> Result<(), ModelError> {
    let f = std::fs::File::create(path).map_err(|e| io_err(path, e))?;
    let mut w = std::io::BufWriter::new(f);
    let mut go = || -> std::io::Result<()> {
        writeln!(w, "%%MatrixMarket matrix coordinate real general")?;
        for line in comment.lines() {
            writeln!(w, "% {line}")?;
        }
        writeln!(w, "{} {} {}", p.n(), p.n(), p.nnz())?;
        for j in 0..p.n() {
            for k in p.col_ptr()[j]..p.col_ptr()[j + 1] {
                writeln!(w, "{} {} {:.16e}", p.row_idx()[k] + 1, j + 1, values[k])?;
            }
        }
        w.flush()
    };
    go().map_err(|e| io_err(path, e))
}

/// Reads a square `coordinate real general` Matrix Market file into a CSC pattern and values
/// (duplicate entries are summed). Errors name the file, the line and the reason.
///
/// The file is read through [`crate::io::bounded`] (8 GiB at most, streams 16 MiB), and the size
/// line is checked against the file before anything is allocated from it: an entry line takes at
/// least 6 bytes (`1 1 0` and a newline), so `nnz` may not exceed the bytes left / 6, and `n` may not
/// exceed `nnz` (a square matrix with fewer entries than rows has an empty row or column: it is
/// structurally singular, never a tangent).
pub fn read_matrix_market(path: &Path) -> Result<(SparsityPattern, Vec<f64>), ModelError> {
    let text = crate::io::bounded::read_to_string(path, crate::io::bounded::Limit::Mesh)
        .map_err(|e| io_err(path, e))?;
    let mut lines = text.lines().enumerate();
    let bad = |line: usize, reason: &str| {
        ModelError::Pattern(format!("{}: line {}: {reason}", path.display(), line + 1))
    };
    let (_, header) = lines.next().ok_or_else(|| bad(0, "empty file"))?;
    let header = header.to_lowercase();
    if !header.starts_with("%%matrixmarket matrix coordinate real general") {
        return Err(bad(
            0,
            "expected `%%MatrixMarket matrix coordinate real general`",
        ));
    }
    let mut size: Option<(usize, usize)> = None;
    let mut size_line = 0;
    let mut triplets: Vec<(usize, usize, f64)> = Vec::new();
    let mut offset = header.len() + 1;
    for (i, line) in lines {
        offset += line.len() + 1;
        let t = line.trim();
        if t.is_empty() || t.starts_with('%') {
            continue;
        }
        let mut it = t.split_whitespace();
        let mut num = |what: &str| -> Result<&str, ModelError> {
            it.next().ok_or_else(|| bad(i, &format!("missing {what}")))
        };
        match size {
            None => {
                let r: usize = num("rows")?
                    .parse()
                    .map_err(|_| bad(i, "rows is not an integer"))?;
                let c: usize = num("columns")?
                    .parse()
                    .map_err(|_| bad(i, "columns is not an integer"))?;
                let nnz: usize = num("entries")?
                    .parse()
                    .map_err(|_| bad(i, "entries is not an integer"))?;
                if r != c {
                    return Err(bad(i, &format!("matrix is {r}×{c}, not square")));
                }
                let room = text.len().saturating_sub(offset) / 6 + 1;
                if nnz > room {
                    return Err(bad(
                        i,
                        &format!(
                            "size line announces {nnz} entries; the rest of the file holds at \
                             most {room}"
                        ),
                    ));
                }
                size = Some((r, nnz));
                size_line = i;
                triplets.reserve(nnz);
            }
            Some((n, _)) => {
                let r: usize = num("row")?
                    .parse()
                    .map_err(|_| bad(i, "row is not an integer"))?;
                let c: usize = num("column")?
                    .parse()
                    .map_err(|_| bad(i, "column is not an integer"))?;
                let v: f64 = num("value")?
                    .parse()
                    .map_err(|_| bad(i, "value is not a number"))?;
                if r == 0 || c == 0 || r > n || c > n {
                    return Err(bad(i, &format!("index ({r}, {c}) outside 1..={n}")));
                }
                triplets.push((r - 1, c - 1, v));
            }
        }
    }
    let (n, nnz) = size.ok_or_else(|| bad(0, "no size line"))?;
    if triplets.len() != nnz {
        return Err(bad(
            0,
            &format!(
                "size line announces {nnz} entries, file has {}",
                triplets.len()
            ),
        ));
    }
    // Checked before the columns are allocated from `n`.
    if n > nnz {
        return Err(bad(
            size_line,
            &format!(
                "{n} rows for {nnz} entries: a row or column is empty (structurally singular)"
            ),
        ));
    }
    triplets.sort_unstable_by_key(|t| (t.1, t.0));
    let mut cols = vec![Vec::new(); n];
    for &(r, c, _) in &triplets {
        cols[c].push(r as u32);
    }
    let p = SparsityPattern::from_columns(n, cols)?;
    let mut vals = vec![0.0; p.nnz()];
    for &(r, c, v) in &triplets {
        vals[p.slot(r, c).expect("entry in its own pattern")] += v;
    }
    Ok((p, vals))
}
