//! The non-finite guard: a run stops at the first NaN or infinity and says where it arose.
//!
//! The cheap checks are the solvers' own: a static run checks the residual, the tangent values, the
//! reference load and every linear solve for finiteness (`SolveError::NonFinite`), an explicit run
//! checks the next displacements of every step (`DynamicsError::NonFinite`). When one fires, the
//! run does not cut back or go on: it locates the first non-finite quantity in the state the
//! failing evaluation read — in this order, the full displacement vector (node and component), the
//! committed facet histories (words of [`crate::material::Words`]), the facet strains and the facet
//! stresses of the law (facet, its tet and its two nodes) — and ends with status `failed`, the
//! place in the reason and in `summary.json`'s `non_finite` entry; every output up to the last
//! converged increment (explicit: the last output row) is kept.

use crate::material::FacetLaw;
use crate::material::words::all_finite;
use crate::model::Model;
use serde::Serialize;

/// Where a non-finite value arose.
#[derive(Clone, Debug, PartialEq, Serialize, thiserror::Error)]
#[error("{}", self.describe())]
pub struct NonFinite {
    /// The quantity the solver's check found non-finite (e.g. `residual`, `displacement`).
    pub what: String,
    /// The phase of the solve: `residual`, `tangent`, `linear solve`, `step`, ...
    pub phase: String,
    /// The increment being attempted (static, 1-based) or the step (explicit, 0-based).
    pub increment: usize,
    /// Whether `increment` counts explicit steps.
    pub explicit: bool,
    /// First node with a non-finite displacement or rotation, and its component (0..6).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub node: Option<(usize, usize)>,
    /// First facet with a non-finite history, strain or stress.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub facet: Option<usize>,
    /// The facet's tet and its two nodes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub facet_tet: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub facet_nodes: Option<(usize, usize)>,
    /// What was non-finite on that facet: `history`, `strain` or `stress`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub facet_quantity: Option<&'static str>,
}

const COMPONENTS: [&str; 6] = ["u_x", "u_y", "u_z", "θ_x", "θ_y", "θ_z"];

impl NonFinite {
    fn describe(&self) -> String {
        let at = if self.explicit {
            format!("step {}", self.increment)
        } else {
            format!("increment {}", self.increment)
        };
        let mut s = format!("non-finite {} ({} phase) at {at}", self.what, self.phase);
        if let (Some(k), Some(q)) = (self.facet, self.facet_quantity) {
            s.push_str(&format!(": first at facet {k}"));
            if let (Some(t), Some((i, j))) = (self.facet_tet, self.facet_nodes) {
                s.push_str(&format!(" (tet {t}, nodes {i}–{j})"));
            }
            s.push_str(&format!(", its {q}"));
        }
        if let Some((n, c)) = self.node {
            s.push_str(&format!("; first non-finite node: {n}, {}", COMPONENTS[c]));
        }
        if self.facet.is_none() && self.node.is_none() {
            s.push_str(
                "; every displacement, history, facet strain and stress is finite at that state \
                 (the value arose in a derivative or the linear algebra)",
            );
        }
        s
    }
}

/// Locates the first non-finite quantity of the state (`u_full`, `hist`) of `model`; fills
/// `node` and the facet fields of `nf`.
pub fn locate<L: FacetLaw>(
    model: &Model<L>,
    u_full: &[f64],
    hist: &[L::History],
    mut nf: NonFinite,
) -> NonFinite {
    if let Some(d) = u_full.iter().position(|x| !x.is_finite()) {
        nf.node = Some((d / 6, d % 6));
    }
    let mut scratch = Vec::new();
    let mut found = None;
    for k in 0..model.n_facets().min(hist.len()) {
        if !all_finite(&hist[k], &mut scratch) {
            found = Some((k, "history"));
            break;
        }
    }
    if found.is_none() && nf.node.is_none() {
        for k in 0..model.n_facets().min(hist.len()) {
            let e = model.facet_strain(k, u_full);
            if ![e.n, e.m, e.l, e.v].iter().all(|x| x.is_finite()) {
                found = Some((k, "strain"));
                break;
            }
            let s = model.law.stress(&model.consts[k], &e, &hist[k]);
            if !s.iter().all(|x| x.is_finite()) {
                found = Some((k, "stress"));
                break;
            }
        }
    }
    if let Some((k, q)) = found {
        let f = &model.tess.facets[k];
        nf.facet = Some(k);
        nf.facet_tet = Some(f.tet as usize);
        nf.facet_nodes = Some((f.i as usize, f.j as usize));
        nf.facet_quantity = Some(q);
    }
    nf
}

/// The phase a static solver's non-finite check belongs to, from the quantity it names.
pub fn static_phase(what: &str) -> &'static str {
    match what {
        "residual" | "committed residual" => "residual",
        "reference load" => "reference load",
        "Jacobian value" | "unknown" => "tangent",
        "matrix value" => "factorization",
        "right-hand side" | "solution" => "linear solve",
        "increment energy" => "dissipation constraint",
        _ => "solve",
    }
}
