//! The form of a scene's derivative, chosen at compile time by a cost model or forced by an
//! option: straight-line code, a dense column-major product ([`super::dense`]), 2 x 2 blocks
//! of state pairs ([`super::blocks`]) or stencil tables ([`super::tables`]). The model estimates nanoseconds per call from the work each form
//! does; its constants are calibrated by `bench/benches/derivative_forms.rs` (docs/PERFORMANCE.md,
//! "Derivative forms chosen by cost").

use super::{DENSE_LIMIT, EmitOptions, count_ops};
use crate::equations::SceneEquations;

/// How the derivative of a scene is emitted: `Auto` chooses per scene by cost, the others
/// force a form where the scene admits it (dense and tables need a linear scene, dense at most
/// [`DENSE_LIMIT`] states).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Form {
    #[default]
    Auto,
    /// Straight-line code of the expression DAG: no loops, no constant arrays.
    Straight,
    /// `dx = c + A x + B u` with `A` dense and column-major, one vectorized axpy per column.
    Dense,
    /// Stencil runs as loops over constant tables, the other rows straight-line or CSR.
    Tables,
    /// `A` in 2 x 2 blocks between state pairs, straight-line 2-lane multiply-adds.
    Blocks,
}

impl Form {
    /// The names the `form` option and `--form` take.
    pub const NAMES: [&'static str; 5] = ["auto", "straight", "dense", "tables", "blocks"];

    pub fn name(self) -> &'static str {
        match self {
            Form::Auto => "auto",
            Form::Straight => "straight",
            Form::Dense => "dense",
            Form::Tables => "tables",
            Form::Blocks => "blocks",
        }
    }

    pub fn from_name(name: &str) -> Option<Form> {
        [
            Form::Auto,
            Form::Straight,
            Form::Dense,
            Form::Tables,
            Form::Blocks,
        ]
        .into_iter()
        .find(|f| f.name() == name)
    }
}

/// Calibration of the model on the fastest samples of the baseline x86-64 build (2 shared
/// cores, AMD EPYC): straight-line and tables from the scaling runs of docs/PERFORMANCE.md
/// (6x2 to 48x16), dense from `sh peers/casadi/forms.sh` on case1 (0.154 ns per entry under a
/// load that made straight-line 1.19x its quiet 0.105 ns per operation), blocks from
/// `bench/benches/derivative_forms.rs` (its ratio to straight-line on case1 and 12x4, its tie
/// with tables on 24x8, and 3 KB of machine code for case1's 143 parts).
/// `cargo bench -p bgdsl-bench --bench derivative_forms` prints measured / estimated per form.
mod calibration {
    /// Straight-line code: ns per arithmetic operation while the code fits the instruction
    /// cache.
    pub const STRAIGHT_NS_PER_OP: f64 = 0.105;
    /// Bytes of machine code per operation of straight-line code (an SSE2 operation with a
    /// RIP-relative constant operand, and the loads and stores of `x` and `dx`).
    pub const STRAIGHT_BYTES_PER_OP: f64 = 8.0;
    /// The level-1 instruction cache, and the cost of each 64-byte line of code beyond it.
    pub const ICACHE_BYTES: f64 = 32768.0;
    pub const NS_PER_MISSED_LINE: f64 = 3.0;
    /// Dense form: ns per entry of the `N x N` product, and per call.
    pub const DENSE_NS_PER_ENTRY: f64 = 0.13;
    pub const DENSE_NS_FIXED: f64 = 5.0;
    /// Table form: ns per nonzero of `A` and `B`, and per call.
    pub const TABLES_NS_PER_NONZERO: f64 = 0.19;
    pub const TABLES_NS_FIXED: f64 = 8.0;
    /// Block form: ns per 2-lane part (a constant pair times a state pair) or scalar term,
    /// and per call.
    pub const BLOCKS_NS_PER_PART: f64 = 0.2;
    pub const BLOCKS_NS_FIXED: f64 = 3.0;
    /// Bytes of machine code per part (a packed multiply with its constant operand, a packed
    /// add, the pair's load or shuffle).
    pub const BLOCKS_BYTES_PER_PART: f64 = 20.0;
}

/// The model's estimate of each form's time per call (ns); `None` where the scene does not
/// admit the form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Costs {
    pub straight: f64,
    pub dense: Option<f64>,
    pub tables: Option<f64>,
    pub blocks: Option<f64>,
}

/// The form a scene's derivative is emitted in (never `Auto`), why, and the estimates.
#[derive(Clone, Debug, PartialEq)]
pub struct Choice {
    pub form: Form,
    pub why: String,
    pub costs: Costs,
}

/// The cost model's estimates for scene `s`.
pub fn costs(s: &SceneEquations) -> Costs {
    use calibration::*;
    let ops = count_ops(&s.dag, &s.derivative).flops() as f64;
    // Instruction-cache lines beyond the cache for `bytes` of straight-line machine code.
    let missed_lines = |bytes: f64| ((bytes - ICACHE_BYTES) / 64.0).max(0.0);
    let straight =
        STRAIGHT_NS_PER_OP * ops + NS_PER_MISSED_LINE * missed_lines(ops * STRAIGHT_BYTES_PER_OP);
    let n = s.states.len();
    let nonzeros = (s.jacobian.len() + s.input_jacobian.len()) as f64;
    let dense = (s.linear && n <= DENSE_LIMIT)
        .then_some(DENSE_NS_FIXED + DENSE_NS_PER_ENTRY * (n * n) as f64);
    let tables = s
        .linear
        .then_some(TABLES_NS_FIXED + TABLES_NS_PER_NONZERO * nonzeros);
    let blocks = s.linear.then(|| {
        let (parts, lone) = super::blocks::work(s);
        let units = (parts + lone) as f64;
        BLOCKS_NS_FIXED
            + BLOCKS_NS_PER_PART * units
            + NS_PER_MISSED_LINE * missed_lines(units * BLOCKS_BYTES_PER_PART)
    });
    Costs {
        straight,
        dense,
        tables,
        blocks,
    }
}

