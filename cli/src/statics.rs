//! `bgsim static`: static equilibria of a scene under load steps, on the run-time twin, by
//! the workspace's one static solver ([`bgdsl_studies::statics::input_path`]: Newton on the
//! scene's sparse Jacobian, a line search that keeps every constraint satisfied and the
//! residual finite, increments halved where a step fails). Load steps by inputs (`--input`,
//! forces) or by held states (`--hold`, displacement control: [`statics::hold_path`]). One
//! CSV row per load step: the step, the inputs' values, the holds' reactions, the scene's
//! declared outputs; written whole or not at all.

use std::io::Write as _;
use std::path::Path;

use bgdsl::System;
use bgdsl_studies::output::{AtomicFile, fmt_f64, same_file};
use bgdsl_studies::statics::{self, Hold, StaticOptions, input_path};

use crate::Failure;

#[derive(clap::Args, Debug)]
#[command(
    about = "Static equilibria of a scene under a list of load steps",
    long_about = "Static equilibria of a scene (the rest state, momenta zero) under a list of \
        load steps, on the run-time twin: Newton on the scene's sparse Jacobian, with a line \
        search that never leaves the model's domain (every contact gap > 0, every element \
        J > 0) and halved increments where a step fails. Each --input NAME=V1,V2,... gives \
        an input's value at every step (all lists of the same length; a single value is held \
        at every step); every input of the scene needs one, unless states are held. Each \
        --hold STATE=V1,V2,... holds a state at a value per step (displacement control, \
        e.g. an indentation: --hold 'touch[roller.y]=-1e-4,-2e-4'), its inputs at zero \
        unless given, and reports the reaction: the force the drive must add to hold it. \
        Writes one CSV row per step (step, the inputs, the reactions, the scene's outputs), \
        atomically: on a failure nothing is written."
)]
pub struct Args {
    pub file: String,
    #[arg(long)]
    pub scene: Option<String>,
    /// NAME=V1,V2,...: an input's value at each load step.
    #[arg(long, value_name = "NAME=V1,V2,...", allow_hyphen_values = true)]
    pub input: Vec<String>,
    /// STATE=V1,V2,...: a state held at a value per load step (displacement control).
    #[arg(long, value_name = "STATE=V1,V2,...", allow_hyphen_values = true)]
    pub hold: Vec<String>,
    #[arg(long, value_name = "OUT")]
    pub csv: std::path::PathBuf,
    /// Converged when a full Newton step is below TOL (1 + |x|_inf).
    #[arg(long, value_name = "TOL", default_value_t = 1e-12)]
    pub tol: f64,
}

/// Parses `NAME=V1,V2,...` into the name and its values.
fn parse_input(arg: &str) -> Result<(String, Vec<f64>), String> {
    parse_list("--input", "NAME=V1,V2,... (e.g. push.y=-0.001,-0.002)", arg)
}

/// Parses the list `arg` of option `option` (`what` is its form, with an example).
fn parse_list(option: &str, what: &str, arg: &str) -> Result<(String, Vec<f64>), String> {
    let (name, list) = arg
        .split_once('=')
        .ok_or_else(|| format!("{option} `{arg}`: expected {what}"))?;
    let name = name.trim();
    if name.is_empty() {
        return Err(format!("{option} `{arg}`: the name before `=` is empty"));
    }
    let values = list
        .split(',')
        .map(|v| {
            let v = v.trim();
            match v.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                Ok(_) => Err(format!("{option} {name}: `{v}` is not finite")),
                Err(_) => Err(format!("{option} {name}: `{v}` is not a number")),
            }
        })
        .collect::<Result<Vec<f64>, String>>()?;
    Ok((name.to_string(), values))
}

