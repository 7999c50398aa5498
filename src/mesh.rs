//! Nodes and tetrahedra: the input of the LDPM tessellation (spec §1.3–1.5, §11).
//!
//! A node is a particle centre (diameter > 0) or a boundary node (zero-radius "particle" on the
//! specimen surface). Tetrahedra index nodes and are stored positively oriented (signed volume > 0);
//! [`TetMesh::new`] reorients negative tets and rejects degenerate ones with an error naming the tet.
//!
//! File format (zero-based ids): `nodes.csv` with header `id,x,y,z,diameter,is_boundary`, and
//! `tets.csv` with header `n0,n1,n2,n3`.

use crate::error::MeshError;
use std::path::Path;

/// A lattice node: particle centre or boundary node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Position, mm.
    pub x: [f64; 3],
    /// Particle diameter, mm (0 for a zero-radius boundary node).
    pub diameter: f64,
    /// Whether the node lies on the specimen surface.
    pub is_boundary: bool,
}

/// A tetrahedral mesh of the lattice nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct TetMesh {
    pub nodes: Vec<Node>,
    /// Positively oriented tetrahedra.
    pub tets: Vec<[u32; 4]>,
}

/// Signed volume of the tetrahedron (a, b, c, d): positive when (b−a, c−a, d−a) is right-handed.
#[inline]
pub fn signed_volume(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3]) -> f64 {
    let u = sub(b, a);
    let v = sub(c, a);
    let w = sub(d, a);
    dot(&u, &cross(&v, &w)) / 6.0
}

