//! The workspace's structure rules, checked on its sources (parsed with `syn`, line numbers from
//! proc-macro2's `span-locations`):
//!
//! - no file in `codegen/src` over [`MAX_CODEGEN_FILE_LINES`] lines;
//! - no function or method over [`MAX_FN_LINES`] lines (from `fn` to its closing brace; a
//!   closure counts toward the function it is in) outside `generated/` and `target/`;
//! - no import cycle among the files of one crate: an edge goes from a module file to every
//!   module file it names (`use crate::…`, `super::…`, `self::…`, a child module's path, in
//!   `use` items and in code alike). An edge from a module to one of its ancestors is left out
//!   (a child using its parent's items is the normal pattern); any cycle that remains fails.
//!
//! Each failure names the file and the item.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use proc_macro2::{Delimiter, Punct, Spacing, TokenStream, TokenTree};
use syn::spanned::Spanned;

const MAX_CODEGEN_FILE_LINES: usize = 700;
const MAX_FN_LINES: usize = 150;

/// Folders never read: build output, checked-in generated code, and trybuild's compile-fail
/// cases (each a deliberately broken program).
const SKIPPED: &[&str] = &["target", "generated", ".git", "ui/cases"];

/// Every `.rs` file below `dir`, as paths relative to `root`, in order.
fn rust_files(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.filter_map(Result::ok).map(|e| e.path()).collect();
    entries.sort();
    for path in entries {
        let rel = path
            .strip_prefix(root)
            .expect("below the root")
            .to_path_buf();
        let rel_text = rel.to_string_lossy().replace('\\', "/");
        if SKIPPED.iter().any(|s| rel_text == *s) {
            continue;
        }
        if path.is_dir() {
            rust_files(root, &path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(rel);
        }
    }
}

fn parse(root: &Path, rel: &Path) -> Result<(String, syn::File), String> {
    let text = std::fs::read_to_string(root.join(rel)).map_err(|e| e.to_string())?;
    let file = syn::parse_file(&text).map_err(|e| {
        let at = e.span().start();
        format!("{}:{}:{}: {e}", rel.display(), at.line, at.column + 1)
    })?;
    Ok((text, file))
}

/// The functions of `items` (free, in impls and traits, in inline modules) with their first and
/// last lines, named `path::name`.
fn functions(items: &[syn::Item], prefix: &str, out: &mut Vec<(String, usize, usize)>) {
    let lines = |sig: &syn::Signature, end: proc_macro2::Span| {
        (sig.fn_token.span().start().line, end.end().line)
    };
    for item in items {
        match item {
            syn::Item::Fn(f) => {
                let (a, b) = lines(&f.sig, f.block.span());
                out.push((format!("{prefix}{}", f.sig.ident), a, b));
            }
            syn::Item::Impl(imp) => {
                let ty = &imp.self_ty;
                let ty = quote::quote!(#ty).to_string().replace(' ', "");
                for it in &imp.items {
                    if let syn::ImplItem::Fn(f) = it {
                        let (a, b) = lines(&f.sig, f.block.span());
                        out.push((format!("{prefix}{ty}::{}", f.sig.ident), a, b));
                    }
                }
            }
            syn::Item::Trait(t) => {
                for it in &t.items {
                    if let syn::TraitItem::Fn(f) = it
                        && let Some(block) = &f.default
                    {
                        let (a, b) = lines(&f.sig, block.span());
                        out.push((format!("{prefix}{}::{}", t.ident, f.sig.ident), a, b));
                    }
                }
            }
            syn::Item::Mod(m) => {
                if let Some((_, inner)) = &m.content {
                    functions(inner, &format!("{prefix}{}::", m.ident), out);
                }
            }
            _ => {}
        }
    }
}

/// A crate's module file: its path from the crate root (`["report", "render"]`) and whether
/// its children live in its own folder (`lib.rs`, `main.rs`, `mod.rs`, a root file).
struct ModuleFile {
    path: Vec<String>,
    mod_rs: bool,
}

/// The `mod NAME;` declarations of a file (with a `#[path]` where one is given).
fn declared_modules(file: &syn::File) -> Vec<(String, Option<String>)> {
    let mut out = Vec::new();
    for item in &file.items {
        if let syn::Item::Mod(m) = item
            && m.content.is_none()
        {
            let path = m.attrs.iter().find_map(|a| {
                let syn::Meta::NameValue(nv) = &a.meta else {
                    return None;
                };
                if !nv.path.is_ident("path") {
                    return None;
                }
                match &nv.value {
                    syn::Expr::Lit(syn::ExprLit {
                        lit: syn::Lit::Str(s),
                        ..
                    }) => Some(s.value()),
                    _ => None,
                }
            });
            out.push((m.ident.to_string(), path));
        }
    }
    out
}

/// The module tree of one crate root: every file reached through `mod` declarations.
fn module_tree(root: &Path, crate_root: &Path) -> BTreeMap<PathBuf, ModuleFile> {
    let mut tree = BTreeMap::new();
    let mut todo = vec![(
        crate_root.to_path_buf(),
        ModuleFile {
            path: Vec::new(),
            mod_rs: true,
        },
    )];
    while let Some((rel, module)) = todo.pop() {
        let Ok((_, file)) = parse(root, &rel) else {
            continue;
        };
        let dir = rel.parent().unwrap_or(Path::new("")).to_path_buf();
        let own_dir = if module.mod_rs {
            dir.clone()
        } else {
            dir.join(rel.file_stem().expect("a file name"))
        };
        for (name, explicit) in declared_modules(&file) {
            let mut path = module.path.clone();
            path.push(name.clone());
            let candidates = match explicit {
                Some(p) => vec![(dir.join(p), false)],
                None => vec![
                    (own_dir.join(format!("{name}.rs")), false),
                    (own_dir.join(&name).join("mod.rs"), true),
                ],
            };
            if let Some((child, mod_rs)) =
                candidates.into_iter().find(|(c, _)| root.join(c).is_file())
            {
                let child = normalize(&child);
                if !tree.contains_key(&child) {
                    todo.push((child, ModuleFile { path, mod_rs }));
                }
            }
        }
        tree.insert(rel, module);
    }
    tree
}

/// `a/b/../c` as `a/c`.
fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// Every path a token stream names that starts at `crate`, `super`, `self` or one of the
/// module's children, resolved to module paths from the crate root; `use` trees (`a::{b, c}`)
/// are expanded. `inline` is the chain of inline modules (`mod tests { ... }`) the tokens sit in.
fn named_paths(
    tokens: TokenStream,
    module: &[String],
    inline: &[String],
    children: &BTreeSet<String>,
    out: &mut Vec<Vec<String>>,
) {
    let tokens: Vec<TokenTree> = tokens.into_iter().collect();
    let mut i = 0;
    while i < tokens.len() {
        match &tokens[i] {
            TokenTree::Group(g) => {
                named_paths(g.stream(), module, inline, children, out);
            }
            TokenTree::Ident(id) if id == "mod" => {
                if let (Some(TokenTree::Ident(name)), Some(TokenTree::Group(body))) =
                    (tokens.get(i + 1), tokens.get(i + 2))
                    && body.delimiter() == Delimiter::Brace
                {
                    let mut deeper = inline.to_vec();
                    deeper.push(name.to_string());
                    named_paths(body.stream(), module, &deeper, &BTreeSet::new(), out);
                    i += 3;
                    continue;
                }
            }
            TokenTree::Ident(id) => {
                let first = id.to_string();
                let preceded_by_colons =
                    i >= 1 && matches!(&tokens[i - 1], TokenTree::Punct(p) if p.as_char() == ':');
                if !preceded_by_colons && is_colons(&tokens, i + 1) {
                    let here: Vec<String> = module.iter().chain(inline).cloned().collect();
                    let start = match first.as_str() {
                        "crate" => Some(Vec::new()),
                        "self" => Some(here),
                        "super" => Some(here[..here.len().saturating_sub(1)].to_vec()),
                        name if inline.is_empty() && children.contains(name) => {
                            Some([here, vec![name.to_string()]].concat())
                        }
                        _ => None,
                    };
                    if let Some(start) = start {
                        i = path_tail(&tokens, i + 1, start, out);
                        continue;
                    }
                }
            }
            TokenTree::Punct(_) | TokenTree::Literal(_) => {}
        }
        i += 1;
    }
}

fn is_colons(tokens: &[TokenTree], i: usize) -> bool {
    matches!((tokens.get(i), tokens.get(i + 1)),
        (Some(TokenTree::Punct(a)), Some(TokenTree::Punct(b))) if a.as_char() == ':' && b.as_char() == ':')
}

/// Reads `:: seg :: seg ...` (or a `{...}` use group) after `path`; returns the index after it.
fn path_tail(
    tokens: &[TokenTree],
    mut i: usize,
    mut path: Vec<String>,
    out: &mut Vec<Vec<String>>,
) -> usize {
    while is_colons(tokens, i) {
        match tokens.get(i + 2) {
            Some(TokenTree::Ident(seg)) => {
                let seg = seg.to_string();
                match seg.as_str() {
                    "super" => {
                        path.pop();
                    }
                    "self" => {}
                    _ => path.push(seg),
                }
                i += 3;
            }
            Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Brace => {
                // `{a::b, c, self, *}`: each part continues the path.
                let inner: Vec<TokenTree> = g.stream().into_iter().collect();
                for part in inner.split(|t| matches!(t, TokenTree::Punct(p) if p.as_char() == ','))
                {
                    match part.first() {
                        None => {}
                        Some(TokenTree::Ident(s)) if s == "self" => out.push(path.clone()),
                        Some(_) => {
                            let mut continued = vec![
                                TokenTree::Punct(Punct::new(':', Spacing::Joint)),
                                TokenTree::Punct(Punct::new(':', Spacing::Alone)),
                            ];
                            continued.extend(part.iter().cloned());
                            path_tail(&continued, 0, path.clone(), out);
                        }
                    }
                }
                return i + 3;
            }
            _ => break,
        }
    }
    out.push(path);
    i
}

/// The module file a path lands in: the longest prefix that is a file of the crate.
fn file_of<'a>(
    path: &[String],
    by_path: &'a BTreeMap<Vec<String>, PathBuf>,
) -> Option<&'a PathBuf> {
    (0..=path.len()).rev().find_map(|k| by_path.get(&path[..k]))
}