pub fn run(args: &Args) -> Result<(), Failure> {
    let file = args.file.as_str();
    if same_file(&args.csv, Path::new(file)) {
        return Err(Failure(format!(
            "{}: error: --csv names the model file {file}; writing the CSV there would destroy \
             the model: choose another output file",
            args.csv.display()
        )));
    }
    if !(args.tol > 0.0 && args.tol.is_finite()) {
        return Err(Failure(format!(
            "{file}: error: --tol {} must be positive and finite",
            args.tol
        )));
    }
    let text = crate::read_model(file)?;
    let (rt, scene, sc) = crate::twin_scene(file, &text, args.scene.as_deref())?;
    let scene = scene.as_str();
    let input_names: Vec<String> = rt
        .compiled()
        .scene(scene)
        .map(|eq| eq.inputs.iter().map(|i| i.name.clone()).collect())
        .unwrap_or_default();
    let holds = bind_holds(file, scene, &sc, &args.hold)?;
    let n_steps = holds.first().map(|h| h.values.len());
    let steps = bind(file, scene, &input_names, &args.input, n_steps)?;
    let opts = StaticOptions {
        tol: args.tol,
        ..StaticOptions::default()
    };
    let mut x = vec![0.0; sc.n_states()];
    sc.initial_state(&mut x);
    let (points, err) = if holds.is_empty() {
        input_path(&sc, &steps, &mut x, &opts)
    } else {
        statics::hold_path(&sc, &steps, &holds, &mut x, &opts)
    };
    if let Some(e) = err {
        let step = points.len() + 1;
        return Err(Failure(format!(
            "{file}: error: scene `{scene}`: no static equilibrium at load step {step} of {} \
             ({e}; steps are counted from 1, fractions are halved increments); nothing \
             written. Use smaller load steps, or check that the scene is supported (a free \
             rigid-body mode makes the Jacobian singular)",
            steps.len()
        )));
    }
    let columns: Vec<usize> = (0..sc.n_outputs())
        .filter(|&i| (0..i).all(|j| sc.output_name(j) != sc.output_name(i)))
        .collect();
    let mut out = AtomicFile::create(&args.csv)?;
    let shown = args.csv.display().to_string();
    let werr = |e: std::io::Error| Failure(format!("{shown}: error: cannot write: {e}"));
    let w = out.writer();
    let mut header = String::from("step");
    for n in &input_names {
        header.push(',');
        header.push_str(n);
    }
    for h in &holds {
        header.push_str(",reaction[");
        header.push_str(sc.state_name(h.state));
        header.push(']');
    }
    for &i in &columns {
        header.push(',');
        header.push_str(sc.output_name(i));
    }
    writeln!(w, "{header}").map_err(werr)?;
    let mut y = vec![0.0; sc.n_outputs()];
    for (k, (p, u)) in points.iter().zip(&steps).enumerate() {
        sc.outputs(0.0, &p.x, u, &mut y);
        let mut row = format!("{}", k + 1);
        let outputs = columns.iter().map(|&i| &y[i]);
        for v in u.iter().chain(&p.reactions).chain(outputs) {
            row.push(',');
            row.push_str(&fmt_f64(*v));
        }
        writeln!(w, "{row}").map_err(werr)?;
    }
    out.commit()?;
    let iterations: usize = points.iter().map(|p| p.iterations).sum();
    eprintln!(
        "{file}: note: scene `{scene}`: {} load steps solved ({iterations} Newton iterations); \
         wrote {shown}",
        points.len()
    );
    Ok(())
}

/// The short form of an input on a body's or a mesh's DOF, as the scene sets it:
/// `push[punch.y]` is `push.y` (the element, then the DOF's axis).
fn short_name(name: &str) -> String {
    match name.split_once('[') {
        Some((element, rest)) => match rest.strip_suffix(']').and_then(|d| d.rsplit_once('.')) {
            Some((_, axis)) => format!("{element}.{axis}"),
            None => name.to_string(),
        },
        None => name.to_string(),
    }
}

/// The input vector at every step, from the `--input` arguments.
fn bind(
    file: &str,
    scene: &str,
    input_names: &[String],
    args: &[String],
    held_steps: Option<usize>,
) -> Result<Vec<Vec<f64>>, Failure> {
    let mut lists: Vec<Option<Vec<f64>>> = vec![None; input_names.len()];
    for a in args {
        let (name, values) = parse_input(a).map_err(|e| Failure(format!("{file}: error: {e}")))?;
        let k = input_names
            .iter()
            .position(|n| *n == name)
            .or_else(|| input_names.iter().position(|n| short_name(n) == name));
        let Some(k) = k else {
            let known = if input_names.is_empty() {
                "it has none (declare one as `NAME = input;` in a scene)".to_string()
            } else {
                format!("its inputs: {}", input_names.join(", "))
            };
            return Err(Failure(format!(
                "{file}: error: scene `{scene}` has no input `{name}`; {known}"
            )));
        };
        if lists[k].is_some() {
            return Err(Failure(format!(
                "{file}: error: --input {name} is given twice; give it once, with every step's value"
            )));
        }
        lists[k] = Some(values);
    }
    if let Some(n) = held_steps {
        // Under displacement control an input not given is held at zero.
        for l in &mut lists {
            l.get_or_insert_with(|| vec![0.0]);
        }
        if let Some((k, l)) = lists
            .iter()
            .flatten()
            .enumerate()
            .find(|(_, l)| l.len() != n && l.len() != 1)
        {
            return Err(Failure(format!(
                "{file}: error: --input {} has {} values but --hold has {n}; give one value per \
                 step (or one value, held)",
                input_names[k],
                l.len()
            )));
        }
    }
    if let Some(k) = lists.iter().position(|l| l.is_none()) {
        return Err(Failure(format!(
            "{file}: error: scene `{scene}`: input `{}` has no value; give --input {}=V1,V2,...",
            input_names[k], input_names[k]
        )));
    }
    let lists: Vec<Vec<f64>> = lists.into_iter().flatten().collect();
    let n = held_steps.unwrap_or_else(|| lists.iter().map(Vec::len).max().unwrap_or(0));
    if n == 0 && held_steps.is_none() {
        return Err(Failure(format!(
            "{file}: error: scene `{scene}` has no inputs to step; `bgsim static` needs at least \
             one (declare the load as `NAME = input;` in the scene)"
        )));
    }
    for (name, l) in input_names.iter().zip(&lists) {
        if l.len() != n && l.len() != 1 {
            return Err(Failure(format!(
                "{file}: error: --input {name} has {} values but another input has {n}; give \
                 every input one value per step (or one value, held)",
                l.len()
            )));
        }
    }
    Ok((0..n)
        .map(|s| {
            lists
                .iter()
                .map(|l| if l.len() == 1 { l[0] } else { l[s] })
                .collect()
        })
        .collect())
}

