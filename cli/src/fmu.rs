//! `bgsim fmu`: one scene as an FMI 2.0 FMU (co-simulation, model exchange or both).
//!
//! It writes a small `cdylib` crate, `target/fmu/<id>/` in the workspace: `src/scene.rs` is
//! the scene's generated module (the same emitter as `bgsim generate`, this one scene only),
//! `src/lib.rs` one `static` [`bgdsl_fmi::Fmu`] and `bgdsl_fmi::export_fmi2!`, and
//! `Cargo.toml` depends on the workspace's `bgdsl` and `bgdsl-fmi` by path. It builds it
//! with `cargo build --release --offline` (again without `--offline` when the offline
//! build cannot resolve its dependencies), then zips `modelDescription.xml` and
//! `binaries/linux64/<id>.so` into OUT (written whole: temporary file and rename).
//!
//! The GUID is derived from the model's content hash and the export settings, so the same
//! file exported the same way always gets the same GUID.

use std::path::{Path, PathBuf};
use std::process::Command;

use bgdsl::integrate::Method;
use bgdsl_codegen::emit::{EmitOptions, Precision};
use bgdsl_codegen::equations::{SceneEquations, StateKind};
use bgdsl_codegen::syntax::ast::ElementKind;
use bgdsl_fmi::xml::{CsCaps, Description, Var};
// The workspace this bgsim was built from: the FMU crate depends on its bgdsl and bgdsl-fmi.
use bgdsl_studies::common::workspace_root;

use crate::Failure;
use crate::linearize::{write_whole, zip_stored};

/// Which FMI interfaces to export.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FmuKind {
    /// Co-simulation: the FMU steps itself with the method chosen at export.
    Cs,
    /// Model exchange: the importer's solver integrates the exposed derivative.
    Me,
    /// Both interfaces in one FMU.
    Both,
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The model file (.bg).
    pub file: String,
    /// Scene to export; optional when the model has at most one scene.
    #[arg(long)]
    pub scene: Option<String>,
    /// The FMU to write (a zip archive).
    #[arg(short = 'o', long = "out", value_name = "OUT.fmu")]
    pub out: PathBuf,
    /// The FMI interfaces to export.
    #[arg(long, value_enum, default_value = "both")]
    pub kind: FmuKind,
    /// The floating-point type: FMI 2.0's fmi2Real is a double, so only `f64`.
    #[arg(long, value_name = "TYPE", default_value = "f64")]
    pub precision: String,
    /// Co-simulation method [default: `exact` for a linear, autonomous scene, else rodas4].
    #[arg(long, value_parser = crate::method_parser())]
    pub method: Option<Method>,
    /// Co-simulation step of `exact` and fixed-step methods, seconds (a communication step
    /// must be a whole multiple of it for `exact`) [default: the scene's `sample`, else its
    /// horizon / 100].
    #[arg(long, value_name = "H")]
    pub step: Option<f64>,
    /// Relative tolerance of adaptive co-simulation methods (the importer's
    /// fmi2SetupExperiment tolerance overrides it).
    #[arg(long, value_name = "R", default_value_t = 1e-8)]
    pub rtol: f64,
    /// Absolute tolerance of adaptive co-simulation methods.
    #[arg(long, value_name = "A", default_value_t = 1e-12)]
    pub atol: f64,
    /// Directory of the FMU crate [default: target/fmu/<id> in the workspace].
    #[arg(long, value_name = "DIR")]
    pub build_dir: Option<PathBuf>,
}

