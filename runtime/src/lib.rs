//! The run-time twin: the same model text, loaded and analysed at run time through the
//! compiler's front end, evaluated by interpreting the expression DAG. It never calls
//! emission, so agreement tests between the twin and generated code check the emitter.
//!
//! # Example
//!
//! ```
//! use bgdsl::System;
//! let text = "model decay { param c = 2.0; Sf src = 0.0; 0 j; C cap = c; R res = 0.5;
//!             bond src -> j; bond j -> cap; bond j -> res; init cap.q = 1.0; output cap.e; }";
//! let model = bgdsl_runtime::RuntimeModel::from_text(text).unwrap();
//! let scene = model.scene("nominal").unwrap();
//! let mut dx = [0.0];
//! scene.derivative(0.0, &[1.0], &[], &mut dx);
//! // dq/dt = -e / R = -(q / C) / R = -1
//! assert!((dx[0] + 1.0).abs() < 1e-15);
//! ```

pub mod linear;
mod tape;

pub use linear::LinearScene;

use bgdsl::{StateKind, System};
use bgdsl_codegen::diagnostic::{Diagnostics, SourceFile};
use bgdsl_codegen::equations::{self, SceneEquations};
use std::cell::RefCell;
use tape::Tape;

/// A model loaded at run time.
#[derive(Clone, Debug)]
pub struct RuntimeModel {
    compiled: bgdsl_codegen::Compiled,
    hash: u64,
}

/// A model file that could not be loaded: every error rendered as `FILE:LINE:COL: message`.
#[derive(Clone, Debug)]
pub struct LoadError {
    pub rendered: String,
    pub diagnostics: Diagnostics,
}

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.rendered.trim_end())
    }
}

impl std::error::Error for LoadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        (!self.diagnostics.is_empty()).then_some(&self.diagnostics as _)
    }
}

/// The diagnostics behind the rendering, e.g. for `SourceFile::render` under another name.
impl AsRef<Diagnostics> for LoadError {
    fn as_ref(&self) -> &Diagnostics {
        &self.diagnostics
    }
}

impl LoadError {
    /// The errors of a model text, rendered under the name `label`.
    pub fn from_diagnostics(label: &str, text: &str, diagnostics: Diagnostics) -> Self {
        LoadError {
            rendered: SourceFile::new(label, text).render(&diagnostics),
            diagnostics,
        }
    }
}

impl RuntimeModel {
    /// Analyses a model text; errors are rendered under the name `<text>`.
    pub fn from_text(text: &str) -> Result<Self, LoadError> {
        Self::from_named_text("<text>", text)
    }

    /// Analyses a model text; errors name it as `label`.
    pub fn from_named_text(label: &str, text: &str) -> Result<Self, LoadError> {
        match bgdsl_codegen::compile_text(text) {
            Ok(compiled) => Ok(RuntimeModel {
                compiled,
                hash: bgdsl_codegen::content_hash(text),
            }),
            Err(d) => Err(LoadError::from_diagnostics(label, text, d)),
        }
    }

    /// Loads a model file; errors name the file as `label`.
    pub fn load(path: &std::path::Path) -> Result<Self, LoadError> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| LoadError {
            rendered: format!("{label}: error: cannot read the model file: {e}"),
            diagnostics: Diagnostics::default(),
        })?;
        Self::from_named_text(&label, &text)
    }

    pub fn name(&self) -> &str {
        &self.compiled.model.name
    }

    /// FNV-1a hash of the text, as compiled into generated code.
    pub fn content_hash(&self) -> u64 {
        self.hash
    }

    pub fn scene_names(&self) -> Vec<&str> {
        self.compiled
            .scenes
            .iter()
            .map(|s| s.scene.as_str())
            .collect()
    }

    pub fn compiled(&self) -> &bgdsl_codegen::Compiled {
        &self.compiled
    }

    /// A scene ready to evaluate.
    pub fn scene(&self, name: &str) -> Option<Scene> {
        self.compiled.scene(name).map(|s| Scene::new(s.clone()))
    }
}

/// One scene evaluated by interpretation. Implements [`System`].
#[derive(Debug)]
pub struct Scene {
    eq: SceneEquations,
    derivative: Tape,
    outputs: Tape,
    energy: Tape,
    powers: Tape,
    jacobian: Tape,
    /// `∂f/∂t`, for a non-autonomous scene.
    time_derivative: Option<Tape>,
    /// The admissibility constraints `g_k > 0`, for a scene that has any.
    constraints: Option<Tape>,
    rows: Vec<usize>,
    cols: Vec<usize>,
    scratch: RefCell<Vec<f64>>,
}

