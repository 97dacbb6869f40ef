//! Block form for linear scenes: `dx = c(t) + A x + B u` with the states taken two at a time
//! (`x[2j], x[2j+1]`, the `x` and `y` of a mesh node, or a node's two momenta) and `A` cut into
//! the 2 x 2 blocks between such pairs. A block `[[a, b], [c, d]]` acts on the pair `(x0, x1)`
//! as `[a, d] * [x0, x1] + [b, c] * [x1, x0]`: two lane-wise products, one on the pair and one
//! on the pair swapped, so each row pair is a sum of 2-lane multiply-adds that the optimizer
//! keeps in vector registers (one constant load per two nonzeros, half the arithmetic
//! instructions of straight-line code). A block part whose two entries are both zero is
//! skipped. Each row pair is summed in two alternating accumulators (shorter dependency
//! chains), so the result differs from the CSR product in rounding only (reassociation), not
//! to the bit like the dense and table forms.

use super::{lit, tables};
use crate::equations::SceneEquations;
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

/// Row pairs with at least this many block parts sum them in two accumulators.
const TWO_ACCUMULATORS_FROM: usize = 4;

/// The accumulators of a row pair of `parts` parts (at least one).
fn accumulators(parts: usize) -> usize {
    1 + usize::from(parts >= TWO_ACCUMULATORS_FROM)
}

/// One lane-wise product of a row pair: the values for the pair's two rows and the column
/// pair it multiplies, straight or swapped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Part {
    pub values: [f64; 2],
    pub col_pair: usize,
    pub swapped: bool,
}

/// A row pair's work: its 2-lane parts, and per lane the scalar terms `(column, value)` of the
/// blocks where only that lane is nonzero, or one lane is 1 or -1 (no structural zero is
/// computed, no product by 1: those entries are plain terms of their row), in column order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RowPair {
    pub parts: Vec<Part>,
    pub lone: [Vec<(usize, f64)>; 2],
}

/// A value that takes a lane of a 2-lane product.
fn in_lane(v: f64) -> bool {
    v != 0.0 && v.abs() != 1.0
}

/// The row pairs of `A` (rows `2r`, `2r + 1`; a lone last row when `N` is odd), each block's
/// straight part before its swapped one.
pub fn row_pairs(rows: &[Vec<(usize, f64)>]) -> Vec<RowPair> {
    rows.chunks(2)
        .map(|two| {
            // The row pair's nonzero blocks by column pair: `block[k][b]` is the entry of row
            // `2r + k` in column `2j + b` (linear in the nonzeros, whatever `N`).
            let mut blocks: std::collections::BTreeMap<usize, [[f64; 2]; 2]> = Default::default();
            for (k, row) in two.iter().enumerate() {
                for &(col, v) in row {
                    blocks.entry(col / 2).or_default()[k][col % 2] = v;
                }
            }
            let mut pair = RowPair::default();
            for (&j, block) in &blocks {
                let (j0, j1) = (2 * j, 2 * j + 1);
                for (cols, swapped) in [([j0, j1], false), ([j1, j0], true)] {
                    let values = [block[0][cols[0] % 2], block[1][cols[1] % 2]];
                    if values.iter().all(|&v| in_lane(v)) {
                        pair.parts.push(Part {
                            values,
                            col_pair: j,
                            swapped,
                        });
                    } else {
                        for k in 0..2 {
                            if values[k] != 0.0 {
                                pair.lone[k].push((cols[k], values[k]));
                            }
                        }
                    }
                }
            }
            for lone in &mut pair.lone {
                lone.sort_by_key(|&(j, _)| j);
            }
            pair
        })
        .collect()
}