/// A C identifier from the model and scene names.
fn model_identifier(model: &str, scene: &str) -> String {
    format!("{model}_{scene}")
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` from the content hash and the export settings.
fn guid(content_hash: u64, settings: &str) -> String {
    let h2 = bgdsl_codegen::content_hash(settings) ^ content_hash.rotate_left(29);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        content_hash >> 32,
        (content_hash >> 16) & 0xffff,
        content_hash & 0xffff,
        h2 >> 48,
        h2 & 0xffff_ffff_ffff
    )
}

/// Units where the model says them: a field's ports are mechanical DOFs of a mesh.
fn state_unit(name: &str, kind: StateKind) -> Option<&'static str> {
    if !name.contains('[') {
        return None;
    }
    Some(match kind {
        StateKind::Displacement => "m",
        StateKind::Momentum => "N.s",
    })
}

fn output_unit(name: &str) -> Option<&'static str> {
    if name.ends_with(".ux") || name.ends_with(".uy") {
        Some("m")
    } else if name == "energy" {
        Some("J")
    } else if name == "power" || name == "dissipation" {
        Some("W")
    } else {
        None
    }
}

/// The modelDescription.xml contents for a scene.
/// The model's parameters with their values in this scene, sorted by name.
pub fn constants(compiled: &bgdsl_codegen::Compiled, eq: &SceneEquations) -> Vec<(String, f64)> {
    let mut v: Vec<(String, f64)> = compiled
        .model
        .scenes
        .iter()
        .find(|s| s.name == eq.scene)
        .map(|s| s.params.iter().map(|(k, v)| (k.clone(), *v)).collect())
        .unwrap_or_default();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

pub fn description(
    compiled: &bgdsl_codegen::Compiled,
    eq: &SceneEquations,
    id: &str,
    guid: &str,
    cs: Option<(Method, Option<f64>, f64)>,
    me: bool,
) -> Description {
    let x0: Vec<f64> = eq.states.iter().map(|s| s.initial).collect();
    let states = eq
        .states
        .iter()
        .zip(&x0)
        .map(|(s, &v)| Var {
            name: s.name.clone(),
            unit: state_unit(&s.name, s.kind),
            start: v,
            description: Some(match s.kind {
                StateKind::Displacement => "displacement (C state)".into(),
                StateKind::Momentum => "momentum (I state)".into(),
            }),
        })
        .collect();
    let inputs = eq
        .inputs
        .iter()
        .map(|i| {
            let kind = compiled.model.elements.get(i.element).map(|e| e.kind);
            let field = i.name.contains('[');
            Var {
                name: i.name.clone(),
                unit: match kind {
                    Some(ElementKind::Se) if field => Some("N"),
                    Some(ElementKind::Sf) if field => Some("m/s"),
                    _ => None,
                },
                start: 0.0,
                description: Some(match kind {
                    Some(ElementKind::Sf) => "flow source (Sf = input)".into(),
                    _ => "effort source (Se = input)".into(),
                }),
            }
        })
        .collect();
    let outputs = eq
        .outputs
        .iter()
        .map(|o| Var {
            name: o.name.clone(),
            unit: output_unit(&o.name),
            start: 0.0,
            description: None,
        })
        .collect();
    let horizon = eq.horizon.unwrap_or(10.0);
    Description {
        model_name: compiled.model.name.clone(),
        model_identifier: id.to_string(),
        guid: guid.to_string(),
        description: format!(
            "scene `{}` of bond-graph model `{}` (bgdsl); parameters are folded into the \
             generated code",
            eq.scene, compiled.model.name
        ),
        states,
        inputs,
        outputs,
        constants: constants(compiled, eq)
            .into_iter()
            .map(|(name, value)| Var {
                name,
                unit: None,
                start: value,
                description: Some("parameter (folded into the generated code)".into()),
            })
            .collect(),
        co_simulation: cs.map(|(m, _, _)| CsCaps {
            variable_step: m != Method::Exact,
        }),
        model_exchange: me,
        default_experiment: Some((
            0.0,
            horizon,
            cs.and_then(|c| c.1).or(eq.sample),
            cs.map(|c| c.2),
        )),
    }
}

fn rust_f64(v: f64) -> String {
    format!("{v:?}_f64")
}

/// `bgsim fmu FILE --scene S -o OUT.fmu [--kind cs|me|both] [--precision f64] ...`.
pub fn run(args: &Args) -> Result<(), Failure> {
    let file = args.file.as_str();
    if args.precision != "f64" {
        return Err(Failure(format!(
            "{file}: error: --precision {}: an FMI 2.0 fmi2Real is a double; export in f64 \
             (`--precision f64`, the default)",
            args.precision
        )));
    }
    let text = crate::read_model(file)?;
    let compiled = crate::compile(file, &text)?;
    let names: Vec<&str> = compiled.scenes.iter().map(|s| s.scene.as_str()).collect();
    let scene = crate::choose_scene(file, &compiled.model.name, &names, args.scene.as_deref())?;
    let Some(eq) = compiled.scene(scene) else {
        return Err(Failure(format!("{file}: error: no scene `{scene}`")));
    };
    let (method, step) = co_simulation_method(args, eq)?;
    let cs = matches!(args.kind, FmuKind::Cs | FmuKind::Both);
    let me = matches!(args.kind, FmuKind::Me | FmuKind::Both);
    let id = model_identifier(&compiled.model.name, scene);
    let hash = bgdsl_codegen::content_hash(&text);
    let settings = format!(
        "{scene}\0{:?}\0{}\0{step:?}\0{}\0{}",
        args.kind,
        method.name(),
        args.rtol,
        args.atol
    );
    let guid = guid(hash, &settings);
    let desc = description(
        &compiled,
        eq,
        &id,
        &guid,
        cs.then_some((method, step, args.rtol)),
        me,
    );
    let scene_src = scene_source(file, &compiled, eq, hash)?;
    let root = workspace_root();
    if !root.join("fmi").join("Cargo.toml").is_file() {
        return Err(Failure(format!(
            "{file}: error: the bgdsl workspace this bgsim was built from ({}) is not there; \
             `bgsim fmu` builds the FMU against its bgdsl and bgdsl-fmi crates: run bgsim \
             from a checkout of the workspace",
            root.display()
        )));
    }
    let dir = args
        .build_dir
        .clone()
        .unwrap_or_else(|| root.join("target").join("fmu").join(&id));
    let mk = |p: &Path| {
        std::fs::create_dir_all(p).map_err(|e| {
            Failure(format!(
                "{}: error: cannot create the FMU crate directory: {e}",
                p.display()
            ))
        })
    };
    mk(&dir.join("src"))?;
    let cs_src = cs.then(|| co_simulation_source(method, step, args));
    let lib = lib_source(&compiled, eq, &guid, cs_src, me);
    write_whole(
        &dir.join("Cargo.toml"),
        manifest(file, scene, &id, &root).as_bytes(),
    )?;
    write_whole(&dir.join("src").join("scene.rs"), scene_src.as_bytes())?;
    write_whole(&dir.join("src").join("lib.rs"), lib.as_bytes())?;
    let xml = desc.to_xml();
    write_whole(&dir.join("modelDescription.xml"), xml.as_bytes())?;

    let target_dir = root.join("target").join("fmu").join("target");
    let so = build(&dir, &target_dir, &id)?;
    package(&args.out, &so, &id, xml)?;
    eprintln!(
        "wrote {} (model identifier {id}, GUID {guid}; {}{}{})",
        args.out.display(),
        if cs {
            format!(
                "co-simulation with {}{}",
                method.name(),
                step.map_or(String::new(), |h| format!(" by {h} s"))
            )
        } else {
            String::new()
        },
        if cs && me { ", " } else { "" },
        if me { "model exchange" } else { "" }
    );
    Ok(())
}

/// The co-simulation method (`--method`, else `exact` for a linear, autonomous scene and
/// `rodas4` otherwise) and its step (`--step`, else for `exact` and fixed-step methods the
/// scene's `sample`, else horizon/100); errors for a method or settings that cannot work.
fn co_simulation_method(
    args: &Args,
    eq: &SceneEquations,
) -> Result<(Method, Option<f64>), Failure> {
    let (file, scene) = (args.file.as_str(), eq.scene.as_str());
    let linear_autonomous = eq.linear && eq.autonomous;
    let method = args.method.unwrap_or(if linear_autonomous {
        Method::Exact
    } else {
        Method::Rodas4
    });
    if method == Method::Exact && !linear_autonomous {
        return Err(Failure(format!(
            "{file}: error: --method exact: scene `{scene}` is not linear and autonomous; \
             choose an adaptive method such as rodas4"
        )));
    }
    if let Some(h) = args.step.filter(|h| !(*h > 0.0 && h.is_finite())) {
        return Err(Failure(format!(
            "{file}: error: --step {h}: must be positive and finite"
        )));
    }
    if !(args.rtol > 0.0 && args.rtol.is_finite() && args.atol >= 0.0 && args.atol.is_finite()) {
        return Err(Failure(format!(
            "{file}: error: --rtol must be positive and --atol non-negative, both finite"
        )));
    }
    let horizon = eq.horizon.unwrap_or(10.0);
    let step = if method.is_adaptive() {
        args.step
    } else {
        Some(args.step.or(eq.sample).unwrap_or(horizon / 100.0))
    };
    Ok((method, step))
}

/// The scene's generated module (this scene only), as `bgsim generate` writes it.
fn scene_source(
    file: &str,
    compiled: &bgdsl_codegen::Compiled,
    eq: &SceneEquations,
    hash: u64,
) -> Result<String, Failure> {
    let opts = EmitOptions {
        precision: Precision::F64,
        ..EmitOptions::default()
    };
    let extra = quote_extra(file, hash);
    let tokens = bgdsl_codegen::emit::emit_model(
        &compiled.model.name,
        std::slice::from_ref(eq),
        extra,
        &opts,
    );
    match syn::parse2::<syn::File>(tokens) {
        Ok(f) => Ok(prettyplease::unparse(&f)),
        Err(e) => Err(Failure(format!(
            "{file}: error: internal error: the emitted scene does not parse: {e}"
        ))),
    }
}

/// The FMU crate's `Cargo.toml`: `bgdsl` and `bgdsl-fmi` by path, a workspace of its own.
fn manifest(file: &str, scene: &str, id: &str, root: &Path) -> String {
    let path_dep = |p: &Path| p.display().to_string().replace('\\', "/");
    format!(
        "# Written by `bgsim fmu {file} --scene {scene}`; rewritten on every export.\n\
         [package]\nname = \"{id}\"\nversion = \"0.1.0\"\nedition = \"2024\"\npublish = false\n\n\
         [lib]\ncrate-type = [\"cdylib\"]\npath = \"src/lib.rs\"\n\n\
         [dependencies]\nbgdsl = {{ path = \"{}\", default-features = false }}\n\
         bgdsl-fmi = {{ path = \"{}\" }}\n\n\
         [profile.release]\npanic = \"unwind\"\nopt-level = 2\n\n\
         # Not a member of the bgdsl workspace above it.\n[workspace]\n",
        path_dep(&root.join("bgdsl")),
        path_dep(&root.join("fmi")),
    )
}

/// The `bgdsl_fmi::CoSimulation` of the FMU, as Rust source.
fn co_simulation_source(method: Method, step: Option<f64>, args: &Args) -> String {
    format!(
        "Some(::bgdsl_fmi::CoSimulation {{ method: ::bgdsl::integrate::Method::{:?}, step: {}, rtol: {}, atol: {} }})",
        method,
        match step {
            Some(h) => format!("Some({})", rust_f64(h)),
            None => "None".into(),
        },
        rust_f64(args.rtol),
        rust_f64(args.atol)
    )
}

/// The FMU crate's `src/lib.rs`: one `static bgdsl_fmi::Fmu` and its C entry points.
/// `cs_src` is the co-simulation as [`co_simulation_source`] writes it, `None` without one.
fn lib_source(
    compiled: &bgdsl_codegen::Compiled,
    eq: &SceneEquations,
    guid: &str,
    cs_src: Option<String>,
    me: bool,
) -> String {
    let (model_mod, scene) = (&compiled.model.name, &eq.scene);
    let cs_src = cs_src.unwrap_or_else(|| "None".into());
    let consts = constants(compiled, eq)
        .iter()
        .map(|(k, v)| format!("({k:?}, {})", rust_f64(*v)))
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        "//! FMI 2.0 FMU of scene `{scene}` of model `{model_mod}`, written by `bgsim fmu`.\n\
         //! `scene.rs` is the generated simulator; the C entry points come from bgdsl-fmi.\n\
         #![allow(dead_code)]\n\n\
         #[allow(clippy::all)]\nmod scene;\n\n\
         static FMU: ::bgdsl_fmi::Fmu = ::bgdsl_fmi::Fmu {{\n    \
             guid: \"{guid}\",\n    \
             system: &scene::{model_mod}::{scene}::Scene,\n    \
             input_names: &scene::{model_mod}::{scene}::INPUT_NAMES,\n    \
             constants: &[{consts}],\n    \
             co_simulation: {cs_src},\n    \
             model_exchange: {me},\n}};\n\n\
         ::bgdsl_fmi::export_fmi2!(FMU);\n"
    )
}

/// Zips `modelDescription.xml` and the built library `so` into the FMU at `out`.
fn package(out: &Path, so: &Path, id: &str, xml: String) -> Result<(), Failure> {
    let binary = std::fs::read(so).map_err(|e| {
        Failure(format!(
            "{}: error: cannot read the built library: {e}",
            so.display()
        ))
    })?;
    let fmu = zip_stored(&[
        ("modelDescription.xml".into(), xml.into_bytes()),
        (format!("binaries/linux64/{id}.so"), binary),
    ])
    .map_err(|e| Failure(format!("{}: error: cannot zip the FMU: {e}", out.display())))?;
    write_whole(out, &fmu)
}

fn quote_extra(file: &str, hash: u64) -> proc_macro2::TokenStream {
    let source = file.to_string();
    quote::quote! {
        /// The model file this code was generated from.
        pub const SOURCE: &str = #source;
        /// FNV-1a hash of the model file's content.
        pub const CONTENT_HASH: u64 = #hash;
    }
}

/// `cargo build --release` of the FMU crate; returns the path of the shared library.
fn build(dir: &Path, target_dir: &Path, id: &str) -> Result<PathBuf, Failure> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let run = |offline: bool| {
        let mut c = Command::new(&cargo);
        c.arg("build")
            .arg("--release")
            .arg("--quiet")
            .arg("--manifest-path")
            .arg(dir.join("Cargo.toml"))
            .arg("--target-dir")
            .arg(target_dir);
        if offline {
            c.arg("--offline");
        }
        c.output()
    };
    let out = run(true).map_err(|e| {
        Failure(format!(
            "{}: error: cannot run cargo to build the FMU: {e}; bgsim fmu needs cargo on PATH \
             (or in $CARGO)",
            dir.display()
        ))
    })?;
    let out = if out.status.success() {
        out
    } else {
        let stderr = String::from_utf8_lossy(&out.stderr);
        if stderr.contains("offline") || stderr.contains("no matching package") {
            eprintln!("the offline build could not resolve its dependencies; retrying online");
            run(false).map_err(|e| Failure(format!("{}: error: {e}", dir.display())))?
        } else {
            out
        }
    };
    if !out.status.success() {
        return Err(Failure(format!(
            "{}: error: building the FMU crate failed:\n{}",
            dir.display(),
            String::from_utf8_lossy(&out.stderr)
        )));
    }
    let so = target_dir.join("release").join(format!("lib{id}.so"));
    if !so.is_file() {
        return Err(Failure(format!(
            "{}: error: cargo succeeded but {} is missing (FMUs are built for linux64 only)",
            dir.display(),
            so.display()
        )));
    }
    Ok(so)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_is_stable_well_formed_and_follows_content_and_settings() {
        let g = guid(0x0123_4567_89ab_cdef, "case1\0Both\0exact");
        assert_eq!(g, guid(0x0123_4567_89ab_cdef, "case1\0Both\0exact"));
        assert_ne!(g, guid(0x0123_4567_89ab_cdee, "case1\0Both\0exact"));
        assert_ne!(g, guid(0x0123_4567_89ab_cdef, "case1\0Cs\0exact"));
        let inner = g
            .strip_prefix('{')
            .and_then(|s| s.strip_suffix('}'))
            .unwrap();
        let parts: Vec<usize> = inner.split('-').map(str::len).collect();
        assert_eq!(parts, [8, 4, 4, 4, 12]);
        assert!(inner.chars().all(|c| c == '-' || c.is_ascii_hexdigit()));
        assert!(g.starts_with("{01234567-89ab-cdef-"));
    }

    #[test]
    fn description_of_the_driven_pad_names_units_and_inputs() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let text = std::fs::read_to_string(root.join("models/fingertip_driven.bg")).unwrap();
        let c = bgdsl_codegen::compile_text(&text).unwrap();
        let eq = c.scene("driven").unwrap();
        let d = description(
            &c,
            eq,
            "fingertip_driven_driven",
            "{g}",
            Some((Method::Exact, Some(0.1), 1e-8)),
            true,
        );
        let inputs: Vec<(&str, Option<&str>)> =
            d.inputs.iter().map(|v| (v.name.as_str(), v.unit)).collect();
        assert_eq!(
            inputs,
            [("load[r4.x]", Some("N")), ("load[r4.y]", Some("N"))]
        );
        assert!(
            d.states
                .iter()
                .all(|s| s.unit == Some(if s.name.ends_with(".p") { "N.s" } else { "m" }))
        );
        assert_eq!(d.outputs[1].name, "r4.uy");
        assert_eq!(d.outputs[1].unit, Some("m"));
        assert_eq!(
            d.default_experiment,
            Some((0.0, 3.0, Some(0.1), Some(1e-8)))
        );
        assert_eq!(
            d.co_simulation,
            Some(CsCaps {
                variable_step: false
            })
        );
        assert_eq!(model_identifier("a-b", "c d"), "a_b_c_d");
    }
}
