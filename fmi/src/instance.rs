//! One FMU instance: the scene's time, state and inputs, the FMI 2.0 state machine, and the
//! logger. Safe code only; [`crate::abi`] hands it references and slices.
//!
//! Co-simulation builds a fresh [`Integrator`] on the instance's own workspace at each
//! `fmi2DoStep` (set the state and the inputs, advance by the communication step): the
//! inputs may change at every communication point, which restarts the stepper's step
//! control anyway, and the instance then holds no self-reference. With `exact` on a scene
//! whose compile-time step map matches the step, a step costs one matrix-vector product.

use std::ffi::CString;

use bgdsl::System;
use bgdsl::integrate::{Error, Integrator, Method, Options, Workspace};

use crate::ffi::{Sink, Status};
use crate::{Fmu, Layout, Variable};

/// Model exchange or co-simulation (`fmi2Type`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Me,
    Cs,
}

/// Where the instance is in the FMI 2.0 state machine (simplified to what matters here).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Instantiated,
    Initialization,
    /// Step mode (CS) or event / continuous-time mode (ME).
    Running,
    Terminated,
    /// After fmi2Error in a step or fmi2Fatal: only get, reset and free remain.
    Failed,
}

pub struct Instance {
    fmu: &'static Fmu,
    name: CString,
    kind: Kind,
    sink: Sink,
    logging: bool,
    mode: Mode,
    layout: Layout,
    t: f64,
    start: f64,
    tolerance: Option<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
    work: Vec<f64>,
    index: Vec<usize>,
    scratch: Vec<f64>,
    jac: Vec<f64>,
}

impl Instance {
    /// A new instance, or `None` (with a logged reason) when the GUID or the type is wrong.
    pub fn new(
        fmu: &'static Fmu,
        name: &str,
        kind: i32,
        guid: Option<&str>,
        sink: Sink,
        logging: bool,
    ) -> Option<Self> {
        let cname = CString::new(name.replace('\0', " ")).unwrap_or_default();
        let refuse = |msg: String| {
            sink.log(&cname, Status::Error, "logStatusError", &msg);
            None
        };
        let kind = match kind {
            0 if fmu.model_exchange => Kind::Me,
            1 if fmu.co_simulation.is_some() => Kind::Cs,
            0 | 1 => {
                return refuse(format!(
                    "fmi2Instantiate: this FMU was exported without {}; export it with \
                     `bgsim fmu --kind both`",
                    if kind == 0 {
                        "model exchange"
                    } else {
                        "co-simulation"
                    }
                ));
            }
            k => return refuse(format!("fmi2Instantiate: unknown fmi2Type {k}")),
        };
        if guid != Some(fmu.guid) {
            return refuse(format!(
                "fmi2Instantiate: GUID {:?} does not match this FMU's {} (a modelDescription.xml \
                 from another export?)",
                guid.unwrap_or("(null)"),
                fmu.guid
            ));
        }
        let sys = fmu.system;
        let layout = fmu.layout();
        let (n, nu, nnz) = (layout.n, layout.nu, sys.jacobian_nnz());
        let method = fmu.co_simulation.map_or(Method::Rk4, |c| c.method);
        let mut x = vec![0.0; n];
        sys.initial_state(&mut x);
        Some(Instance {
            fmu,
            name: cname,
            kind,
            sink,
            logging,
            mode: Mode::Instantiated,
            layout,
            t: 0.0,
            start: 0.0,
            tolerance: None,
            x,
            u: vec![0.0; nu],
            work: if kind == Kind::Cs {
                vec![0.0; method.workspace_len(n, nnz, nu)]
            } else {
                Vec::new()
            },
            index: if kind == Kind::Cs {
                vec![0; method.index_workspace_len(n)]
            } else {
                Vec::new()
            },
            scratch: vec![0.0; 2 * n + 2 * layout.ny],
            jac: vec![0.0; nnz],
        })
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    /// Logs an error and returns `fmi2Error`. Errors are always logged, whatever the
    /// debug-logging flag.
    pub fn fail(&mut self, msg: &str) -> Status {
        self.sink
            .log(&self.name, Status::Error, "logStatusError", msg);
        Status::Error
    }

    /// Logs a fatal error and leaves the instance unusable until reset.
    pub fn fail_fatal(&mut self, msg: &str) {
        self.mode = Mode::Failed;
        self.sink
            .log(&self.name, Status::Fatal, "logStatusFatal", msg);
    }

    fn debug(&self, msg: &str) {
        if self.logging {
            self.sink.log(&self.name, Status::Ok, "logAll", msg);
        }
    }

    pub fn set_logging(&mut self, on: bool) -> Status {
        self.logging = on;
        Status::Ok
    }

    pub fn require_kind(&mut self, kind: Kind, what: &str) -> Status {
        if self.kind == kind {
            Status::Ok
        } else {
            self.fail(&format!(
                "{what} is a {} function; this instance is {}",
                if kind == Kind::Me {
                    "model-exchange"
                } else {
                    "co-simulation"
                },
                if self.kind == Kind::Me {
                    "model exchange"
                } else {
                    "co-simulation"
                }
            ))
        }
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        _stop: Option<f64>,
    ) -> Status {
        if self.mode != Mode::Instantiated {
            return self.fail("fmi2SetupExperiment: only allowed after fmi2Instantiate");
        }
        if !start.is_finite() {
            return self.fail("fmi2SetupExperiment: startTime must be finite");
        }
        if let Some(tol) = tolerance.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return self.fail(&format!(
                "fmi2SetupExperiment: tolerance {tol} must be positive and finite"
            ));
        }
        self.start = start;
        self.t = start;
        self.tolerance = tolerance;
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        if self.mode != Mode::Instantiated {
            return self.fail("fmi2EnterInitializationMode: only allowed after fmi2Instantiate");
        }
        self.mode = Mode::Initialization;
        Status::Ok
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        if self.mode != Mode::Initialization {
            return self.fail("fmi2ExitInitializationMode: only allowed in initialization mode");
        }
        self.mode = Mode::Running;
        self.debug("initialized");
        Status::Ok
    }

