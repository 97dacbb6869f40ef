//! Linear scenes as a user of a generic ODE library writes them: `dx = A x + B u + c` with
//! `A` a nalgebra matrix, dense (`DMatrix`) or sparse (CSR). The matrices are assembled at run
//! time from the analysed model (its Jacobian and constant term evaluated by the interpreter),
//! never from generated code. These are the baselines the generated code is measured against.

use crate::Scene;
use bgdsl::{StateKind, System};
use nalgebra::{DMatrix, DVector};
use nalgebra_sparse::{CooMatrix, CsrMatrix};

/// How `A` is stored.
#[derive(Clone, Debug)]
pub enum Storage {
    Dense(DMatrix<f64>),
    Csr(CsrMatrix<f64>),
}

/// A linear scene with `A`, `B`, `c` assembled at run time.
#[derive(Debug)]
pub struct LinearScene {
    scene: Scene,
    a: Storage,
    b: DMatrix<f64>,
    c: DVector<f64>,
}

impl LinearScene {
    /// Assembles `A` dense; `None` when the scene is not linear.
    pub fn dense(scene: Scene) -> Option<Self> {
        Self::assemble(scene, false)
    }

    /// Assembles `A` in compressed sparse rows; `None` when the scene is not linear.
    pub fn csr(scene: Scene) -> Option<Self> {
        Self::assemble(scene, true)
    }

    fn assemble(scene: Scene, sparse: bool) -> Option<Self> {
        if !scene.is_linear() || !scene.is_autonomous() {
            return None;
        }
        let (n, nu) = (scene.n_states(), scene.n_inputs());
        let zx = vec![0.0; n];
        let zu = vec![0.0; nu];
        let mut vals = vec![0.0; scene.jacobian_nnz()];
        scene.jacobian(0.0, &zx, &zu, &mut vals);
        let mut c = vec![0.0; n];
        scene.derivative(0.0, &zx, &zu, &mut c);
        // B column by column: f(0, 0, e_k) - c.
        let mut b = DMatrix::zeros(n, nu);
        let mut dx = vec![0.0; n];
        for k in 0..nu {
            let mut u = vec![0.0; nu];
            u[k] = 1.0;
            scene.derivative(0.0, &zx, &u, &mut dx);
            for i in 0..n {
                b[(i, k)] = dx[i] - c[i];
            }
        }
        let a = if sparse {
            let mut coo = CooMatrix::new(n, n);
            for ((&r, &col), &v) in scene
                .jacobian_rows()
                .iter()
                .zip(scene.jacobian_cols())
                .zip(&vals)
            {
                coo.push(r, col, v);
            }
            Storage::Csr(CsrMatrix::from(&coo))
        } else {
            let mut a = DMatrix::zeros(n, n);
            for ((&r, &col), &v) in scene
                .jacobian_rows()
                .iter()
                .zip(scene.jacobian_cols())
                .zip(&vals)
            {
                a[(r, col)] = v;
            }
            Storage::Dense(a)
        };
        Some(LinearScene {
            scene,
            a,
            b,
            c: DVector::from_vec(c),
        })
    }

    pub fn a(&self) -> &Storage {
        &self.a
    }

    /// `A` as a dense matrix (for analysis: eigenvalues, solves).
    pub fn a_dense(&self) -> DMatrix<f64> {
        match &self.a {
            Storage::Dense(a) => a.clone(),
            Storage::Csr(a) => DMatrix::from(a),
        }
    }

    /// The constant term `c = f(0, 0, 0)`.
    pub fn c(&self) -> &DVector<f64> {
        &self.c
    }

    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }
}

impl System for LinearScene {
    fn n_states(&self) -> usize {
        self.scene.n_states()
    }
    fn n_inputs(&self) -> usize {
        self.scene.n_inputs()
    }
    fn n_outputs(&self) -> usize {
        self.scene.n_outputs()
    }
    fn state_name(&self, i: usize) -> &str {
        self.scene.state_name(i)
    }
    fn state_kind(&self, i: usize) -> StateKind {
        self.scene.state_kind(i)
    }
    fn output_name(&self, i: usize) -> &str {
        self.scene.output_name(i)
    }
    fn initial_state(&self, x0: &mut [f64]) {
        self.scene.initial_state(x0)
    }
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let n = x.len();
        dx.copy_from_slice(self.c.as_slice());
        match &self.a {
            Storage::Dense(a) => {
                // dx = 1 * A x + 1 * dx
                let xv = nalgebra::DVectorView::from_slice(x, n);
                let mut out = nalgebra::DVectorViewMut::from_slice(dx, n);
                out.gemv(1.0, a, &xv, 1.0);
            }
            Storage::Csr(a) => {
                for (i, row) in a.row_iter().enumerate() {
                    let mut s = 0.0;
                    for (&j, &v) in row.col_indices().iter().zip(row.values()) {
                        s += v * x[j];
                    }
                    dx[i] += s;
                }
            }
        }
        if !u.is_empty() {
            for i in 0..n {
                for (k, &uk) in u.iter().enumerate() {
                    dx[i] += self.b[(i, k)] * uk;
                }
            }
        }
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        self.scene.outputs(t, x, u, y)
    }
    fn energy(&self, t: f64, x: &[f64], u: &[f64]) -> f64 {
        self.scene.energy(t, x, u)
    }
    fn jacobian_rows(&self) -> &[usize] {
        self.scene.jacobian_rows()
    }
    fn jacobian_cols(&self) -> &[usize] {
        self.scene.jacobian_cols()
    }
    fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], values: &mut [f64]) {
        let rows = self.scene.jacobian_rows();
        let cols = self.scene.jacobian_cols();
        match &self.a {
            Storage::Dense(a) => {
                for (v, (&r, &c)) in values.iter_mut().zip(rows.iter().zip(cols)) {
                    *v = a[(r, c)];
                }
            }
            Storage::Csr(a) => {
                for (v, (&r, &c)) in values.iter_mut().zip(rows.iter().zip(cols)) {
                    *v = a.get_entry(r, c).map_or(0.0, |e| e.into_value());
                }
            }
        }
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn is_autonomous(&self) -> bool {
        true
    }
    fn spectral_radius_bound(&self) -> Option<f64> {
        self.scene.spectral_radius_bound()
    }
}
