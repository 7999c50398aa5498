//! The size of a Workbench family counted from its files before any of them is parsed, and the
//! memory estimate that refuses a family too large for `[limits] max_memory_gb`
//! ([`crate::limits`]).
//!
//! The tables have no header: every row is one line. [`measure`] counts the lines of each regular
//! file by streaming it through a fixed 64 KiB buffer (no allocation that grows with the file), so
//! the counts bound the rows from above (comment and blank lines are counted too). A file that is not
//! regular (a device, a FIFO) is not counted; the bounded reader refuses it later
//! ([`crate::io::bounded`]), as it refuses a regular file above [`crate::io::bounded::Limit::Mesh`].
//!
//! The estimate ([`FamilySize::estimate`]) takes as node count the largest of the node rows, a sixth
//! of the tet rows and a seventy-second of the facet rows (a lattice has about 6 tets per node, 12
//! facets per tet: a family whose tet or facet file is out of proportion with its nodes is sized by
//! what it will make the program build) and adds what the reader holds while it parses: the text of
//! the largest file and, for every table, its values (8 bytes each) and one line number per row.

use super::{Kind, WorkbenchError, path_of};
use crate::limits::SizeEstimate;
use std::io::Read;
use std::path::Path;

/// Line counts and lengths of a family's files (0 for a file that is absent or not regular).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct FamilySize {
    pub node_lines: u64,
    pub tet_lines: u64,
    pub particle_lines: u64,
    pub facet_lines: u64,
    pub vertex_lines: u64,
    /// Length of the longest file, bytes.
    pub largest_file_bytes: u64,
}

/// Lines and length of a regular file (its newlines, plus one for a last line without one);
/// `None` for a missing file or anything that is not a regular file (the readers report those).
pub fn count_lines(path: &Path) -> Result<Option<(u64, u64)>, WorkbenchError> {
    let io = |source| WorkbenchError::Io {
        file: path.display().to_string(),
        source,
    };
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io(e)),
    };
    if !meta.is_file() {
        return Ok(None);
    }
    let len = meta.len();
    if len > crate::io::bounded::Limit::Mesh.bytes() {
        // The reader refuses it from its length; counting it would read it all.
        return Ok(Some((len, len)));
    }
    let mut f = std::fs::File::open(path).map_err(io)?;
    let mut buf = [0u8; 64 << 10];
    let (mut lines, mut last) = (0u64, b'\n');
    loop {
        let n = f.read(&mut buf).map_err(io)?;
        if n == 0 {
            break;
        }
        lines += buf[..n].iter().filter(|&&b| b == b'\n').count() as u64;
        last = buf[n - 1];
    }
    if last != b'\n' {
        lines += 1;
    }
    Ok(Some((lines, len)))
}

/// Counts the lines of the family `prefix` = `DIR/name` (see the module docs).
pub fn measure(prefix: &Path) -> Result<FamilySize, WorkbenchError> {
    let mut s = FamilySize::default();
    let mut largest = 0;
    let mut count = |kind: Kind| -> Result<u64, WorkbenchError> {
        Ok(match count_lines(&path_of(prefix, kind))? {
            Some((lines, len)) => {
                largest = largest.max(len);
                lines
            }
            None => 0,
        })
    };
    s.node_lines = count(Kind::Nodes)?;
    s.tet_lines = count(Kind::Tets)?;
    s.particle_lines = count(Kind::Particles)?;
    s.facet_lines = count(Kind::Facets)?;
    s.vertex_lines = count(Kind::FacetVertices)?;
    s.largest_file_bytes = largest;
    Ok(s)
}

impl FamilySize {
    /// The size estimate of a run on this family; `factorized` adds the LU factors (static
    /// solvers).
    pub fn estimate(&self, factorized: bool) -> SizeEstimate {
        let nodes = (self.node_lines as f64)
            .max(self.tet_lines as f64 / 6.0)
            .max(self.facet_lines as f64 / 72.0);
        let mut e = SizeEstimate::of_nodes(nodes, 0.0, factorized);
        // Columns of each table plus one line number per row, 8 bytes each.
        let rows = 4.0 * self.node_lines as f64
            + 5.0 * self.tet_lines as f64
            + 6.0 * self.particle_lines as f64
            + 20.0 * self.facet_lines as f64
            + 4.0 * self.vertex_lines as f64;
        e.memory_bytes += self.largest_file_bytes as f64 + 8.0 * rows;
        e
    }

    /// `Err(reason)` when the estimate exceeds `max_memory_gb`, naming the counts, the estimate
    /// and the override.
    pub fn check(&self, factorized: bool, max_memory_gb: f64) -> Result<(), String> {
        self.estimate(factorized)
            .check_imported(max_memory_gb)
            .map_err(|r| {
                format!(
                    "{} node, {} tet and {} facet lines counted (largest file {} bytes): {r}",
                    self.node_lines, self.tet_lines, self.facet_lines, self.largest_file_bytes
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn family(dir: &Path, nodes: usize, tets: usize) -> std::path::PathBuf {
        std::fs::create_dir_all(dir).unwrap();
        let prefix = dir.join("f");
        std::fs::write(path_of(&prefix, Kind::Nodes), "0 0 0\n".repeat(nodes)).unwrap();
        // The last line without its newline is counted too.
        let mut t = "0 1 2 3\n".repeat(tets - 1);
        t.push_str("0 1 2 3");
        std::fs::write(path_of(&prefix, Kind::Tets), t).unwrap();
        prefix
    }

    #[test]
    fn lines_are_counted_and_an_oversized_tet_file_sizes_the_estimate() {
        let dir = std::env::temp_dir().join(format!("ldpm-wb-size-{}", std::process::id()));
        let prefix = family(&dir, 10, 6000);
        let s = measure(&prefix).unwrap();
        assert_eq!((s.node_lines, s.tet_lines, s.particle_lines), (10, 6000, 0));
        assert_eq!(s.largest_file_bytes, 8 * 6000 - 1);
        // 6000 tets stand for 1000 nodes, not the 10 of the node file.
        let e = s.estimate(false);
        assert_eq!(e.nodes, 1000.0);
        assert!(s.check(false, 16.0).is_ok());
        // Below the fixed 64 MB of the program every family is refused, naming the override.
        let msg = s.check(false, 0.01).unwrap_err();
        assert!(
            msg.contains("6000 tet") && msg.contains("max_memory_gb"),
            "{msg}"
        );
        // A device is not counted (the reader refuses it).
        assert_eq!(count_lines(Path::new("/dev/zero")).unwrap(), None);
        let _ = std::fs::remove_dir_all(dir);
    }
}