/// The held states, from the `--hold` arguments: each by its name (`touch[roller.y]`), all
/// lists of the same length.
fn bind_holds<S: System>(
    file: &str,
    scene: &str,
    sys: &S,
    args: &[String],
) -> Result<Vec<Hold>, Failure> {
    let what = "STATE=V1,V2,... (e.g. 'touch[roller.y]=-1e-4,-2e-4')";
    let mut holds: Vec<Hold> = Vec::new();
    for a in args {
        let (name, values) =
            parse_list("--hold", what, a).map_err(|e| Failure(format!("{file}: error: {e}")))?;
        let Some(state) = (0..sys.n_states()).find(|&i| sys.state_name(i) == name) else {
            return Err(Failure(format!(
                "{file}: error: scene `{scene}` has no state `{name}`; {}",
                candidates(sys, &name)
            )));
        };
        if holds.iter().any(|h| h.state == state) {
            return Err(Failure(format!(
                "{file}: error: --hold {name} is given twice; give it once, with every step's value"
            )));
        }
        if let Some(h) = holds.first().filter(|h| h.values.len() != values.len()) {
            return Err(Failure(format!(
                "{file}: error: --hold {name} has {} values but --hold {} has {}; give every \
                 held state one value per step",
                values.len(),
                sys.state_name(h.state),
                h.values.len()
            )));
        }
        holds.push(Hold { state, values });
    }
    Ok(holds)
}

/// The states a `--hold` may name, for the error on an unknown one: the displacement states
/// other than an unnamed mesh node's (`K[n17.x]`, counted only), first those of the same
/// element as the name (`touch[...]`), then those of the same body or node.
fn candidates<S: System>(sys: &S, name: &str) -> String {
    let unnamed_node = |n: &str| {
        n.split(['[', '.', ']']).any(|seg| {
            seg.len() > 1 && seg.starts_with('n') && seg[1..].bytes().all(|b| b.is_ascii_digit())
        })
    };
    let split = |n: &str| -> (String, String) {
        match n.split_once('[') {
            Some((e, r)) => {
                let inner = r.trim_end_matches(']');
                let owner = inner.rsplit_once('.').map_or(inner, |(o, _)| o);
                (e.to_string(), owner.to_string())
            }
            None => (n.to_string(), String::new()),
        }
    };
    let (element, owner) = split(name);
    let displacements: Vec<&str> = (0..sys.n_states())
        .filter(|&i| sys.state_kind(i) == bgdsl::StateKind::Displacement)
        .map(|i| sys.state_name(i))
        .collect();
    let mut listed: Vec<&str> = displacements
        .iter()
        .copied()
        .filter(|n| !unnamed_node(n))
        .collect();
    listed.sort_by_key(|n| {
        let (e, o) = split(n);
        (e != element, o != owner)
    });
    let more = displacements.len() - listed.len().min(12);
    listed.truncate(12);
    let mut s = format!(
        "hold a displacement state by its name: {}",
        listed.join(", ")
    );
    if more > 0 {
        s.push_str(&format!(
            " (and {more} more: the mesh's other nodes, as `K[n17.x]`)"
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::{parse_input, short_name};

    #[test]
    fn a_dof_input_has_its_short_name() {
        assert_eq!(short_name("push[punch.y]"), "push.y");
        assert_eq!(short_name("load[pad.n3.x]"), "load.x");
        assert_eq!(short_name("u"), "u");
    }

    #[test]
    fn input_lists_parse_and_bad_ones_name_the_fix() {
        assert_eq!(
            parse_input("push.y=-0.001, -2e-3").unwrap(),
            ("push.y".to_string(), vec![-0.001, -0.002])
        );
        assert!(parse_input("push.y").unwrap_err().contains("NAME=V1,V2"));
        assert!(
            parse_input("push.y=1,x")
                .unwrap_err()
                .contains("`x` is not a number")
        );
        assert!(
            parse_input("push.y=inf")
                .unwrap_err()
                .contains("not finite")
        );
    }
}
