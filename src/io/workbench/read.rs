//! Parsing of the Workbench tables with errors located by file, line and column, and the index checks
//! that need no geometry (counts, id ranges, the tet-major facet order, consecutive particle ids).

use super::{FacetData, FacetRow, Kind, Lines, Particle, WorkbenchError, WorkbenchFiles, path_of};
use std::path::Path;

/// Column kinds of a table.
#[derive(Clone, Copy)]
enum Col {
    /// A finite real.
    Real(&'static str),
    /// A non-negative integer below 2³² (integral reals such as `3.0` are accepted).
    Index(&'static str),
}

impl Col {
    fn name(self) -> &'static str {
        match self {
            Col::Real(n) | Col::Index(n) => n,
        }
    }
}

/// A parsed row: its 1-based line and its values (indices as exact f64).
struct Row<'a> {
    line: usize,
    v: &'a [f64],
}

/// A parsed table: values row-major in one buffer (no allocation per row).
struct Table {
    file: String,
    ncols: usize,
    lines: Vec<usize>,
    values: Vec<f64>,
    /// Line after the last line of the file (for "missing rows" errors).
    end_line: usize,
}

impl Table {
    fn len(&self) -> usize {
        self.lines.len()
    }

    fn row(&self, i: usize) -> Option<Row<'_>> {
        let line = *self.lines.get(i)?;
        Some(Row {
            line,
            v: &self.values[i * self.ncols..(i + 1) * self.ncols],
        })
    }

    fn rows(&self) -> impl Iterator<Item = Row<'_>> {
        (0..self.len()).map(|i| self.row(i).expect("in range"))
    }
}

fn perr(file: &str, line: usize, column: usize, reason: String) -> WorkbenchError {
    WorkbenchError::Parse {
        file: file.to_string(),
        line,
        column,
        reason,
    }
}

fn read_table(
    path: &Path,
    cols: &[Col],
    other_layout: Option<(usize, &str)>,
) -> Result<Table, WorkbenchError> {
    let file = path.display().to_string();
    let text =
        crate::io::bounded::read_to_string(path, crate::io::bounded::Limit::Mesh).map_err(|e| {
            WorkbenchError::Io {
                file: file.clone(),
                source: e.into(),
            }
        })?;
    let ncols = cols.len();
    let mut lines = Vec::new();
    let mut values = Vec::new();
    let mut n_lines = 0;
    for (i, raw) in text.lines().enumerate() {
        n_lines = i + 1;
        let l = raw.trim();
        if l.is_empty() || l.starts_with("//") || l.starts_with('#') {
            continue;
        }
        let line = i + 1;
        let start = values.len();
        let mut n = 0;
        for tok in l.split_whitespace() {
            n += 1;
            if n > ncols {
                break;
            }
            let column = n;
            let col = cols[n - 1];
            let x: f64 = tok.parse().map_err(|_| {
                perr(
                    &file,
                    line,
                    column,
                    format!("`{}`: cannot parse `{tok}` as a number", col.name()),
                )
            })?;
            if !x.is_finite() {
                return Err(perr(
                    &file,
                    line,
                    column,
                    format!("`{}` = {tok} is not finite", col.name()),
                ));
            }
            if let Col::Index(name) = col
                && !(x >= 0.0 && x.fract() == 0.0 && x < 4_294_967_296.0)
            {
                return Err(perr(
                    &file,
                    line,
                    column,
                    format!("`{name}` = {tok} must be a non-negative integer id"),
                ));
            }
            values.push(x);
        }
        if n != ncols {
            let found = l.split_whitespace().count();
            if let Some((m, what)) = other_layout
                && found == m
            {
                return Err(perr(
                    &file,
                    line,
                    1,
                    format!("{m} columns: {what} is not supported; expected {ncols}"),
                ));
            }
            return Err(perr(
                &file,
                line,
                found.min(ncols) + 1,
                format!(
                    "expected {ncols} columns ({}), found {found}",
                    cols.iter().map(|c| c.name()).collect::<Vec<_>>().join(" "),
                ),
            ));
        }
        debug_assert_eq!(values.len(), start + ncols);
        lines.push(line);
    }
    Ok(Table {
        file,
        ncols,
        lines,
        values,
        end_line: n_lines + 1,
    })
}