    pub fn terminate(&mut self) -> Status {
        self.mode = Mode::Terminated;
        Status::Ok
    }

    pub fn reset(&mut self) -> Status {
        self.fmu.system.initial_state(&mut self.x);
        self.u.fill(0.0);
        self.t = 0.0;
        self.start = 0.0;
        self.tolerance = None;
        self.mode = Mode::Instantiated;
        Status::Ok
    }

    fn var(&self, vr: u32) -> Option<Variable> {
        self.layout.variable(vr)
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        let sys = self.fmu.system;
        let (n, ny) = (self.layout.n, self.layout.ny);
        let (dx, rest) = self.scratch.split_at_mut(n);
        let y = &mut rest[..ny];
        let need_dx = vrs
            .iter()
            .any(|&v| matches!(self.layout.variable(v), Some(Variable::Derivative(_))));
        let need_y = vrs
            .iter()
            .any(|&v| matches!(self.layout.variable(v), Some(Variable::Output(_))));
        if need_dx {
            sys.derivative(self.t, &self.x, &self.u, dx);
        }
        if need_y {
            sys.outputs(self.t, &self.x, &self.u, y);
        }
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = match self.layout.variable(vr) {
                Some(Variable::State(i)) => self.x[i],
                Some(Variable::Derivative(i)) => dx[i],
                Some(Variable::Input(k)) => self.u[k],
                Some(Variable::Output(j)) => y[j],
                Some(Variable::Constant(c)) => self.fmu.constants.get(c).map_or(f64::NAN, |p| p.1),
                None => {
                    return self.fail(&format!(
                        "fmi2GetReal: no variable has value reference {vr} (0..{})",
                        self.layout.len()
                    ));
                }
            };
        }
        Status::Ok
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        if self.mode == Mode::Failed || self.mode == Mode::Terminated {
            return self.fail("fmi2SetReal: the instance is terminated or failed; reset it");
        }
        // Check everything first, so that a bad request changes nothing.
        for (&vr, &v) in vrs.iter().zip(values) {
            match self.var(vr) {
                Some(Variable::Input(k)) => {
                    if !v.is_finite() {
                        let input = self.fmu.input_names.get(k).copied().unwrap_or("?");
                        return self.fail(&format!(
                            "fmi2SetReal: input `{input}` (value reference {vr}) set to {v}; \
                             inputs must be finite numbers"
                        ));
                    }
                }
                Some(Variable::State(i)) => {
                    if self.mode == Mode::Running {
                        return self.fail(&format!(
                            "fmi2SetReal: state `{}` (value reference {vr}) can be set only \
                             before initialization ends (model exchange: \
                             fmi2SetContinuousStates)",
                            self.fmu.system.state_name(i)
                        ));
                    }
                    if !v.is_finite() {
                        return self.fail(&format!(
                            "fmi2SetReal: start value {v} of state `{}` (value reference {vr}) \
                             must be finite",
                            self.fmu.system.state_name(i)
                        ));
                    }
                }
                Some(Variable::Constant(c)) => {
                    let name = self.fmu.constants.get(c).map_or("?", |p| p.0);
                    return self.fail(&format!(
                        "fmi2SetReal: `{name}` (value reference {vr}) is a constant: the \
                         generated code folds every parameter into its arithmetic; change \
                         it in the model's scene and export again"
                    ));
                }
                Some(_) => {
                    return self.fail(&format!(
                        "fmi2SetReal: value reference {vr} is a derivative or an output \
                         (calculated); only inputs and start values of states can be set"
                    ));
                }
                None => {
                    return self.fail(&format!(
                        "fmi2SetReal: no variable has value reference {vr} (0..{})",
                        self.layout.len()
                    ));
                }
            }
        }
        for (&vr, &v) in vrs.iter().zip(values) {
            match self.var(vr) {
                Some(Variable::Input(k)) => self.u[k] = v,
                Some(Variable::State(i)) => self.x[i] = v,
                _ => {}
            }
        }
        Status::Ok
    }

    pub fn set_time(&mut self, t: f64) -> Status {
        if !t.is_finite() {
            return self.fail(&format!("fmi2SetTime: time {t} must be finite"));
        }
        self.t = t;
        Status::Ok
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        if x.len() != self.layout.n {
            return self.fail(&format!(
                "fmi2SetContinuousStates: {} states given, the scene has {}",
                x.len(),
                self.layout.n
            ));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return self.fail(&format!(
                "fmi2SetContinuousStates: state `{}` set to {}; states must be finite",
                self.fmu.system.state_name(i),
                x[i]
            ));
        }
        self.x.copy_from_slice(x);
        Status::Ok
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Status {
        if x.len() != self.layout.n {
            return self.fail(&format!(
                "fmi2GetContinuousStates: room for {} states, the scene has {}",
                x.len(),
                self.layout.n
            ));
        }
        x.copy_from_slice(&self.x);
        Status::Ok
    }

    pub fn get_nominals(&mut self, x: &mut [f64]) -> Status {
        if x.len() != self.layout.n {
            return self.fail("fmi2GetNominalsOfContinuousStates: wrong number of states");
        }
        x.fill(1.0);
        Status::Ok
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        if dx.len() != self.layout.n {
            return self.fail(&format!(
                "fmi2GetDerivatives: room for {} derivatives, the scene has {}",
                dx.len(),
                self.layout.n
            ));
        }
        self.fmu.system.derivative(self.t, &self.x, &self.u, dx);
        if let Some(i) = dx.iter().position(|v| !v.is_finite()) {
            return self.fail(&format!(
                "fmi2GetDerivatives: the derivative of `{}` is {} at t = {}",
                self.fmu.system.state_name(i),
                dx[i],
                self.t
            ));
        }
        Status::Ok
    }

    /// `dv_unknown = (d unknowns / d knowns) dv_known` at the current point. Derivatives with
    /// respect to states come from the scene's sparse Jacobian (exact); the rest (inputs
    /// into derivatives, anything into outputs) from a central difference along the whole
    /// direction, exact up to rounding for a linear scene (an affine map).
    pub fn directional_derivative(
        &mut self,
        unknown: &[u32],
        known: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Status {
        let sys = self.fmu.system;
        let (n, nu, ny) = (self.layout.n, self.layout.nu, self.layout.ny);
        let mut vx = vec![0.0; n];
        let mut vu = vec![0.0; nu];
        for (&vr, &d) in known.iter().zip(dv_known) {
            match self.var(vr) {
                Some(Variable::State(i)) => vx[i] += d,
                Some(Variable::Input(k)) => vu[k] += d,
                _ => {
                    return self.fail(&format!(
                        "fmi2GetDirectionalDerivative: known value reference {vr} is not a \
                         state or an input"
                    ));
                }
            }
        }
        // df/dx vx from the sparse Jacobian.
        let mut jx = vec![0.0; n];
        sys.jacobian(self.t, &self.x, &self.u, &mut self.jac);
        for ((&r, &c), &v) in sys
            .jacobian_rows()
            .iter()
            .zip(sys.jacobian_cols())
            .zip(&self.jac)
        {
            jx[r] += v * vx[c];
        }
        let wants_y = unknown
            .iter()
            .any(|&v| matches!(self.var(v), Some(Variable::Output(_))));
        let mut ju = vec![0.0; n];
        let mut jy = vec![0.0; ny];
        let scale = |v: &[f64], p: &[f64]| {
            let vmax = v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            let pmax = p.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            if vmax == 0.0 {
                0.0
            } else {
                1e-6 * pmax.max(1e-3) / vmax
            }
        };
        let hu = scale(&vu, &self.u);
        if hu > 0.0 {
            let up: Vec<f64> = self.u.iter().zip(&vu).map(|(a, b)| a + hu * b).collect();
            let um: Vec<f64> = self.u.iter().zip(&vu).map(|(a, b)| a - hu * b).collect();
            let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
            sys.derivative(self.t, &self.x, &up, &mut fp);
            sys.derivative(self.t, &self.x, &um, &mut fm);
            for i in 0..n {
                ju[i] = (fp[i] - fm[i]) / (2.0 * hu);
            }
        }
        if wants_y {
            let mut all: Vec<f64> = vx.clone();
            all.extend_from_slice(&vu);
            let mut point: Vec<f64> = self.x.clone();
            point.extend_from_slice(&self.u);
            let h = scale(&all, &point);
            if h > 0.0 {
                let xp: Vec<f64> = self.x.iter().zip(&vx).map(|(a, b)| a + h * b).collect();
                let xm: Vec<f64> = self.x.iter().zip(&vx).map(|(a, b)| a - h * b).collect();
                let up: Vec<f64> = self.u.iter().zip(&vu).map(|(a, b)| a + h * b).collect();
                let um: Vec<f64> = self.u.iter().zip(&vu).map(|(a, b)| a - h * b).collect();
                let (mut yp, mut ym) = (vec![0.0; ny], vec![0.0; ny]);
                sys.outputs(self.t, &xp, &up, &mut yp);
                sys.outputs(self.t, &xm, &um, &mut ym);
                for j in 0..ny {
                    jy[j] = (yp[j] - ym[j]) / (2.0 * h);
                }
            }
        }
        for (o, &vr) in dv_unknown.iter_mut().zip(unknown) {
            *o = match self.var(vr) {
                Some(Variable::Derivative(i)) => jx[i] + ju[i],
                Some(Variable::Output(j)) => jy[j],
                _ => {
                    return self.fail(&format!(
                        "fmi2GetDirectionalDerivative: unknown value reference {vr} is not a \
                         derivative or an output"
                    ));
                }
            };
        }
        Status::Ok
    }

    /// One communication step from `t` to `t + h` with the inputs held.
    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        if self.kind != Kind::Cs {
            return self.fail("fmi2DoStep: this instance is model exchange");
        }
        if self.mode == Mode::Failed {
            return self.fail(
                "fmi2DoStep: an earlier step failed (see its message); fmi2Reset the instance",
            );
        }
        if self.mode != Mode::Running {
            return self.fail("fmi2DoStep: only allowed after fmi2ExitInitializationMode");
        }
        if !(h > 0.0 && h.is_finite()) {
            return self.fail(&format!(
                "fmi2DoStep: communicationStepSize {h} must be positive and finite"
            ));
        }
        let tol = 1e-9 * t.abs().max(h).max(1.0);
        if (t - self.t).abs() > tol {
            return self.fail(&format!(
                "fmi2DoStep: currentCommunicationPoint {t} is not the FMU's time {}",
                self.t
            ));
        }
        let Some(cs) = self.fmu.co_simulation else {
            return self.fail("fmi2DoStep: this FMU was exported without co-simulation");
        };
        let rtol = self.tolerance.unwrap_or(cs.rtol);
        let opts = Options {
            rtol,
            atol: cs.atol,
            h: cs.step,
            ..Options::DEFAULT
        };
        let target = t + h;
        let result = (|| {
            let work = Workspace::new(&mut self.work, &mut self.index);
            let mut it = Integrator::new(self.fmu.system, cs.method, &opts, work)?;
            it.set_state(t, &self.x)?;
            it.set_inputs(&self.u)?;
            it.set_stop_time(Some(target));
            it.advance_to(target, &mut self.x)
        })();
        match result {
            Ok(()) => {
                self.t = target;
                Status::Ok
            }
            Err(e) => {
                self.mode = Mode::Failed;
                let msg = step_failure(self.fmu.system, cs.method, cs.step, t, h, e);
                self.fail(&msg)
            }
        }
    }
}