/// The edges between the files of one crate, ancestor edges left out.
fn import_edges(
    root: &Path,
    tree: &BTreeMap<PathBuf, ModuleFile>,
) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let by_path: BTreeMap<Vec<String>, PathBuf> = tree
        .iter()
        .map(|(f, m)| (m.path.clone(), f.clone()))
        .collect();
    let mut edges: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::new();
    for (rel, module) in tree {
        let Ok((text, file)) = parse(root, rel) else {
            continue;
        };
        let children: BTreeSet<String> = declared_modules(&file)
            .into_iter()
            .map(|(n, _)| n)
            .collect();
        let tokens: TokenStream = text.parse().expect("a file syn parsed lexes");
        let mut paths = Vec::new();
        named_paths(tokens, &module.path, &[], &children, &mut paths);
        for p in paths {
            let Some(target) = file_of(&p, &by_path) else {
                continue;
            };
            let target_path = &tree[target].path;
            let ancestor = module.path.starts_with(target_path);
            if target != rel && !ancestor {
                edges.entry(rel.clone()).or_default().insert(target.clone());
            }
        }
    }
    edges
}

/// The strongly connected components with more than one file (Tarjan).
fn cycles(edges: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<Vec<PathBuf>> {
    struct State<'a> {
        edges: &'a BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        index: BTreeMap<&'a PathBuf, usize>,
        low: BTreeMap<&'a PathBuf, usize>,
        stack: Vec<&'a PathBuf>,
        on_stack: BTreeSet<&'a PathBuf>,
        found: Vec<Vec<PathBuf>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a PathBuf) {
        let n = s.index.len();
        s.index.insert(v, n);
        s.low.insert(v, n);
        s.stack.push(v);
        s.on_stack.insert(v);
        let edges = s.edges;
        if let Some(next) = edges.get(v) {
            for w in next {
                if !s.index.contains_key(w) {
                    visit(s, w);
                    let lw = s.low[w];
                    let lv = s.low.get_mut(v).expect("visited");
                    *lv = (*lv).min(lw);
                } else if s.on_stack.contains(w) {
                    let iw = s.index[w];
                    let lv = s.low.get_mut(v).expect("visited");
                    *lv = (*lv).min(iw);
                }
            }
        }
        if s.low[v] == s.index[v] {
            let mut component = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on_stack.remove(w);
                component.push(w.clone());
                if w == v {
                    break;
                }
            }
            if component.len() > 1 {
                component.sort();
                s.found.push(component);
            }
        }
    }
    let mut s = State {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        found: Vec::new(),
    };
    for v in edges.keys() {
        if !s.index.contains_key(v) {
            visit(&mut s, v);
        }
    }
    s.found
}