/// The operations of the block form's derivative of scene `s` as emitted (a 2-lane `mul` is
/// two multiplications, `madd` two of each, `add` two additions), for `generate --stats`.
pub fn ops(s: &SceneEquations) -> super::OpCount {
    let (dag, c) = tables::constant_part(s);
    let constant: Option<Vec<f64>> = c.iter().map(|&id| dag.as_const(id)).collect();
    let mut ops = match constant {
        Some(_) => super::OpCount::default(),
        None => super::count_ops(&dag, &c),
    };
    let n = s.states.len();
    for (r, pair) in row_pairs(&tables::matrix_rows(&dag, s)).iter().enumerate() {
        let p = pair.parts.len();
        if p > 0 {
            let accumulators = accumulators(p);
            ops.mul += 2 * p;
            ops.add += 2 * (p - accumulators) + if accumulators == 2 { 2 } else { 0 };
        }
        for (k, lone) in pair.lone.iter().enumerate() {
            let i = 2 * r + k;
            if i >= n {
                continue;
            }
            let mut terms = usize::from(p > 0);
            for (t, &(_, v)) in lone.iter().enumerate() {
                ops.mul += usize::from(v.abs() != 1.0);
                match (t == 0 && p == 0, v < 0.0) {
                    (true, true) => ops.neg += 1,
                    (true, false) => {}
                    (false, true) => ops.sub += 1,
                    (false, false) => ops.add += 1,
                }
                terms += 1;
            }
            match &constant {
                Some(c) if terms > 0 && c[i] < 0.0 => ops.sub += 1,
                Some(c) if terms > 0 && c[i] > 0.0 => ops.add += 1,
                None if terms > 0 => ops.add += 1,
                _ => {}
            }
        }
    }
    ops.mul += s.input_jacobian.len();
    ops.add += s.input_jacobian.len();
    ops
}

/// The work of the block form for scene `s`: its 2-lane products and its scalar terms (the
/// cost model's measure).
pub fn work(s: &SceneEquations) -> (usize, usize) {
    let (dag, _) = tables::constant_part(s);
    row_pairs(&tables::matrix_rows(&dag, s))
        .iter()
        .fold((0, 0), |(p, l), r| {
            (p + r.parts.len(), l + r.lone[0].len() + r.lone[1].len())
        })
}

