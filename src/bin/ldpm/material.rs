//! `ldpm material`: drive one facet along a strain path and write its response (no mesh needed).
//!
//! ```text
//! ldpm material --law talk --params three_point_bending --length 5.0 --path path.csv --out out.csv
//! ```
//!
//! `path.csv`: header `eps_n,eps_m,eps_l` and optionally `eps_v`; one committed increment per row,
//! starting from the virgin state at zero strain. `out.csv`: the strains, `sigma_n,sigma_m,sigma_l`
//! (MPa), `eps_eff`, `sigma_eff`, `omega` (rad), `work` and `dissipated` (per unit facet area, N/mm),
//! `flags` (bit 1: tension–shear branch on its limit path, bit 2: compressive normal branch) and
//! `switched` (1 where a path flag switched at that increment).
//!
//! Inputs are read through [`ldpm::io::bounded`] (a path of `/dev/zero` is refused, not read
//! forever); `--length` must lie in the physical range of facet lengths
//! ([`ldpm::material::params::ranges::LENGTH`]); the output is written to a temporary file and
//! renamed, so a failing command leaves none. Bad input exits with 2.

use crate::InputError;
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use ldpm::material::point::{PointRecord, run_path};
use ldpm::material::spec::ParamsSource;
use ldpm::material::{FacetLaw, FacetStrain, LawName, LawVisitor, MaterialSpec};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum LawArg {
    /// The talk's law (spec Law B) with the continuity changes.
    Talk,
    /// Cusatis et al. 2011 (spec Law A).
    Cusatis2011,
    /// Linear elasticity.
    Elastic,
}

/// Drive one facet of a law along a strain path (material-point test).
#[derive(Debug, Args)]
pub struct MaterialArgs {
    /// Constitutive law.
    #[arg(long, value_enum)]
    law: LawArg,
    /// Built-in parameter set (talk: unconfined_compression, biaxial, tensile_splitting,
    /// three_point_bending; cusatis2011: chrono_benchmark, chrono_demo) or a TOML file of parameters.
    #[arg(long)]
    params: String,
    /// Element length l_e (mm).
    #[arg(long)]
    length: f64,
    /// Strain path CSV (header eps_n,eps_m,eps_l[,eps_v]; one committed increment per row).
    #[arg(long)]
    path: PathBuf,
    /// Output CSV.
    #[arg(long)]
    out: PathBuf,
    /// Material effects, comma separated (fracture, compression, friction); default: all.
    #[arg(long, value_delimiter = ',')]
    effects: Option<Vec<String>>,
    /// Width β of the transition curve (talk law only; default 0.1, 0 = kinked law).
    #[arg(long)]
    transition_width: Option<f64>,
}

fn bad(msg: String) -> anyhow::Error {
    anyhow::Error::new(InputError(msg))
}

pub fn run(args: &MaterialArgs) -> Result<()> {
    let law = match args.law {
        LawArg::Talk => LawName::Talk,
        LawArg::Cusatis2011 => LawName::Cusatis2011,
        LawArg::Elastic => LawName::Elastic,
    };
    ldpm::material::regularize::check_length(args.length)
        .map_err(|e| bad(format!("--length: {e}")))?;
    let params = if args.params.ends_with(".toml") || Path::new(&args.params).is_file() {
        let text = ldpm::io::bounded::read_to_string(
            Path::new(&args.params),
            ldpm::io::bounded::Limit::Scene,
        )
        .map_err(|e| bad(format!("--params {}: {e}", args.params)))?;
        let table: toml::Table =
            toml::from_str(&text).map_err(|e| bad(format!("--params {}: {e}", args.params)))?;
        ParamsSource::Inline(table)
    } else {
        ParamsSource::Builtin(args.params.clone())
    };
    let spec = MaterialSpec {
        law,
        params,
        effects: args.effects.clone(),
        transition_width: args.transition_width,
        limit_unloading: None,
        snap_back_chi: None,
    };
    let law_spec = spec
        .resolve()
        .map_err(|e| bad(format!("--params {}: {e}", args.params)))?;
    let path = read_path(&args.path)?;
    let records = law_spec
        .visit(Drive {
            length: args.length,
            path: &path,
        })
        .map_err(|e| bad(e.to_string()))?
        .map_err(|e| bad(format!("{}: {e}", args.path.display())))?;
    if args.out.is_dir() {
        return Err(bad(format!(
            "--out {}: is a directory, not a file",
            args.out.display()
        )));
    }
    write_out(&args.out, &records).with_context(|| format!("writing {}", args.out.display()))?;
    eprintln!(
        "ldpm material: {} ({}), l_e = {} mm, {} increments -> {}",
        law_spec.name().as_str(),
        law_spec.effects(),
        args.length,
        records.len(),
        args.out.display()
    );
    Ok(())
}