/// The crate roots: `src/lib.rs`, `src/main.rs`, `src/bin/*.rs`, `tests/*.rs`, `tests/*/main.rs`
/// (the one-binary suites), `benches/*.rs` of every package in the tree.
fn crate_roots(files: &[PathBuf]) -> Vec<PathBuf> {
    files
        .iter()
        .filter(|f| {
            let parts: Vec<_> = f.iter().map(|c| c.to_string_lossy().into_owned()).collect();
            let n = parts.len();
            let name = parts[n - 1].as_str();
            let parent = if n >= 2 { parts[n - 2].as_str() } else { "" };
            let grand = if n >= 3 { parts[n - 3].as_str() } else { "" };
            (parent == "src" && (name == "lib.rs" || name == "main.rs"))
                || (parent == "bin" && grand == "src")
                || ((parent == "tests" || parent == "benches") && n >= 2)
                || (grand == "tests" && name == "main.rs")
        })
        .cloned()
        .collect()
}

#[test]
fn sources_keep_to_the_size_and_import_rules() {
    let root = bgdsl_studies::common::workspace_root();
    let mut files = Vec::new();
    rust_files(&root, &root, &mut files);
    assert!(
        files.len() > 50,
        "found only {} source files under {}",
        files.len(),
        root.display()
    );
    let mut failures = Vec::new();

    for rel in &files {
        let (text, file) = match parse(&root, rel) {
            Ok(parsed) => parsed,
            Err(e) => {
                failures.push(format!("{e}: cannot parse"));
                continue;
            }
        };
        let lines = text.lines().count();
        if rel.starts_with("codegen/src") && lines > MAX_CODEGEN_FILE_LINES {
            failures.push(format!(
                "{}: {lines} lines, more than {MAX_CODEGEN_FILE_LINES} for a file in codegen/src",
                rel.display()
            ));
        }
        let mut fns = Vec::new();
        functions(&file.items, "", &mut fns);
        for (name, first, last) in fns {
            let n = last + 1 - first;
            if n > MAX_FN_LINES {
                failures.push(format!(
                    "{}:{first}: fn `{name}` has {n} lines, more than {MAX_FN_LINES}",
                    rel.display()
                ));
            }
        }
    }

    for crate_root in crate_roots(&files) {
        let tree = module_tree(&root, &crate_root);
        for cycle in cycles(&import_edges(&root, &tree)) {
            let names: Vec<String> = cycle.iter().map(|f| f.display().to_string()).collect();
            failures.push(format!(
                "{}: import cycle among the files {}",
                crate_root.display(),
                names.join(" <-> ")
            ));
        }
    }

    failures.sort();
    failures.dedup();
    assert!(
        failures.is_empty(),
        "structure rules broken:\n{}",
        failures.join("\n")
    );
}

