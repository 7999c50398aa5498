//! A one-dimensional network of linear bars and softening springs ("facets") as a
//! [`StaticProblem`] with a dense tangent: the mesh-free test bed of the static solvers.
//!
//! Node displacements $x_i$ (one DOF per node); element $e=(i,j)$ has the opening $\delta=x_j-x_i$ and
//! the force $f_e(\delta)$ pulling $j$ back ($+f$ on $j$, $-f$ on $i$ in $f_{int}$). Constraints per node:
//! free, fixed ($x=\bar x$) or prescribed ($x=\bar x+\lambda\hat x$); loads $\lambda q$ on free nodes.
//! $R=f_{int,f}-\lambda q$, $K_T=\partial f_{int,f}/\partial x_f$, $\hat q=q-K_{fp}\hat x_p$ from the assembled
//! full tangent.

use ldpm::solve::{DeterminantSign, Measures, SolveError, StaticProblem};

/// A 1-D force law with committed history and the adaptive path switch at commits.
pub trait SpringLaw {
    type H: Copy + PartialEq + std::fmt::Debug;
    fn initial(&self) -> Self::H;
    /// Force and its derivative at opening `d`, at the committed history (frozen flags).
    fn force(&self, d: f64, h: &Self::H) -> (f64, f64);
    /// History after a converged opening `d`; `true` if the branch flag switched.
    fn update(&self, d: f64, h: &Self::H) -> (Self::H, bool);
    /// The committed history `h` with the branch flag of `trial` (path switch option B).
    fn with_flags_of(&self, h: &Self::H, trial: &Self::H) -> Self::H;
}

/// A linear bar (no history).
#[derive(Clone, Copy, Debug)]
pub struct Bar(pub f64);

/// Element kinds of a chain: a bar or a spring with law index.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    Bar(f64),
    Spring(usize),
}

/// Node constraint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bc {
    Free,
    Fixed(f64),
    Prescribed { value: f64, pattern: f64 },
}

/// Dense LU with partial pivoting, reporting the determinant sign and negative pivots.
#[derive(Clone, Debug, Default)]
pub struct DenseLu {
    n: usize,
    lu: Vec<f64>,
    perm: Vec<usize>,
    y: Vec<f64>,
    pub det: Option<DeterminantSign>,
}

impl DenseLu {
    pub fn new(n: usize) -> Self {
        Self {
            n,
            lu: vec![0.0; n * n],
            perm: (0..n).collect(),
            y: vec![0.0; n],
            det: None,
        }
    }

    /// Factorizes the row-major `a`.
    pub fn factorize(&mut self, a: &[f64]) -> Result<(), SolveError> {
        let n = self.n;
        self.lu.copy_from_slice(a);
        self.det = None;
        let amax = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut parity = 1i8;
        let mut neg = 0;
        for (i, p) in self.perm.iter_mut().enumerate() {
            *p = i;
        }
        for k in 0..n {
            let mut piv = k;
            for i in k + 1..n {
                if self.lu[i * n + k].abs() > self.lu[piv * n + k].abs() {
                    piv = i;
                }
            }
            if self.lu[piv * n + k].abs() <= 1e-14 * amax.max(f64::MIN_POSITIVE) {
                return Err(SolveError::singular(format!("zero pivot at step {k}")));
            }
            if piv != k {
                for j in 0..n {
                    self.lu.swap(k * n + j, piv * n + j);
                }
                self.perm.swap(k, piv);
                parity = -parity;
            }
            let d = self.lu[k * n + k];
            if d < 0.0 {
                neg += 1;
            }
            for i in k + 1..n {
                let l = self.lu[i * n + k] / d;
                self.lu[i * n + k] = l;
                for j in k + 1..n {
                    self.lu[i * n + j] -= l * self.lu[k * n + j];
                }
            }
        }
        let sign = if neg % 2 == 0 { parity } else { -parity };
        self.det = Some(DeterminantSign {
            sign,
            negative_pivots: Some(neg),
        });
        Ok(())
    }