struct Drive<'a> {
    length: f64,
    path: &'a [FacetStrain<f64>],
}

impl LawVisitor for Drive<'_> {
    type Output = Result<Vec<PointRecord>, ldpm::MaterialError>;
    fn visit<L: FacetLaw + 'static>(self, law: L) -> Self::Output {
        run_path(&law, self.length, self.path)
    }
}

/// Read the strain path; errors name the file, the line and the column.
fn read_path(file: &Path) -> Result<Vec<FacetStrain<f64>>> {
    let name = file.display();
    let bytes = ldpm::io::bounded::read(file, ldpm::io::bounded::Limit::Path)
        .map_err(|e| bad(format!("--path {name}: {e}")))?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(bytes.as_slice());
    let header = rdr
        .headers()
        .map_err(|e| bad(format!("{name}: header: {e}")))?
        .clone();
    let mut cols = [None; 4];
    const NAMES: [&str; 4] = ["eps_n", "eps_m", "eps_l", "eps_v"];
    for (j, h) in header.iter().enumerate() {
        let Some(k) = NAMES.iter().position(|n| *n == h) else {
            return Err(bad(format!(
                "{name}: header: unknown column `{h}` (expected eps_n,eps_m,eps_l and optionally eps_v)"
            )));
        };
        if cols[k].is_some() {
            return Err(bad(format!("{name}: header: column `{h}` appears twice")));
        }
        cols[k] = Some(j);
    }
    for k in 0..3 {
        if cols[k].is_none() {
            return Err(bad(format!(
                "{name}: header: missing column `{}` (expected eps_n,eps_m,eps_l[,eps_v])",
                NAMES[k]
            )));
        }
    }
    let mut path = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| bad(format!("{name}: line {line}: {e}")))?;
        let mut v = [0.0; 4];
        for k in 0..4 {
            if let Some(j) = cols[k] {
                let s = rec.get(j).unwrap_or("");
                let x: f64 = s.parse().map_err(|_| {
                    bad(format!(
                        "{name}: line {line}: column {}: `{s}` is not a number",
                        NAMES[k]
                    ))
                })?;
                if !x.is_finite() {
                    return Err(bad(format!(
                        "{name}: line {line}: column {}: `{s}` is not finite",
                        NAMES[k]
                    )));
                }
                v[k] = x;
            }
        }
        path.push(FacetStrain {
            n: v[0],
            m: v[1],
            l: v[2],
            v: v[3],
        });
    }
    if path.is_empty() {
        return Err(bad(format!("{name}: no increments (empty path)")));
    }
    Ok(path)
}

/// Writes the records to a temporary file next to `file`, renamed over it at the end.
fn write_out(file: &Path, records: &[PointRecord]) -> Result<()> {
    let tmp = ldpm::io::atomic::AtomicFile::create(file)
        .map_err(|e| bad(format!("--out {}: {e}", file.display())))?;
    let mut w = csv::Writer::from_writer(tmp);
    w.write_record([
        "eps_n",
        "eps_m",
        "eps_l",
        "eps_v",
        "sigma_n",
        "sigma_m",
        "sigma_l",
        "eps_eff",
        "sigma_eff",
        "omega",
        "work",
        "dissipated",
        "flags",
        "switched",
    ])?;
    for r in records {
        let e = &r.strain;
        let vals = [
            e.n,
            e.m,
            e.l,
            e.v,
            r.stress[0],
            r.stress[1],
            r.stress[2],
            r.eps_eff,
            r.sigma_eff,
            r.omega,
            r.work,
            r.dissipated,
        ];
        let mut row: Vec<String> = vals.iter().map(|x| format!("{x:e}")).collect();
        row.push(r.flags.0.to_string());
        row.push(u8::from(r.switched).to_string());
        w.write_record(&row)?;
    }
    w.into_inner()
        .map_err(|e| anyhow::anyhow!("{}", e.error()))?
        .commit()?;
    Ok(())
}