impl Scene {
    pub fn new(eq: SceneEquations) -> Self {
        let outs: Vec<_> = eq.outputs.iter().map(|o| o.value).collect();
        let jac: Vec<_> = eq.jacobian.iter().map(|j| j.value).collect();
        Scene {
            derivative: Tape::new(&eq.dag, &eq.derivative),
            outputs: Tape::new(&eq.dag, &outs),
            energy: Tape::new(&eq.dag, &[eq.energy]),
            powers: Tape::new(&eq.dag, &[eq.source_power, eq.dissipation]),
            jacobian: Tape::new(&eq.dag, &jac),
            time_derivative: (!eq.autonomous).then(|| Tape::new(&eq.dag, &eq.time_derivative)),
            constraints: (!eq.constraints.is_empty()).then(|| {
                let g: Vec<_> = eq.constraints.iter().map(|c| c.value).collect();
                Tape::new(&eq.dag, &g)
            }),
            rows: eq.jacobian.iter().map(|j| j.row).collect(),
            cols: eq.jacobian.iter().map(|j| j.col).collect(),
            scratch: RefCell::new(Vec::new()),
            eq,
        }
    }

    pub fn name(&self) -> &str {
        &self.eq.scene
    }

    pub fn equations(&self) -> &SceneEquations {
        &self.eq
    }

    /// Power delivered by the sources and power dissipated by the resistors.
    pub fn powers(&self, t: f64, x: &[f64], u: &[f64]) -> (f64, f64) {
        let mut out = [0.0; 2];
        self.powers
            .eval(t, x, u, &mut self.scratch.borrow_mut(), &mut out);
        (out[0], out[1])
    }

    pub fn horizon(&self) -> Option<f64> {
        self.eq.horizon
    }

    pub fn sample(&self) -> Option<f64> {
        self.eq.sample
    }

    pub fn input_name(&self, k: usize) -> &str {
        &self.eq.inputs[k].name
    }

    /// The admissibility constraints' values `g_k(t, x, u)` (each required `> 0`), in the
    /// order of [`System::constraint_name`].
    pub fn constraint_values(&self, t: f64, x: &[f64], u: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; self.eq.constraints.len()];
        if let Some(tape) = &self.constraints {
            tape.eval(t, x, u, &mut self.scratch.borrow_mut(), &mut g);
        }
        g
    }
}

impl System for Scene {
    fn n_states(&self) -> usize {
        self.eq.states.len()
    }
    fn n_inputs(&self) -> usize {
        self.eq.inputs.len()
    }
    fn n_outputs(&self) -> usize {
        self.eq.outputs.len()
    }
    fn state_name(&self, i: usize) -> &str {
        &self.eq.states[i].name
    }
    fn state_kind(&self, i: usize) -> StateKind {
        match self.eq.states[i].kind {
            equations::StateKind::Displacement => StateKind::Displacement,
            equations::StateKind::Momentum => StateKind::Momentum,
        }
    }
    fn output_name(&self, i: usize) -> &str {
        &self.eq.outputs[i].name
    }
    fn initial_state(&self, x0: &mut [f64]) {
        for (x, s) in x0.iter_mut().zip(&self.eq.states) {
            *x = s.initial;
        }
    }
    fn derivative(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.derivative
            .eval(t, x, u, &mut self.scratch.borrow_mut(), dx);
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        self.outputs
            .eval(t, x, u, &mut self.scratch.borrow_mut(), y);
    }
    fn energy(&self, t: f64, x: &[f64], u: &[f64]) -> f64 {
        let mut e = [0.0];
        self.energy
            .eval(t, x, u, &mut self.scratch.borrow_mut(), &mut e);
        e[0]
    }
    fn jacobian_rows(&self) -> &[usize] {
        &self.rows
    }
    fn jacobian_cols(&self) -> &[usize] {
        &self.cols
    }
    fn jacobian(&self, t: f64, x: &[f64], u: &[f64], values: &mut [f64]) {
        self.jacobian
            .eval(t, x, u, &mut self.scratch.borrow_mut(), values);
    }
    fn is_linear(&self) -> bool {
        self.eq.linear
    }
    fn is_autonomous(&self) -> bool {
        self.eq.autonomous
    }
    fn spectral_radius_bound(&self) -> Option<f64> {
        self.eq.spectral_radius_bound()
    }
    fn breakpoints(&self) -> &[f64] {
        &self.eq.breakpoints
    }
    fn n_constraints(&self) -> usize {
        self.eq.constraints.len()
    }
    fn constraint_name(&self, k: usize) -> &str {
        &self.eq.constraints[k].name
    }
    fn violated_constraint(&self, t: f64, x: &[f64], u: &[f64]) -> Option<usize> {
        self.constraints.as_ref()?;
        // `!(g > 0)`: NaN violates, as in generated code.
        self.constraint_values(t, x, u)
            .iter()
            .position(|g| g.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater))
    }
    fn time_derivative(&self, t: f64, x: &[f64], u: &[f64], dfdt: &mut [f64]) -> bool {
        match &self.time_derivative {
            Some(tape) => {
                tape.eval(t, x, u, &mut self.scratch.borrow_mut(), dfdt);
                true
            }
            None => false,
        }
    }
}