const XYZ: [Col; 3] = [Col::Real("x"), Col::Real("y"), Col::Real("z")];
const TET: [Col; 4] = [
    Col::Index("n1"),
    Col::Index("n2"),
    Col::Index("n3"),
    Col::Index("n4"),
];
const PARTICLE: [Col; 5] = [
    Col::Index("n"),
    Col::Real("x"),
    Col::Real("y"),
    Col::Real("z"),
    Col::Real("d"),
];
const FACET: [Col; 19] = [
    Col::Index("Tet"),
    Col::Index("IDx"),
    Col::Index("IDy"),
    Col::Index("IDz"),
    Col::Real("Vol"),
    Col::Real("pArea"),
    Col::Real("cx"),
    Col::Real("cy"),
    Col::Real("cz"),
    Col::Real("px"),
    Col::Real("py"),
    Col::Real("pz"),
    Col::Real("qx"),
    Col::Real("qy"),
    Col::Real("qz"),
    Col::Real("sx"),
    Col::Real("sy"),
    Col::Real("sz"),
    Col::Index("mF"),
];

/// Reads the family `prefix` = `DIR/name`: `-data-nodes.dat`, `-data-tets.dat`,
/// `-data-particles.dat` and, if present, `-data-facets.dat` with `-data-facetsVertices.dat` (both or
/// neither). Checks the column counts, that every value is a finite number, the id ranges, the counts
/// (one particle row per node, 12 facet rows per tet), consecutive particle ids, facet rows in tet
/// order, and positive diameters and areas.
pub fn read(prefix: &Path) -> Result<WorkbenchFiles, WorkbenchError> {
    let p = |k| path_of(prefix, k);
    let nodes_t = read_table(&p(Kind::Nodes), &XYZ, None)?;
    if nodes_t.len() == 0 {
        return Err(perr(
            &nodes_t.file,
            nodes_t.end_line,
            1,
            "no node rows".into(),
        ));
    }
    let nn = nodes_t.len();
    let nodes: Vec<[f64; 3]> = nodes_t.rows().map(|r| [r.v[0], r.v[1], r.v[2]]).collect();

    let tets_t = read_table(&p(Kind::Tets), &TET, None)?;
    if tets_t.len() == 0 {
        return Err(perr(&tets_t.file, tets_t.end_line, 1, "no tet rows".into()));
    }
    let mut tets = Vec::with_capacity(tets_t.len());
    for r in tets_t.rows() {
        let t: [u32; 4] = std::array::from_fn(|c| r.v[c] as u32);
        for c in 0..4 {
            if t[c] as usize >= nn {
                return Err(perr(
                    &tets_t.file,
                    r.line,
                    c + 1,
                    format!(
                        "node id {} out of range: {} has {nn} nodes",
                        t[c], nodes_t.file
                    ),
                ));
            }
            if t[..c].contains(&t[c]) {
                return Err(perr(
                    &tets_t.file,
                    r.line,
                    c + 1,
                    format!("node id {} repeated in the tet", t[c]),
                ));
            }
        }
        tets.push(t);
    }

    let part_t = read_table(
        &p(Kind::Particles),
        &PARTICLE,
        Some((4, "a particle row without the id column `n`")),
    )?;
    let mut particles = Vec::with_capacity(nn);
    for (i, r) in part_t.rows().enumerate() {
        if r.v[0] as usize != i {
            return Err(perr(
                &part_t.file,
                r.line,
                1,
                format!(
                    "particle ids must run 0, 1, …: expected {i}, found {}",
                    r.v[0]
                ),
            ));
        }
        if r.v[4] < 0.0 {
            return Err(perr(
                &part_t.file,
                r.line,
                5,
                format!("diameter `d` = {} must be ≥ 0", r.v[4]),
            ));
        }
        particles.push(Particle {
            x: [r.v[1], r.v[2], r.v[3]],
            diameter: r.v[4],
        });
    }
    if particles.len() != nn {
        let line = part_t.row(nn).map_or(part_t.end_line, |r| r.line);
        return Err(perr(
            &part_t.file,
            line,
            1,
            format!(
                "{} particle rows for {nn} nodes in {}: one row per node expected",
                particles.len(),
                nodes_t.file
            ),
        ));
    }

    let (fp, vp) = (p(Kind::Facets), p(Kind::FacetVertices));
    let facets = match (fp.exists(), vp.exists()) {
        (false, false) => None,
        (true, true) => Some(read_facets(&fp, &vp, tets.len())?),
        (true, false) | (false, true) => {
            let (there, missing) = if fp.exists() { (&fp, &vp) } else { (&vp, &fp) };
            return Err(perr(
                &there.display().to_string(),
                1,
                1,
                format!(
                    "needs its companion {}, which is missing",
                    missing.display()
                ),
            ));
        }
    };
    let (facets, facet_lines) = match facets {
        Some((d, l)) => (Some(d), l),
        None => (None, Vec::new()),
    };
    Ok(WorkbenchFiles {
        prefix: prefix.to_path_buf(),
        nodes,
        tets,
        particles,
        facets,
        lines: Lines {
            nodes: nodes_t.lines.clone(),
            tets: tets_t.lines.clone(),
            particles: part_t.lines.clone(),
            facets: facet_lines,
        },
    })
}