/// The form `opts` gives scene `s`: a forced form where the scene admits it (else the nearest
/// one it does: dense beyond [`DENSE_LIMIT`] states becomes tables, a nonlinear scene is
/// straight-line); `Auto`: tables above the table threshold (compile time stays bounded), else
/// the form of least estimated cost.
pub fn choose(s: &SceneEquations, opts: &EmitOptions) -> Choice {
    let costs = costs(s);
    let nnz = s.jacobian.len();
    let (form, why) = match opts.form {
        _ if !s.linear => (Form::Straight, "not linear: straight-line only".to_string()),
        Form::Straight => (Form::Straight, "forced".into()),
        Form::Tables => (Form::Tables, "forced".into()),
        Form::Blocks => (Form::Blocks, "forced".into()),
        Form::Dense if costs.dense.is_some() => (Form::Dense, "forced".into()),
        Form::Dense => (
            Form::Tables,
            format!(
                "dense forced, but {} states > {DENSE_LIMIT}",
                s.states.len()
            ),
        ),
        Form::Auto if nnz > opts.table_threshold => (
            Form::Tables,
            format!("{nnz} nonzeros > table threshold {}", opts.table_threshold),
        ),
        Form::Auto => {
            let mut best = (Form::Straight, costs.straight);
            for (f, c) in [
                (Form::Dense, costs.dense),
                (Form::Tables, costs.tables),
                (Form::Blocks, costs.blocks),
            ] {
                if let Some(c) = c.filter(|&c| c < best.1) {
                    best = (f, c);
                }
            }
            (best.0, "least estimated cost".into())
        }
    };
    Choice { form, why, costs }
}

impl Choice {
    /// `form (why; estimated ns: straight 48, dense 413, tables 62)`, for `generate --stats`.
    pub fn describe(&self) -> String {
        let c = &self.costs;
        let mut est = format!("straight {:.0}", c.straight);
        if let Some(d) = c.dense {
            est.push_str(&format!(", dense {d:.0}"));
        }
        if let Some(t) = c.tables {
            est.push_str(&format!(", tables {t:.0}"));
        }
        if let Some(b) = c.blocks {
            est.push_str(&format!(", blocks {b:.0}"));
        }
        format!("{} ({}; estimated ns: {est})", self.form.name(), self.why)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(path: &str) -> SceneEquations {
        let path = format!("{}/../models/{path}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).expect("model file");
        let compiled = crate::compile_text(&text).expect("the model compiles");
        compiled.scenes.into_iter().next().expect("a scene")
    }

    #[test]
    fn the_model_reproduces_the_measured_crossovers() {
        // docs/PERFORMANCE.md, "Table form with stencil runs": straight-line is faster than
        // tables on 6x2 and 12x4, tables from 24x8 on; "The block form": blocks beat
        // straight-line on 6x2 and 12x4 (0.65x, 0.57x) and tie with tables on 24x8 (1.02x).
        // With no table threshold the model picks the same.
        let free = EmitOptions {
            table_threshold: usize::MAX,
            ..EmitOptions::default()
        };
        for (mesh, want) in [
            ("6x2", Form::Blocks),
            ("12x4", Form::Blocks),
            ("24x8", Form::Tables),
        ] {
            let s = scene(&format!("scaling/fingertip_{mesh}.bg"));
            let c = choose(&s, &free);
            assert_eq!(c.form, want, "{mesh}: {}", c.describe());
            assert_eq!(c.why, "least estimated cost");
        }
        // The default threshold still bounds compile time.
        let s = scene("scaling/fingertip_24x8.bg");
        let c = choose(&s, &EmitOptions::default());
        assert_eq!(c.form, Form::Tables);
        assert!(c.why.contains("table threshold 4096"), "{}", c.why);
    }

    #[test]
    fn forced_forms_fall_back_where_the_scene_does_not_admit_them() {
        let force = |form| EmitOptions {
            form,
            ..EmitOptions::default()
        };
        let pad = scene("fingertip.bg");
        for f in [Form::Straight, Form::Dense, Form::Tables, Form::Blocks] {
            assert_eq!(choose(&pad, &force(f)).form, f);
        }
        assert_eq!(choose(&pad, &force(Form::Auto)).form, Form::Blocks);
        let big = scene("scaling/fingertip_12x4.bg");
        let c = choose(&big, &force(Form::Dense));
        assert_eq!(c.form, Form::Tables);
        assert!(c.why.contains("208 states > 64"), "{}", c.why);
        // Duffing is nonlinear: no constant A, straight-line whatever is asked.
        let duffing = scene("duffing.bg");
        for f in Form::NAMES.map(|n| Form::from_name(n).unwrap()) {
            let c = choose(&duffing, &force(f));
            assert_eq!(c.form, Form::Straight, "{}", f.name());
            assert!(
                c.costs.dense.is_none() && c.costs.tables.is_none() && c.costs.blocks.is_none()
            );
        }
        assert_eq!(Form::from_name("sparse"), None);
    }
}
