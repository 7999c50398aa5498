//! The files of a run (see [`super`]): `response.csv` rows, the VTU series, the plot and
//! `summary.json`, written the same way by the static and the explicit runs.

use super::fields::FacetFields;
use super::{RunError, Summary, io_err};
use crate::io::plot::{Panel, Series, write_plot};
use crate::io::response::ResponseWriter;
use crate::io::series::VtuSeries;
use crate::io::vtu::Encoding;
use crate::scene::build::Setup;
use crate::scene::tables::PlotKind;
use crate::tessellation::Tessellation;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Columns shared by every run, before the stepper's own ones.
pub fn measure_columns(setup: &Setup) -> Vec<String> {
    let l = &setup.tables.loading;
    let mut c: Vec<String> = ["increment", "lambda", "load", "control"]
        .map(String::from)
        .to_vec();
    if setup.cmod.is_some() {
        c.push("cmod".into());
    }
    if l.stress_per_load.is_some() {
        c.push("nominal_stress".into());
    }
    if l.strain_per_control.is_some() {
        c.push("nominal_strain".into());
    }
    c.extend(setup.reactions.iter().map(|m| m.name.clone()));
    c
}

/// Values of [`measure_columns`] at a state.
pub fn measure_values(
    setup: &Setup,
    increment: usize,
    lambda: f64,
    load: f64,
    control: f64,
    u_full: &[f64],
    f_full: &[f64],
) -> Vec<f64> {
    let l = &setup.tables.loading;
    let mut v = vec![increment as f64, lambda, load, control];
    if let Some(c) = &setup.cmod {
        v.push(c.eval(u_full));
    }
    if let Some(s) = l.stress_per_load {
        v.push(s * load);
    }
    if let Some(e) = l.strain_per_control {
        v.push(e * control);
    }
    v.extend(setup.reactions.iter().map(|m| m.eval(f_full)));
    v
}

/// The open outputs of a run.
pub struct Outputs {
    dir: PathBuf,
    response: ResponseWriter,
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
    series: Option<VtuSeries>,
    vtu_every: usize,
    snapshots: usize,
    pub seconds: f64,
}