fn read_facets(
    fp: &Path,
    vp: &Path,
    n_tets: usize,
) -> Result<(FacetData, Vec<usize>), WorkbenchError> {
    let vt = read_table(vp, &XYZ, None)?;
    let vertices: Vec<[f64; 3]> = vt.rows().map(|r| [r.v[0], r.v[1], r.v[2]]).collect();
    let ft = read_table(
        fp,
        &FACET,
        Some((24, "the edge-ordered facet layout (`Edge Tet … pAreaT …`)")),
    )?;
    let mut rows = Vec::with_capacity(ft.len());
    for (k, r) in ft.rows().enumerate() {
        let tet = r.v[0] as usize;
        if tet >= n_tets {
            return Err(perr(
                &ft.file,
                r.line,
                1,
                format!("tet id {tet} out of range: the tet file has {n_tets} tets"),
            ));
        }
        if tet != k / 12 {
            return Err(perr(
                &ft.file,
                r.line,
                1,
                format!(
                    "facet row {k} belongs to tet {}, found tet id {tet}: 12 rows per tet in tet order expected",
                    k / 12
                ),
            ));
        }
        let ids: [u32; 3] = std::array::from_fn(|c| r.v[1 + c] as u32);
        for c in 0..3 {
            if ids[c] as usize >= vertices.len() {
                return Err(perr(
                    &ft.file,
                    r.line,
                    2 + c,
                    format!(
                        "vertex row {} out of range: {} has {} rows",
                        ids[c],
                        vt.file,
                        vertices.len()
                    ),
                ));
            }
        }
        if !(r.v[5] > 0.0) {
            return Err(perr(
                &ft.file,
                r.line,
                6,
                format!("projected area `pArea` = {} must be > 0", r.v[5]),
            ));
        }
        if r.v[4] < 0.0 {
            return Err(perr(
                &ft.file,
                r.line,
                5,
                format!("volume `Vol` = {} must be ≥ 0", r.v[4]),
            ));
        }
        let f3 = |c: usize| [r.v[c], r.v[c + 1], r.v[c + 2]];
        rows.push(FacetRow {
            tet: tet as u32,
            vertices: ids,
            volume: r.v[4],
            area: r.v[5],
            centroid: f3(6),
            frame: [f3(9), f3(12), f3(15)],
            material: r.v[18] as u32,
        });
    }
    if rows.len() != 12 * n_tets {
        return Err(perr(
            &ft.file,
            ft.end_line,
            1,
            format!(
                "{} facet rows for {n_tets} tets: 12 rows per tet expected ({})",
                rows.len(),
                12 * n_tets
            ),
        ));
    }
    let lines = ft.lines;
    Ok((FacetData { rows, vertices }, lines))
}
