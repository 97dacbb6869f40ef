//! `modelDescription.xml` for FMI 2.0, written as text (the schema is small and fixed).
//!
//! Variables in the order of [`Layout`](crate::Layout): states (`local`, `continuous`,
//! `initial="exact"` with their start values), derivatives (`<Real derivative="i"/>`,
//! `calculated`), inputs (`input`, `continuous`, start 0), outputs (`output`,
//! `calculated`), then the model's constants (`local`, `constant`: the generated code folds
//! every parameter into its arithmetic, so none is tunable). `ModelStructure` lists the
//! outputs, the derivatives and, as initial unknowns, both again (all are calculated from
//! the exact start values and the inputs); dependencies are left out, which FMI reads as
//! "may depend on every known".

use std::fmt::Write;

/// One variable's name, unit (when known) and start value.
#[derive(Clone, Debug, PartialEq)]
pub struct Var {
    pub name: String,
    pub unit: Option<&'static str>,
    pub start: f64,
    pub description: Option<String>,
}

/// Co-simulation capabilities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CsCaps {
    /// False for `exact`, which steps by a fixed step (a communication step must be a whole
    /// multiple of it).
    pub variable_step: bool,
}

/// What the XML describes.
#[derive(Clone, Debug, PartialEq)]
pub struct Description {
    pub model_name: String,
    pub model_identifier: String,
    pub guid: String,
    pub description: String,
    pub states: Vec<Var>,
    pub inputs: Vec<Var>,
    pub outputs: Vec<Var>,
    /// Model constants: named, folded into the generated code.
    pub constants: Vec<Var>,
    pub co_simulation: Option<CsCaps>,
    pub model_exchange: bool,
    /// `(start, stop, step, tolerance)` of the DefaultExperiment.
    pub default_experiment: Option<(f64, f64, Option<f64>, Option<f64>)>,
}

/// SI base-unit exponents of the units this exporter names: `(kg, m, s)`.
fn base_unit(unit: &str) -> Option<(i32, i32, i32)> {
    Some(match unit {
        "m" => (0, 1, 0),
        "N" => (1, 1, -2),
        "N.s" => (1, 1, -1),
        "J" => (1, 2, -2),
        "W" => (1, 2, -3),
        "m/s" => (0, 1, -1),
        _ => return None,
    })
}

/// The unit of a state's time derivative.
fn derivative_unit(u: Option<&str>) -> Option<&'static str> {
    match u {
        Some("m") => Some("m/s"),
        Some("N.s") => Some("N"),
        _ => None,
    }
}

fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' && c != '\r' => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// A double as xs:double (the shortest round-trip form).
fn num(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v.is_infinite() {
        if v > 0.0 { "INF".into() } else { "-INF".into() }
    } else {
        format!("{v:?}")
    }
}

impl Description {
    /// The whole `modelDescription.xml`.
    ///
    /// # Example
    ///
    /// ```
    /// use bgdsl_fmi::xml::{Description, Var};
    /// let v = |name: &str| Var { name: name.into(), unit: Some("m"), start: 0.0, description: None };
    /// let d = Description {
    ///     model_name: "m".into(), model_identifier: "m_s".into(), guid: "{0}".into(),
    ///     description: String::new(), states: vec![v("q")], inputs: vec![], outputs: vec![v("y")],
    ///     constants: vec![], co_simulation: None, model_exchange: true, default_experiment: None,
    /// };
    /// let xml = d.to_xml();
    /// assert!(xml.contains(r#"<Real derivative="1" unit="m/s"/>"#));
    /// assert!(xml.contains(r#"<Unknown index="3"/>"#)); // the output, third in file order
    /// ```
    pub fn to_xml(&self) -> String {
        let mut x = String::new();
        let w = &mut x;
        self.write_header(w);
        let units = self.write_unit_definitions(w);
        self.write_default_experiment(w);
        let output_index = self.write_model_variables(w, &units);
        self.write_model_structure(w, &output_index);
        let _ = writeln!(w, "</fmiModelDescription>");
        x
    }