/// The logged message of a failed `fmi2DoStep` from `t` by `h`: the integrator's error in
/// the scene's names (a state that leaves the model's domain names its constraint: the
/// element that would invert, the contact that would close) and, for `exact`, its step.
fn step_failure(
    sys: &dyn System,
    method: Method,
    exact_step: Option<f64>,
    t: f64,
    h: f64,
    e: Error,
) -> String {
    let name = method.name();
    let mut msg = format!("fmi2DoStep from t = {t} by {h} ({name}): {}", e.named(sys));
    if let Error::Inadmissible { .. } = e {
        msg.push_str(
            "; no smaller step keeps the state inside the model's domain: reduce the inputs \
             that drive it there",
        );
    }
    if method == Method::Exact
        && let Some(s) = exact_step
    {
        msg.push_str(&format!(
            "; this FMU steps exactly by {s} s: use a communication step that is a whole \
             multiple of it (DefaultExperiment stepSize)"
        ));
    }
    msg
}

#[cfg(test)]
mod tests {
    use bgdsl::StateKind;

    use super::*;

    /// `x' = -1` from 1 with the area ratio `x > 0` of element `pad.e3`.
    struct Shrinking;
    impl System for Shrinking {
        fn n_states(&self) -> usize {
            1
        }
        fn n_inputs(&self) -> usize {
            0
        }
        fn n_outputs(&self) -> usize {
            0
        }
        fn state_name(&self, _i: usize) -> &str {
            "x"
        }
        fn state_kind(&self, _i: usize) -> StateKind {
            StateKind::Displacement
        }
        fn output_name(&self, _i: usize) -> &str {
            ""
        }
        fn initial_state(&self, x0: &mut [f64]) {
            x0[0] = 1.0;
        }
        fn derivative(&self, _t: f64, _x: &[f64], _u: &[f64], dx: &mut [f64]) {
            dx[0] = -1.0;
        }
        fn outputs(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
        fn energy(&self, _t: f64, _x: &[f64], _u: &[f64]) -> f64 {
            0.0
        }
        fn jacobian_rows(&self) -> &[usize] {
            &[]
        }
        fn jacobian_cols(&self) -> &[usize] {
            &[]
        }
        fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], _v: &mut [f64]) {}
        fn n_constraints(&self) -> usize {
            1
        }
        fn constraint_name(&self, _k: usize) -> &str {
            "pad.e3.J"
        }
        fn violated_constraint(&self, _t: f64, x: &[f64], _u: &[f64]) -> Option<usize> {
            (x[0].is_nan() || x[0] <= 0.0).then_some(0)
        }
    }

    #[test]
    fn a_step_that_leaves_the_domain_is_logged_with_the_element() {
        let e = Error::Inadmissible {
            t: 0.75,
            constraint: 0,
        };
        assert_eq!(
            step_failure(&Shrinking, Method::Rodas4, None, 0.5, 0.5, e),
            "fmi2DoStep from t = 0.5 by 0.5 (rodas4): element pad.e3 would invert (J <= 0) \
             after t = 0.75 (constraint pad.e3.J); no smaller step keeps the state inside the \
             model's domain: reduce the inputs that drive it there"
        );
        let e = Error::NonFinite { t: 0.75 };
        assert_eq!(
            step_failure(&Shrinking, Method::Rodas4, None, 0.5, 0.5, e),
            "fmi2DoStep from t = 0.5 by 0.5 (rodas4): state became non-finite after t = 0.75"
        );
    }
}
