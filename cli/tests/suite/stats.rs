//! `bgsim generate --stats` counts the derivative's operations from the expression DAG
//! (`bgdsl_codegen::emit::count_ops`); this test counts the `+ - * /` operators in the
//! emitted `derivative` functions instead (the block form's 2-lane helper calls lane by lane)
//! and requires the two to agree.

use std::collections::HashMap;
use std::process::Command;

use syn::visit::Visit;

#[derive(Default, Debug, PartialEq, Eq)]
struct Ops {
    add: usize,
    sub: usize,
    mul: usize,
    div: usize,
}

impl<'ast> Visit<'ast> for Ops {
    fn visit_bin_op(&mut self, op: &'ast syn::BinOp) {
        use syn::BinOp::*;
        match op {
            Add(_) | AddAssign(_) => self.add += 1,
            Sub(_) | SubAssign(_) => self.sub += 1,
            Mul(_) | MulAssign(_) => self.mul += 1,
            Div(_) | DivAssign(_) => self.div += 1,
            _ => {}
        }
    }

    fn visit_expr_call(&mut self, call: &'ast syn::ExprCall) {
        // The block form's 2-lane helpers: `mul` two multiplications, `madd` two of each,
        // `add` two additions (their bodies, items inside `derivative`, are not visited).
        if let syn::Expr::Path(p) = &*call.func
            && let Some(name) = p.path.get_ident()
        {
            match name.to_string().as_str() {
                "mul" => self.mul += 2,
                "madd" => {
                    self.mul += 2;
                    self.add += 2;
                }
                "add" => self.add += 2,
                _ => {}
            }
        }
        syn::visit::visit_expr_call(self, call);
    }

    fn visit_item_fn(&mut self, _: &'ast syn::ItemFn) {}

    fn visit_expr_method_call(&mut self, call: &'ast syn::ExprMethodCall) {
        // A fused multiply-add counts as one multiplication and one addition.
        if call.method == "mul_add" {
            self.add += 1;
            self.mul += 1;
        }
        syn::visit::visit_expr_method_call(self, call);
    }
}

/// Per scene module, the operators of its `fn derivative`.
fn ops_in_source(src: &str) -> HashMap<String, Ops> {
    let file: syn::File = syn::parse_str(src).unwrap();
    let mut out = HashMap::new();
    let mut stack: Vec<&syn::Item> = file.items.iter().collect();
    let mut scene_of: HashMap<*const syn::Item, String> = HashMap::new();
    while let Some(item) = stack.pop() {
        if let syn::Item::Mod(m) = item
            && let Some((_, items)) = &m.content
        {
            for it in items {
                scene_of.insert(it as *const _, m.ident.to_string());
                stack.push(it);
            }
        }
        if let syn::Item::Fn(f) = item
            && f.sig.ident == "derivative"
        {
            let mut ops = Ops::default();
            ops.visit_block(&f.block);
            out.insert(scene_of[&(item as *const _)].clone(), ops);
        }
    }
    out
}

#[test]
fn stats_agree_with_the_emitted_derivative() {
    let models = [
        "../models/mass_spring_damper.bg",
        "../models/fingertip.bg",
        "../models/duffing.bg",
        "../models/dc_motor.bg",
    ];
    let dir = tempfile::tempdir().unwrap();
    for model in models {
        let out = dir.path().join("gen.rs");
        let o = Command::new(env!("CARGO_BIN_EXE_bgsim"))
            .args(["generate", model, "-o", out.to_str().unwrap(), "--stats"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let table = String::from_utf8(o.stdout).unwrap();
        let mut lines = table.lines();
        let header: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
        assert_eq!(
            header,
            [
                "scene", "states", "inputs", "jac_nnz", "form", "add", "sub", "mul", "div"
            ]
        );
        let from_text = ops_in_source(&std::fs::read_to_string(&out).unwrap());
        let mut rows = 0;
        for line in lines.take_while(|l| l.split_whitespace().count() == 9) {
            let f: Vec<&str> = line.split_whitespace().collect();
            let n = |i: usize| f[i].parse::<usize>().unwrap();
            // Below the table threshold: straight-line, or the fingertip's block form.
            assert!(
                f[4] == "straight" || (f[4] == "blocks" && model.ends_with("fingertip.bg")),
                "{model}: form {}",
                f[4]
            );
            let stats = Ops {
                add: n(5),
                sub: n(6),
                mul: n(7),
                div: n(8),
            };
            assert_eq!(stats, from_text[f[0]], "{model} scene {}", f[0]);
            rows += 1;
        }
        assert_eq!(rows, from_text.len(), "{table}");
        assert!(from_text.values().any(|o| o.mul > 0), "{from_text:?}");
    }
}