/// The body of `derivative` in the block form. It needs no item: its constants are inline
/// pairs, and a constant `c` is folded in (no `C0`).
pub fn derivative(s: &SceneEquations, dx_targets: &[TokenStream]) -> TokenStream {
    let n = s.states.len();
    let pairs = n.div_ceil(2);
    let (dag, c) = tables::constant_part(s);
    // A constant `c` is folded into each row pair's sum; a time-dependent one is computed
    // into `dx` first and added to.
    let constant: Option<Vec<f64>> = c.iter().map(|&id| dag.as_const(id)).collect();
    let c_body = match constant {
        Some(_) => quote!(),
        None => tables::constant_term(s, dx_targets).2,
    };
    let pairs_of_a = row_pairs(&tables::matrix_rows(&dag, s));
    let idx = Literal::usize_unsuffixed;
    let state = |i: usize| {
        if i < n {
            let i = idx(i);
            quote!(x[#i])
        } else {
            quote!(0.0)
        }
    };
    let straight = (0..pairs)
        .map(|j| state(2 * j))
        .zip((0..pairs).map(|j| state(2 * j + 1)));
    let (xp, xs): (Vec<TokenStream>, Vec<TokenStream>) = straight
        .map(|(a, b)| (quote!([#a, #b]), quote!([#b, #a])))
        .unzip();
    let np = idx(pairs);
    let uses = |swapped: bool| {
        pairs_of_a
            .iter()
            .flat_map(|r| &r.parts)
            .any(|p| p.swapped == swapped)
    };
    let xp = uses(false).then(|| quote!(let xp: [[Scalar; 2]; #np] = [#(#xp),*];));
    let xs = uses(true).then(|| quote!(let xs: [[Scalar; 2]; #np] = [#(#xs),*];));
    let rows = pairs_of_a.iter().enumerate().map(|(r, pair)| {
        let sum = pair_sum(&pair.parts);
        let lanes: Vec<TokenStream> = (0..2)
            .filter(|k| 2 * r + k < n)
            .map(|k| {
                let i = 2 * r + k;
                let target = &dx_targets[i];
                let lane = idx(k);
                let mut e = sum.is_some().then(|| quote!(a[#lane]));
                for &(j, v) in &pair.lone[k] {
                    let x = state(j);
                    let t = if v.abs() == 1.0 {
                        x
                    } else {
                        let m = lit(v.abs());
                        quote!(#m * #x)
                    };
                    e = Some(match (e, v < 0.0) {
                        (None, false) => t,
                        (None, true) => quote!(-#t),
                        (Some(e), false) => quote!(#e + #t),
                        (Some(e), true) => quote!(#e - #t),
                    });
                }
                match (e, &constant) {
                    (Some(e), Some(c)) if c[i] != 0.0 => {
                        let m = lit(c[i].abs());
                        if c[i] < 0.0 {
                            quote!(#target = #e - #m;)
                        } else {
                            quote!(#target = #e + #m;)
                        }
                    }
                    (Some(e), Some(_)) => quote!(#target = #e;),
                    (Some(e), None) => quote!(#target += #e;),
                    (None, Some(c)) => {
                        let c = lit(c[i]);
                        quote!(#target = #c;)
                    }
                    (None, None) => quote!(),
                }
            })
            .collect();
        let sum = sum.unwrap_or_default();
        quote! { { #sum #(#lanes)* } }
    });
    let b_terms = tables::input_terms(&dag, s);
    // Only the helpers that the row pairs use (no dead code in the emission).
    let longest = pairs_of_a.iter().map(|r| r.parts.len()).max().unwrap_or(0);
    let mul = (longest >= 1).then(|| {
        quote! {
            #[inline(always)]
            fn mul(v: [Scalar; 2], x: [Scalar; 2]) -> [Scalar; 2] {
                [v[0] * x[0], v[1] * x[1]]
            }
        }
    });
    let madd = (longest >= 2).then(|| {
        quote! {
            #[inline(always)]
            fn madd(a: [Scalar; 2], v: [Scalar; 2], x: [Scalar; 2]) -> [Scalar; 2] {
                [a[0] + v[0] * x[0], a[1] + v[1] * x[1]]
            }
        }
    });
    let add = (longest >= TWO_ACCUMULATORS_FROM).then(|| {
        quote! {
            #[inline(always)]
            fn add(a: [Scalar; 2], b: [Scalar; 2]) -> [Scalar; 2] {
                [a[0] + b[0], a[1] + b[1]]
            }
        }
    });
    quote! {
        let _ = (t, &x, &u);
        #mul
        #madd
        #add
        #c_body
        #xp
        #xs
        #(#rows)*
        #b_terms
    }
}

/// `let a = ...;`: the row pair's sum of its parts, in two alternating accumulators from
/// [`TWO_ACCUMULATORS_FROM`] parts on; `None` for a row pair without parts.
fn pair_sum(parts: &[Part]) -> Option<TokenStream> {
    if parts.is_empty() {
        return None;
    }
    let accumulators = accumulators(parts.len());
    let mut code = TokenStream::new();
    for k in 0..accumulators {
        let acc = if accumulators == 1 {
            format_ident!("a")
        } else {
            format_ident!("a{}", k)
        };
        for (t, p) in parts.iter().enumerate().skip(k).step_by(accumulators) {
            let (v0, v1) = (lit(p.values[0]), lit(p.values[1]));
            let j = Literal::usize_unsuffixed(p.col_pair);
            let x = if p.swapped {
                quote!(xs[#j])
            } else {
                quote!(xp[#j])
            };
            code.extend(if t < accumulators {
                quote!(let #acc = mul([#v0, #v1], #x);)
            } else {
                quote!(let #acc = madd(#acc, [#v0, #v1], #x);)
            });
        }
    }
    if accumulators == 2 {
        code.extend(quote!(let a = add(a0, a1);));
    }
    Some(code)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_split_into_straight_and_swapped_parts() {
        // 3 x 3 (a lone last row): [[2, 3, 0], [4, 5, 6], [1, 0, 7]].
        let rows = vec![
            vec![(0, 2.0), (1, 3.0)],
            vec![(0, 4.0), (1, 5.0), (2, 6.0)],
            vec![(0, 1.0), (2, 7.0)],
        ];
        let pairs = row_pairs(&rows);
        let p = |values, col_pair, swapped| Part {
            values,
            col_pair,
            swapped,
        };
        // Rows 0 and 1: the block of columns 0, 1 in both parts; of column 2 only row 1.
        assert_eq!(
            pairs[0].parts,
            vec![p([2.0, 5.0], 0, false), p([3.0, 4.0], 0, true)]
        );
        assert_eq!(pairs[0].lone, [vec![], vec![(2, 6.0)]]);
        // Row 2 alone: its entry 1 is a plain term, 7 has no partner lane.
        assert!(pairs[1].parts.is_empty());
        assert_eq!(pairs[1].lone, [vec![(0, 1.0), (2, 7.0)], vec![]]);
    }
}