#[test]
fn a_cycle_between_siblings_is_found_and_a_child_using_its_parent_is_not() {
    let tree: BTreeMap<PathBuf, ModuleFile> = [
        ("lib.rs", vec![]),
        ("a.rs", vec!["a"]),
        ("a/b.rs", vec!["a", "b"]),
        ("a/c.rs", vec!["a", "c"]),
    ]
    .into_iter()
    .map(|(f, p)| {
        (
            PathBuf::from(f),
            ModuleFile {
                path: p.into_iter().map(String::from).collect(),
                mod_rs: false,
            },
        )
    })
    .collect();
    let by_path: BTreeMap<Vec<String>, PathBuf> = tree
        .iter()
        .map(|(f, m)| (m.path.clone(), f.clone()))
        .collect();
    let resolve = |src: &str, module: &[&str], children: &[&str]| {
        let module: Vec<String> = module.iter().map(|s| s.to_string()).collect();
        let children: BTreeSet<String> = children.iter().map(|s| s.to_string()).collect();
        let mut paths = Vec::new();
        named_paths(src.parse().unwrap(), &module, &[], &children, &mut paths);
        paths
            .iter()
            .filter_map(|p| file_of(p, &by_path).cloned())
            .collect::<BTreeSet<_>>()
    };
    // b names c through its parent, and its parent's items; c names b the same way.
    let from_b = resolve(
        "use super::{c::f, Item}; fn g() { super::c::h(); }",
        &["a", "b"],
        &[],
    );
    assert_eq!(
        from_b,
        [PathBuf::from("a.rs"), PathBuf::from("a/c.rs")].into()
    );
    let from_c = resolve(
        "use crate::a::b::X; mod tests { use super::*; }",
        &["a", "c"],
        &[],
    );
    assert_eq!(
        from_c,
        [PathBuf::from("a/b.rs"), PathBuf::from("a/c.rs")].into()
    );
    let from_a = resolve("use b::X; fn f() { c::g(); }", &["a"], &["b", "c"]);
    assert_eq!(
        from_a,
        [PathBuf::from("a/b.rs"), PathBuf::from("a/c.rs")].into()
    );

    let edges: BTreeMap<PathBuf, BTreeSet<PathBuf>> = [
        ("a/b.rs", vec!["a/c.rs"]),
        ("a/c.rs", vec!["a/b.rs"]),
        ("a.rs", vec!["a/b.rs"]),
    ]
    .into_iter()
    .map(|(f, to)| {
        (
            PathBuf::from(f),
            to.into_iter().map(PathBuf::from).collect(),
        )
    })
    .collect();
    assert_eq!(
        cycles(&edges),
        vec![vec![PathBuf::from("a/b.rs"), PathBuf::from("a/c.rs")]]
    );
    let acyclic: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::from([(
        PathBuf::from("a/b.rs"),
        BTreeSet::from([PathBuf::from("a/c.rs")]),
    )]);
    assert!(cycles(&acyclic).is_empty());
}