impl Outputs {
    /// Creates `response.csv` (header) and, when asked, the VTU series.
    pub fn create(dir: &Path, columns: Vec<String>, setup: &Setup) -> Result<Self, RunError> {
        let t = Instant::now();
        let path = dir.join("response.csv");
        let names: Vec<&str> = columns.iter().map(String::as_str).collect();
        let response = ResponseWriter::create(&path, &names).map_err(io_err(&path))?;
        let o = &setup.scene.output;
        let series = if o.vtu_every > 0 {
            let enc = if o.vtu_ascii {
                Encoding::Ascii
            } else {
                Encoding::Base64
            };
            Some(VtuSeries::create(dir, enc).map_err(io_err(dir))?)
        } else {
            None
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            response,
            columns,
            rows: Vec::new(),
            series,
            vtu_every: o.vtu_every,
            snapshots: 0,
            seconds: t.elapsed().as_secs_f64(),
        })
    }

    /// Reopens the outputs of an interrupted run to continue after `rows` rows: `response.csv`
    /// keeps its header and first `rows` rows (later ones, and a torn last line, are cut), the
    /// rows are read back for the plot, and the VTU series continues with the steps its `.pvd`
    /// files list (later steps are replaced as the run writes them again).
    pub fn reopen(
        dir: &Path,
        columns: Vec<String>,
        setup: &Setup,
        rows: usize,
    ) -> Result<Self, RunError> {
        let t = Instant::now();
        let path = dir.join("response.csv");
        let names: Vec<&str> = columns.iter().map(String::as_str).collect();
        let response =
            ResponseWriter::append_keeping(&path, &names, rows).map_err(io_err(&path))?;
        let (_, mut kept) = crate::io::response::read_response(&path).map_err(io_err(&path))?;
        kept.truncate(rows);
        let o = &setup.scene.output;
        let series = if o.vtu_every > 0 {
            let enc = if o.vtu_ascii {
                Encoding::Ascii
            } else {
                Encoding::Base64
            };
            Some(VtuSeries::resume(dir, enc).map_err(io_err(dir))?)
        } else {
            None
        };
        let snapshots = series.as_ref().map_or(0, |s| s.len());
        Ok(Self {
            dir: dir.to_path_buf(),
            response,
            columns,
            rows: kept,
            series,
            vtu_every: o.vtu_every,
            snapshots,
            seconds: t.elapsed().as_secs_f64(),
        })
    }

    /// Rows written so far (those kept on reopening included).
    pub fn rows(&self) -> usize {
        self.rows.len()
    }

    /// The output directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Appends one row (flushed).
    pub fn row(&mut self, values: Vec<f64>) -> Result<(), RunError> {
        let t = Instant::now();
        let path = self.dir.join("response.csv");
        self.response.write_row(&values).map_err(io_err(&path))?;
        self.rows.push(values);
        self.seconds += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// Writes a VTU snapshot if `index` is due (every `vtu_every`), or when `force`.
    pub fn snapshot(
        &mut self,
        index: usize,
        time: f64,
        tess: &Tessellation,
        u_full: &[f64],
        fields: &FacetFields,
        force: bool,
    ) -> Result<(), RunError> {
        let Some(series) = &mut self.series else {
            return Ok(());
        };
        if !(force || index % self.vtu_every == 0) {
            return Ok(());
        }
        let t = Instant::now();
        series
            .write_step(index, time, tess, u_full, &fields.as_series())
            .map_err(io_err(&self.dir))?;
        self.snapshots += 1;
        self.seconds += t.elapsed().as_secs_f64();
        Ok(())
    }

    fn col(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// Writes the plot (when asked) and `summary.json`; fills `summary.files`.
    pub fn finish(&mut self, setup: &Setup, summary: &mut Summary) -> Result<(), RunError> {
        let t = Instant::now();
        let mut files = vec!["response.csv".to_string()];
        if self.snapshots > 0 {
            files.extend(["facets.pvd".to_string(), "nodes.pvd".to_string()]);
        }
        if setup.scene.output.plot && !self.rows.is_empty() {
            let (png, svg) = (self.dir.join("response.png"), self.dir.join("response.svg"));
            let load = self.col("load").unwrap_or_default();
            let control = self.col("control").unwrap_or_default();
            let stress = self.col("nominal_stress");
            let strain = self.col("nominal_strain");
            let cmod = self.col("cmod");
            let kind = setup
                .tables
                .loading
                .plot
                .unwrap_or(PlotKind::LoadDisplacement);
            let label = setup.scene.solver.stepper.name();
            let mut panels = Vec::new();
            match (kind, &stress, &strain) {
                (PlotKind::StressStrain, Some(s), Some(e)) => panels.push(Panel {
                    title: "Nominal stress–strain",
                    x_label: "Nominal strain (–)",
                    y_label: "Nominal stress (MPa)",
                    series: vec![Series { label, x: e, y: s }],
                }),
                (PlotKind::StressDisplacement, Some(s), _) => panels.push(Panel {
                    title: "Nominal stress",
                    x_label: "Control displacement (mm)",
                    y_label: "Nominal stress (MPa)",
                    series: vec![Series {
                        label,
                        x: &control,
                        y: s,
                    }],
                }),
                _ => {
                    panels.push(Panel {
                        title: "Load–displacement",
                        x_label: "Control displacement (mm)",
                        y_label: "Load (N)",
                        series: vec![Series {
                            label,
                            x: &control,
                            y: &load,
                        }],
                    });
                    if let Some(c) = &cmod {
                        panels.push(Panel {
                            title: "Load–CMOD",
                            x_label: "CMOD (mm)",
                            y_label: "Load (N)",
                            series: vec![Series {
                                label,
                                x: c,
                                y: &load,
                            }],
                        });
                    }
                }
            }
            write_plot(&png, &svg, &panels).map_err(|e| RunError::Io {
                path: png.clone(),
                source: std::io::Error::other(e.to_string()),
            })?;
            files.extend(["response.png".to_string(), "response.svg".to_string()]);
        }
        if super::checkpoint::path_in(&self.dir).is_file() {
            files.push(super::checkpoint::FILE.into());
        }
        files.push("summary.json".into());
        self.seconds += t.elapsed().as_secs_f64();
        summary.wall_seconds.output = self.seconds;
        summary.peak_rss_bytes = super::peak_rss_bytes();
        summary.files = files;
        write_summary(&self.dir, summary)
    }
}

/// Writes `summary.json` atomically.
pub fn write_summary(dir: &Path, summary: &Summary) -> Result<(), RunError> {
    let path = dir.join("summary.json");
    let text = serde_json::to_string_pretty(summary)
        .map_err(|e| io_err(&path)(std::io::Error::other(e)))?;
    crate::io::atomic::write_atomic(&path, text.as_bytes()).map_err(io_err(&path))
}