    pub fn solve(&mut self, b: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            self.y[i] = b[self.perm[i]];
        }
        for i in 0..n {
            for j in 0..i {
                self.y[i] -= self.lu[i * n + j] * self.y[j];
            }
        }
        for i in (0..n).rev() {
            for j in i + 1..n {
                self.y[i] -= self.lu[i * n + j] * self.y[j];
            }
            self.y[i] /= self.lu[i * n + i];
        }
        b.copy_from_slice(&self.y);
    }
}

/// The chain problem.
pub struct Chain<L: SpringLaw> {
    pub laws: Vec<L>,
    pub elements: Vec<(usize, usize, Kind)>,
    pub bcs: Vec<Bc>,
    /// Load on each node (applied only on free nodes).
    pub load: Vec<f64>,
    /// Node whose displacement is the control measure.
    pub control: usize,
    pub hist: Vec<L::H>,
    unknown: Vec<Option<usize>>,
    n: usize,
    x: Vec<f64>,
    f: Vec<f64>,
    kfull: Vec<f64>,
    k: Vec<f64>,
    qhat: Vec<f64>,
    q: Vec<f64>,
    w: Vec<f64>,
    lu: DenseLu,
    /// History writes so far (commits, and flag adoptions that changed something).
    pub commits: usize,
}

impl<L: SpringLaw> Chain<L> {
    pub fn new(
        n_nodes: usize,
        elements: Vec<(usize, usize, Kind)>,
        laws: Vec<L>,
        bcs: Vec<Bc>,
        load: Vec<f64>,
        control: usize,
    ) -> Self {
        assert_eq!(bcs.len(), n_nodes);
        let mut unknown = vec![None; n_nodes];
        let mut n = 0;
        for i in 0..n_nodes {
            if bcs[i] == Bc::Free {
                unknown[i] = Some(n);
                n += 1;
            }
        }
        let q = (0..n_nodes)
            .filter(|&i| unknown[i].is_some())
            .map(|i| load[i])
            .collect();
        let hist = laws.iter().map(|l| l.initial()).collect();
        Self {
            hist,
            laws,
            elements,
            bcs,
            load,
            control,
            unknown,
            n,
            x: vec![0.0; n_nodes],
            f: vec![0.0; n_nodes],
            kfull: vec![0.0; n_nodes * n_nodes],
            k: vec![0.0; n * n],
            qhat: vec![0.0; n],
            q,
            w: vec![1.0; n],
            lu: DenseLu::new(n),
            commits: 0,
        }
    }

    /// Node displacements at unknowns `u` and load factor `lambda`.
    pub fn expand(&mut self, u: &[f64], lambda: f64) {
        for i in 0..self.bcs.len() {
            self.x[i] = match self.bcs[i] {
                Bc::Free => u[self.unknown[i].unwrap()],
                Bc::Fixed(v) => v,
                Bc::Prescribed { value, pattern } => value + lambda * pattern,
            };
        }
    }

    /// Node displacements of the last evaluation.
    pub fn nodes(&self) -> &[f64] {
        &self.x
    }

    /// Unknown index of a node.
    pub fn unknown_of(&self, node: usize) -> Option<usize> {
        self.unknown[node]
    }

    fn element_force(&self, e: usize, d: f64) -> (f64, f64) {
        match self.elements[e].2 {
            Kind::Bar(k) => (k * d, k),
            Kind::Spring(l) => self.laws[l].force(d, &self.hist[l]),
        }
    }

    fn forces(&mut self, with_tangent: bool) {
        let nn = self.bcs.len();
        self.f.iter_mut().for_each(|v| *v = 0.0);
        if with_tangent {
            self.kfull.iter_mut().for_each(|v| *v = 0.0);
        }
        for e in 0..self.elements.len() {
            let (i, j, _) = self.elements[e];
            let (f, df) = self.element_force(e, self.x[j] - self.x[i]);
            self.f[j] += f;
            self.f[i] -= f;
            if with_tangent {
                self.kfull[j * nn + j] += df;
                self.kfull[i * nn + i] += df;
                self.kfull[i * nn + j] -= df;
                self.kfull[j * nn + i] -= df;
            }
        }
    }
}

impl<L: SpringLaw> StaticProblem for Chain<L> {
    type Snapshot = Vec<L::H>;

    fn n_unknowns(&self) -> usize {
        self.n
    }