#[inline]
pub(crate) fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub(crate) fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub(crate) fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl TetMesh {
    /// Validates the mesh: finite coordinates, non-negative diameters, node ids in range, no repeated
    /// vertex in a tet, non-degenerate tets. Negatively oriented tets are reoriented (two vertices
    /// swapped). A tet is degenerate if |V| ≤ 1e-12 · mean edge length³ (a relative sliver bound).
    pub fn new(nodes: Vec<Node>, mut tets: Vec<[u32; 4]>) -> Result<Self, MeshError> {
        for (i, n) in nodes.iter().enumerate() {
            if !n.x.iter().all(|c| c.is_finite()) {
                return Err(MeshError::BadNode {
                    node: i,
                    reason: "coordinate is not finite".into(),
                });
            }
            if !(n.diameter.is_finite() && n.diameter >= 0.0) {
                return Err(MeshError::BadNode {
                    node: i,
                    reason: format!("diameter {} must be finite and ≥ 0", n.diameter),
                });
            }
        }
        if tets.is_empty() {
            return Err(MeshError::Invalid("the mesh has no tetrahedra".into()));
        }
        let nn = nodes.len();
        for (t, tet) in tets.iter_mut().enumerate() {
            for (a, &v) in tet.iter().enumerate() {
                if v as usize >= nn {
                    return Err(MeshError::BadTet {
                        tet: t,
                        reason: format!("vertex {v} out of range (mesh has {nn} nodes)"),
                    });
                }
                if tet[..a].contains(&v) {
                    return Err(MeshError::BadTet {
                        tet: t,
                        reason: format!("vertex {v} repeated"),
                    });
                }
            }
            let p = tet.map(|v| nodes[v as usize].x);
            let vol = signed_volume(&p[0], &p[1], &p[2], &p[3]);
            let mut h = 0.0;
            for a in 0..4 {
                for b in a + 1..4 {
                    h += dot(&sub(&p[a], &p[b]), &sub(&p[a], &p[b])).sqrt();
                }
            }
            h /= 6.0;
            if vol.abs() <= 1e-12 * h * h * h {
                return Err(MeshError::BadTet {
                    tet: t,
                    reason: format!("degenerate (volume {vol:e} for mean edge {h:e})"),
                });
            }
            if vol < 0.0 {
                tet.swap(2, 3);
            }
        }
        Ok(Self { nodes, tets })
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Total volume of the tetrahedra.
    pub fn volume(&self) -> f64 {
        self.tets.iter().map(|t| self.tet_volume(t)).sum()
    }

    /// Volume of one tet.
    pub fn tet_volume(&self, t: &[u32; 4]) -> f64 {
        let p = t.map(|v| self.nodes[v as usize].x);
        signed_volume(&p[0], &p[1], &p[2], &p[3])
    }

    /// Reads `nodes.csv` (`id,x,y,z,diameter,is_boundary`) and `tets.csv` (`n0,n1,n2,n3`).
    ///
    /// Files are read through [`crate::io::bounded`]; the mesh is validated by [`Self::new`] and then
    /// by [`crate::mesh_check::check_topology`] (duplicate nodes or tets, non-manifold faces,
    /// overlapping tets). Errors about a node or a tet name its file and line.
    pub fn read_csv(nodes_csv: &Path, tets_csv: &Path) -> Result<Self, MeshError> {
        let nodes = read_nodes(nodes_csv)?;
        let (lines, tets): (Vec<usize>, Vec<[u32; 4]>) = read_tets(tets_csv)?.into_iter().unzip();
        let locate = |e: MeshError| match e {
            MeshError::BadTet { tet, reason } => MeshError::Parse {
                file: tets_csv.display().to_string(),
                line: lines[tet],
                reason: format!("tet {tet}: {reason}"),
            },
            MeshError::BadNode { node, reason } => MeshError::Parse {
                file: nodes_csv.display().to_string(),
                // Header on line 1, one node per line (blank lines are skipped, so this is exact
                // for files without them).
                line: node + 2,
                reason: format!("node {node}: {reason}"),
            },
            other => other,
        };
        let mesh = Self::new(nodes, tets).map_err(locate)?;
        crate::mesh_check::check_topology(&mesh).map_err(locate)?;
        Ok(mesh)
    }

    /// Writes `nodes.csv` and `tets.csv` into `dir` (full round-trip precision).
    pub fn write_csv(&self, dir: &Path) -> Result<(), MeshError> {
        use std::fmt::Write as _;
        let mut s = String::from("id,x,y,z,diameter,is_boundary\n");
        for (i, n) in self.nodes.iter().enumerate() {
            let _ = writeln!(
                s,
                "{i},{:?},{:?},{:?},{:?},{}",
                n.x[0], n.x[1], n.x[2], n.diameter, n.is_boundary as u8
            );
        }
        let f = dir.join("nodes.csv");
        std::fs::write(&f, s).map_err(|e| io_err(&f, e))?;
        let mut s = String::from("n0,n1,n2,n3\n");
        for t in &self.tets {
            let _ = writeln!(s, "{},{},{},{}", t[0], t[1], t[2], t[3]);
        }
        let f = dir.join("tets.csv");
        std::fs::write(&f, s).map_err(|e| io_err(&f, e))?;
        Ok(())
    }
}

fn io_err(f: &Path, e: std::io::Error) -> MeshError {
    MeshError::Io {
        file: f.display().to_string(),
        source: e,
    }
}

fn read_table(path: &Path, header: &[&str]) -> Result<Vec<(usize, Vec<String>)>, MeshError> {
    let file = path.display().to_string();
    let text = crate::io::bounded::read_to_string(path, crate::io::bounded::Limit::Mesh)
        .map_err(|e| io_err(path, e.into()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, h)) = lines.next() else {
        return Err(MeshError::Parse {
            file,
            line: 1,
            reason: "empty file".into(),
        });
    };
    let got: Vec<&str> = h.split(',').map(str::trim).collect();
    if got != header {
        return Err(MeshError::Parse {
            file,
            line: 1,
            reason: format!(
                "header must be `{}`, found `{}`",
                header.join(","),
                h.trim()
            ),
        });
    }
    let mut rows = Vec::new();
    for (ln, l) in lines {
        let cells: Vec<String> = l.split(',').map(|c| c.trim().to_string()).collect();
        if cells.len() != header.len() {
            return Err(MeshError::Parse {
                file,
                line: ln + 1,
                reason: format!("expected {} fields, found {}", header.len(), cells.len()),
            });
        }
        rows.push((ln + 1, cells));
    }
    Ok(rows)
}

fn parse<T: std::str::FromStr>(
    file: &Path,
    line: usize,
    col: &str,
    s: &str,
) -> Result<T, MeshError> {
    s.parse().map_err(|_| MeshError::Parse {
        file: file.display().to_string(),
        line,
        reason: format!("field `{col}`: cannot parse `{s}`"),
    })
}

fn read_nodes(path: &Path) -> Result<Vec<Node>, MeshError> {
    let h = ["id", "x", "y", "z", "diameter", "is_boundary"];
    let rows = read_table(path, &h)?;
    let mut nodes = Vec::with_capacity(rows.len());
    for (ln, r) in rows {
        let id: usize = parse(path, ln, "id", &r[0])?;
        if id != nodes.len() {
            return Err(MeshError::Parse {
                file: path.display().to_string(),
                line: ln,
                reason: format!(
                    "ids must be consecutive from 0: expected {}, found {id}",
                    nodes.len()
                ),
            });
        }
        let x = [
            parse(path, ln, "x", &r[1])?,
            parse(path, ln, "y", &r[2])?,
            parse(path, ln, "z", &r[3])?,
        ];
        let diameter = parse(path, ln, "diameter", &r[4])?;
        let is_boundary = match r[5].as_str() {
            "1" | "true" => true,
            "0" | "false" => false,
            s => {
                return Err(MeshError::Parse {
                    file: path.display().to_string(),
                    line: ln,
                    reason: format!("field `is_boundary`: expected 0/1/true/false, found `{s}`"),
                });
            }
        };
        nodes.push(Node {
            x,
            diameter,
            is_boundary,
        });
    }
    Ok(nodes)
}

fn read_tets(path: &Path) -> Result<Vec<(usize, [u32; 4])>, MeshError> {
    let h = ["n0", "n1", "n2", "n3"];
    let rows = read_table(path, &h)?;
    rows.into_iter()
        .map(|(ln, r)| {
            Ok((
                ln,
                [
                    parse(path, ln, "n0", &r[0])?,
                    parse(path, ln, "n1", &r[1])?,
                    parse(path, ln, "n2", &r[2])?,
                    parse(path, ln, "n3", &r[3])?,
                ],
            ))
        })
        .collect()
}
