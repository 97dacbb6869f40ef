//! The simulators compiled into bgsim and the studies, and the choice between them and the
//! run-time twin (which scenes run generated code, which only on the twin).
//!
//! Every model in [`MODELS`] is compiled by `bgdsl::model!(file = ...)` when this crate is
//! built;
//! its entry records the content hash of the file it was compiled from, so a model file that
//! changed since is detected and never simulated by stale code. Adding a model is one line in
//! the `compiled_models!` invocation below: its module name, its path relative to studies/ and its
//! scenes (a scene listed that does not exist fails to compile; one left out fails a test).

use bgdsl::System;

/// One scene of a compiled-in model.
pub struct CompiledScene {
    pub name: &'static str,
    pub system: &'static (dyn System + Sync),
    pub horizon: Option<f64>,
    pub sample: Option<f64>,
}

/// A model compiled into bgsim (through this crate).
pub struct CompiledModel {
    pub name: &'static str,
    /// The path the macro read (relative to studies/).
    pub source: &'static str,
    /// `bgdsl_codegen::content_hash` of the file's text at build time.
    pub content_hash: u64,
    /// The scene names the macro emitted, in declaration order.
    pub scene_names: &'static [&'static str],
    pub scenes: &'static [CompiledScene],
}

impl CompiledModel {
    /// The file the macro read, as a path on the machine bgsim was built on.
    pub fn source_path(&self) -> std::path::PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(self.source)
    }

    pub fn scene(&self, name: &str) -> Option<&CompiledScene> {
        self.scenes.iter().find(|s| s.name == name)
    }
}

macro_rules! compiled_models {
    ($($model:ident = $path:tt [$($scene:ident),* $(,)?];)*) => {
        /// The generated simulators, one module per model.
        pub mod generated {
            $(bgdsl::model!(file = $path);)*
        }

        /// Every compiled-in model.
        pub static MODELS: &[CompiledModel] = &[$(CompiledModel {
            name: stringify!($model),
            source: generated::$model::SOURCE,
            content_hash: generated::$model::CONTENT_HASH,
            scene_names: generated::$model::SCENES,
            scenes: &[$(CompiledScene {
                name: stringify!($scene),
                system: &generated::$model::$scene::Scene,
                horizon: generated::$model::$scene::HORIZON,
                sample: generated::$model::$scene::SAMPLE,
            }),*],
        }),*];
    };
}

compiled_models! {
    dc_motor = "../models/dc_motor.bg" [nominal, no_load, coast, switched, driven];
    duffing = "../models/duffing.bg" [nominal, free, conservative, softening, driven];
    fingertip = "../models/fingertip.bg" [case1, case3_undamped, case3_damped, case4, case5];
    hydraulic_piston = "../models/hydraulic_piston.bg" [nominal, frictionless, large_piston, driven];
    mass_spring_damper = "../models/mass_spring_damper.bg" [nominal, undamped, driven, heavy];
    parallel_capacitors = "../models/parallel_capacitors.bg" [nominal, discharge, unequal, driven];
    quarter_car = "../models/quarter_car.bg" [nominal, bump, passive_free, driven];
    rc_loads = "../models/rc_loads.bg" [step, step_off_grid, pulse, ramp, late_pulse, sine];
    series_rlc = "../models/series_rlc.bg" [nominal, lossless, sine, driven];
    two_mass_loads = "../models/two_mass_loads.bg" [mixed, piecewise, smooth];
}

/// The compiled-in model of that name.
pub fn by_name(name: &str) -> Option<&'static CompiledModel> {
    MODELS.iter().find(|m| m.name == name)
}

/// The compiled-in model built from exactly this text, if any.
pub fn by_hash(hash: u64) -> Option<&'static CompiledModel> {
    MODELS.iter().find(|m| m.content_hash == hash)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scene_of_every_model_is_registered() {
        for m in MODELS {
            let listed: Vec<&str> = m.scenes.iter().map(|s| s.name).collect();
            assert_eq!(listed, m.scene_names, "scenes of `{}`", m.name);
        }
    }

    #[test]
    fn compiled_hashes_match_the_model_files() {
        // A failure here means bgsim was built from other model files than those on disk.
        for m in MODELS {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(m.source);
            let text = std::fs::read_to_string(&path).unwrap();
            assert_eq!(
                bgdsl_codegen::content_hash(&text),
                m.content_hash,
                "{}",
                m.name
            );
        }
    }
}