    fn residual_into(&mut self, u: &[f64], lambda: f64, out: &mut [f64]) -> Result<(), SolveError> {
        self.expand(u, lambda);
        self.forces(false);
        for i in 0..self.bcs.len() {
            if let Some(r) = self.unknown[i] {
                out[r] = self.f[i] - lambda * self.load[i];
            }
        }
        Ok(())
    }

    fn reaction_norm(&self) -> f64 {
        (0..self.bcs.len())
            .filter(|&i| self.unknown[i].is_none())
            .map(|i| self.f[i] * self.f[i])
            .sum::<f64>()
            .sqrt()
    }

    fn assemble(&mut self, u: &[f64], lambda: f64) -> Result<(), SolveError> {
        self.expand(u, lambda);
        self.forces(true);
        let nn = self.bcs.len();
        for a in 0..nn {
            let Some(ra) = self.unknown[a] else { continue };
            let mut qh = self.load[a];
            for b in 0..nn {
                match (self.unknown[b], self.bcs[b]) {
                    (Some(rb), _) => self.k[ra * self.n + rb] = self.kfull[a * nn + b],
                    (None, Bc::Prescribed { pattern, .. }) => {
                        qh -= self.kfull[a * nn + b] * pattern
                    }
                    _ => {}
                }
            }
            self.qhat[ra] = qh;
        }
        Ok(())
    }

    fn factorize(&mut self) -> Result<(), SolveError> {
        self.lu.factorize(&self.k)
    }

    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), SolveError> {
        self.lu.solve(rhs);
        Ok(())
    }

    fn reference_load(&self) -> &[f64] {
        &self.qhat
    }

    fn load_pattern(&self) -> &[f64] {
        &self.q
    }

    fn weights(&self) -> &[f64] {
        &self.w
    }

    fn determinant_sign(&self) -> Option<DeterminantSign> {
        self.lu.det
    }

    fn measures(&self) -> Measures {
        // Load: the force on the loaded node(s) — the reaction of a prescribed node with a pattern,
        // or the applied force for force loading.
        let mut load = 0.0;
        for i in 0..self.bcs.len() {
            match self.bcs[i] {
                Bc::Prescribed { pattern, .. } if pattern != 0.0 => {
                    load += self.f[i] * pattern.signum()
                }
                Bc::Free => load += self.f[i] * self.load[i].signum(),
                _ => {}
            }
        }
        Measures {
            load,
            control: self.x[self.control],
        }
    }

    fn reactions_into(&self, out: &mut Vec<f64>) {
        out.clear();
        for i in 0..self.bcs.len() {
            if self.unknown[i].is_none() {
                out.push(self.f[i]);
            }
        }
    }

    fn commit(&mut self, u: &[f64], lambda: f64) -> Result<usize, SolveError> {
        self.expand(u, lambda);
        let mut switched = 0;
        for e in 0..self.elements.len() {
            let (i, j, kind) = self.elements[e];
            if let Kind::Spring(l) = kind {
                let (h, s) = self.laws[l].update(self.x[j] - self.x[i], &self.hist[l]);
                self.hist[l] = h;
                switched += s as usize;
            }
        }
        self.commits += 1;
        Ok(switched)
    }

    fn adopt_flags(&mut self, u: &[f64], lambda: f64) -> Result<usize, SolveError> {
        self.expand(u, lambda);
        let mut switched = 0;
        for e in 0..self.elements.len() {
            let (i, j, kind) = self.elements[e];
            if let Kind::Spring(l) = kind {
                let (h, s) = self.laws[l].update(self.x[j] - self.x[i], &self.hist[l]);
                if s {
                    self.hist[l] = self.laws[l].with_flags_of(&self.hist[l], &h);
                    switched += 1;
                }
            }
        }
        if switched > 0 {
            self.commits += 1;
        }
        Ok(switched)
    }

    fn new_snapshot(&self) -> Self::Snapshot {
        self.hist.clone()
    }

    fn save(&self, snap: &mut Self::Snapshot) {
        snap.clone_from(&self.hist);
    }

    fn restore(&mut self, snap: &Self::Snapshot) {
        self.hist.clone_from(snap);
    }
}