    /// The XML declaration, `<fmiModelDescription ...>` and the interfaces offered.
    fn write_header(&self, w: &mut String) {
        let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
        let n_ev = 0;
        let _ = writeln!(
            w,
            r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="bgsim (bgdsl)" variableNamingConvention="flat" numberOfEventIndicators="{n_ev}">"#,
            esc(&self.model_name),
            esc(&self.guid),
            esc(&self.description)
        );
        let id = esc(&self.model_identifier);
        if self.model_exchange {
            let _ = writeln!(
                w,
                r#"  <ModelExchange modelIdentifier="{id}" completedIntegratorStepNotNeeded="true" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="true"/>"#
            );
        }
        if let Some(cs) = self.co_simulation {
            let _ = writeln!(
                w,
                r#"  <CoSimulation modelIdentifier="{id}" canHandleVariableCommunicationStepSize="{}" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="true"/>"#,
                cs.variable_step
            );
        }
    }

    /// `<UnitDefinitions>` for every unit a variable or a state's derivative names that has
    /// SI base-unit exponents; returns those units (sorted, once each) with their exponents.
    fn write_unit_definitions(&self, w: &mut String) -> Vec<(&'static str, (i32, i32, i32))> {
        let all = self
            .states
            .iter()
            .chain(&self.inputs)
            .chain(&self.outputs)
            .chain(&self.constants);
        let mut units: Vec<&'static str> = all.filter_map(|v| v.unit).collect();
        units.extend(self.states.iter().filter_map(|v| derivative_unit(v.unit)));
        units.sort_unstable();
        units.dedup();
        let units: Vec<_> = units
            .into_iter()
            .filter_map(|u| base_unit(u).map(|b| (u, b)))
            .collect();
        if !units.is_empty() {
            let _ = writeln!(w, "  <UnitDefinitions>");
            for (u, (kg, m, s)) in &units {
                let mut attrs = String::new();
                for (name, e) in [("kg", kg), ("m", m), ("s", s)] {
                    if *e != 0 {
                        let _ = write!(attrs, r#" {name}="{e}""#);
                    }
                }
                let _ = writeln!(
                    w,
                    r#"    <Unit name="{}"><BaseUnit{attrs}/></Unit>"#,
                    esc(u)
                );
            }
            let _ = writeln!(w, "  </UnitDefinitions>");
        }
        units
    }

    /// `<DefaultExperiment>`, when there is one.
    fn write_default_experiment(&self, w: &mut String) {
        if let Some((start, stop, step, tol)) = self.default_experiment {
            let mut a = format!(r#"startTime="{}" stopTime="{}""#, num(start), num(stop));
            if let Some(t) = tol {
                let _ = write!(a, r#" tolerance="{}""#, num(t));
            }
            if let Some(h) = step {
                let _ = write!(a, r#" stepSize="{}""#, num(h));
            }
            let _ = writeln!(w, "  <DefaultExperiment {a}/>");
        }
    }

    /// `<ModelVariables>` in the order of the value references; returns the (1-based) indices
    /// of the outputs listed.
    fn write_model_variables(
        &self,
        w: &mut String,
        units: &[(&'static str, (i32, i32, i32))],
    ) -> Vec<usize> {
        let _ = writeln!(w, "  <ModelVariables>");
        let mut list = VarList { w, vr: 0, index: 0 };
        self.list_states(&mut list, units);
        for v in &self.inputs {
            list.push(|vr| {
                format!(
                    r#"    <ScalarVariable name="{}" valueReference="{vr}"{} causality="input" variability="continuous"><Real start="{}"{}/></ScalarVariable>"#,
                    esc(&v.name),
                    desc_attr(v),
                    num(v.start),
                    unit_attr(v)
                )
            });
        }
        let output_index = self.list_outputs(&mut list);
        self.list_constants(&mut list);
        let _ = writeln!(list.w, "  </ModelVariables>");
        output_index
    }

    /// The states, then their derivatives.
    fn list_states(&self, list: &mut VarList, units: &[(&'static str, (i32, i32, i32))]) {
        // FMI names are unique: a state that an output of the same name repeats (`spring.q`
        // declared as an output) is listed as `NAME (state)`.
        let output_names: std::collections::HashSet<&str> =
            self.outputs.iter().map(|o| o.name.as_str()).collect();
        let state_name = |v: &Var| {
            if output_names.contains(v.name.as_str()) {
                format!("{} (state)", v.name)
            } else {
                v.name.clone()
            }
        };
        for v in &self.states {
            list.push(|vr| {
                format!(
                    r#"    <ScalarVariable name="{}" valueReference="{vr}"{} causality="local" variability="continuous" initial="exact"><Real start="{}"{}/></ScalarVariable>"#,
                    esc(&state_name(v)),
                    desc_attr(v),
                    num(v.start),
                    unit_attr(v)
                )
            });
        }
        for (i, v) in self.states.iter().enumerate() {
            let unit = derivative_unit(v.unit);
            let ua = match unit {
                Some(u) if units.iter().any(|(d, _)| *d == u) => format!(r#" unit="{u}""#),
                _ => String::new(),
            };
            list.push(|vr| {
                format!(
                    r#"    <ScalarVariable name="der({})" valueReference="{vr}" causality="local" variability="continuous" initial="calculated"><Real derivative="{}"{ua}/></ScalarVariable>"#,
                    esc(&v.name),
                    i + 1
                )
            });
        }
    }

    /// The outputs, each name once; returns their indices.
    fn list_outputs(&self, list: &mut VarList) -> Vec<usize> {
        let mut seen = std::collections::HashSet::new();
        let mut output_index = Vec::with_capacity(self.outputs.len());
        for v in &self.outputs {
            // FMI names are unique: an output declared twice (`r4.ux` and again inside
            // `pad.u`) is listed once; its value reference stays reserved.
            if !seen.insert(v.name.as_str()) {
                list.skip();
                continue;
            }
            output_index.push(list.index + 1);
            list.push(|vr| {
                format!(
                    r#"    <ScalarVariable name="{}" valueReference="{vr}"{} causality="output" variability="continuous" initial="calculated"><Real{}/></ScalarVariable>"#,
                    esc(&v.name),
                    desc_attr(v),
                    unit_attr(v)
                )
            });
        }
        output_index
    }

    /// The model's constants (parameters as the scene sets them).
    fn list_constants(&self, list: &mut VarList) {
        for v in &self.constants {
            // A parameter named like another variable is left out (its reference reserved).
            let taken = self
                .inputs
                .iter()
                .chain(&self.outputs)
                .any(|o| o.name == v.name)
                || self
                    .states
                    .iter()
                    .any(|s| s.name == v.name || format!("der({})", s.name) == v.name);
            if taken {
                list.skip();
                continue;
            }
            list.push(|vr| {
                format!(
                    r#"    <ScalarVariable name="{}" valueReference="{vr}"{} causality="local" variability="constant" initial="exact"><Real start="{}"{}/></ScalarVariable>"#,
                    esc(&v.name),
                    desc_attr(v),
                    num(v.start),
                    unit_attr(v)
                )
            });
        }
    }

    /// `<ModelStructure>`: the outputs, the derivatives and both again as initial unknowns.
    fn write_model_structure(&self, w: &mut String, outputs: &[usize]) {
        let _ = writeln!(w, "  <ModelStructure>");
        let n = self.states.len();
        let derivs: Vec<usize> = (0..n).map(|i| n + i + 1).collect();
        let list = |w: &mut String, tag: &str, idx: &[usize]| {
            if idx.is_empty() {
                return;
            }
            let _ = writeln!(w, "    <{tag}>");
            for i in idx {
                let _ = writeln!(w, r#"      <Unknown index="{i}"/>"#);
            }
            let _ = writeln!(w, "    </{tag}>");
        };
        list(w, "Outputs", outputs);
        list(w, "Derivatives", &derivs);
        let mut initial: Vec<usize> = derivs.iter().chain(outputs).copied().collect();
        initial.sort_unstable();
        list(w, "InitialUnknowns", &initial);
        let _ = writeln!(w, "  </ModelStructure>");
    }
}

/// ` unit="U"` for a unit with SI base-unit exponents, else nothing.
fn unit_attr(v: &Var) -> String {
    match v.unit {
        Some(u) if base_unit(u).is_some() => format!(r#" unit="{}""#, esc(u)),
        _ => String::new(),
    }
}

/// ` description="D"` when the variable has one.
fn desc_attr(v: &Var) -> String {
    match &v.description {
        Some(d) => format!(r#" description="{}""#, esc(d)),
        None => String::new(),
    }
}

/// The `<ModelVariables>` list being written: the next value reference and the index (FMI's,
/// 1-based in file order) of the last variable listed.
struct VarList<'a> {
    w: &'a mut String,
    vr: usize,
    index: usize,
}

impl VarList<'_> {
    /// Lists one variable, `text(value reference)`, with the next value reference.
    fn push(&mut self, text: impl FnOnce(usize) -> String) {
        self.index += 1;
        let _ = writeln!(self.w, "    <!-- index {} -->", self.index);
        let _ = writeln!(self.w, "{}", text(self.vr));
        self.vr += 1;
    }

    /// Reserves the next value reference without listing a variable.
    fn skip(&mut self) {
        self.vr += 1;
    }
}
