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

pub struct Blocks {
    pub items: TokenStream,
    pub derivative: TokenStream,
}

/// One lane-wise product of a row pair: the values for the pair's two rows and the column
/// pair it multiplies, straight or swapped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Part {
    pub values: [f64; 2],
    pub col_pair: usize,
    pub swapped: bool,
}

/// The parts of every row pair of `A` (rows `2r`, `2r + 1`; a lone last row when `N` is odd),
/// in column order, the straight part of a block before its swapped one.
pub fn row_pair_parts(rows: &[Vec<(usize, f64)>]) -> Vec<Vec<Part>> {
    let n = rows.len();
    let pairs = n.div_ceil(2);
    let mut dense = vec![vec![0.0; 2 * pairs]; 2 * pairs];
    for (i, row) in rows.iter().enumerate() {
        for &(j, v) in row {
            dense[i][j] = v;
        }
    }
    (0..pairs)
        .map(|r| {
            let (i0, i1) = (2 * r, 2 * r + 1);
            let mut parts = Vec::new();
            for j in 0..pairs {
                let (j0, j1) = (2 * j, 2 * j + 1);
                for (values, swapped) in [
                    ([dense[i0][j0], dense[i1][j1]], false),
                    ([dense[i0][j1], dense[i1][j0]], true),
                ] {
                    if values != [0.0, 0.0] {
                        parts.push(Part {
                            values,
                            col_pair: j,
                            swapped,
                        });
                    }
                }
            }
            parts
        })
        .collect()
}

/// The number of lane-wise products the block form does for scene `s` (the cost model's
/// measure of its work).
pub fn part_count(s: &SceneEquations) -> usize {
    let (dag, _) = tables::constant_part(s);
    row_pair_parts(&tables::matrix_rows(&dag, s))
        .iter()
        .map(Vec::len)
        .sum()
}

impl Blocks {
    pub fn new(s: &SceneEquations, dx_targets: &[TokenStream]) -> Blocks {
        let n = s.states.len();
        let pairs = n.div_ceil(2);
        let (dag, c_item, c_body) = tables::constant_term(s, dx_targets);
        // A constant `c` is folded into each row pair's sum (no copy of `C0` first); a
        // time-dependent one is computed into `dx` first and added to.
        let (_, c) = tables::constant_part(s);
        let constant: Option<Vec<f64>> = c.iter().map(|&id| dag.as_const(id)).collect();
        let parts = row_pair_parts(&tables::matrix_rows(&dag, s));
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
        let uses = |swapped: bool| parts.iter().flatten().any(|p| p.swapped == swapped);
        let xp = uses(false).then(|| {
            quote! {
                let xp: [[Scalar; 2]; #np] = [#(#xp),*];
            }
        });
        let xs = uses(true).then(|| quote!(let xs: [[Scalar; 2]; #np] = [#(#xs),*];));
        let rows = parts.iter().enumerate().map(|(r, parts)| {
            let sum = pair_sum(parts);
            let has_sum = sum.is_some();
            let lanes: Vec<TokenStream> = (0..2)
                .filter(|k| 2 * r + k < n)
                .map(|k| {
                    let i = 2 * r + k;
                    let target = &dx_targets[i];
                    let lane = idx(k);
                    let value = match (has_sum, &constant) {
                        (true, Some(c)) if c[i] != 0.0 => {
                            let c = lit(c[i]);
                            quote!(a[#lane] + #c)
                        }
                        (true, Some(_)) => quote!(a[#lane]),
                        (true, None) => return quote!(#target += a[#lane];),
                        (false, Some(c)) => lit(c[i]),
                        (false, None) => return quote!(),
                    };
                    quote!(#target = #value;)
                })
                .collect();
            let sum = sum.unwrap_or_default();
            quote! { { #sum #(#lanes)* } }
        });
        let c_body = if constant.is_some() { quote!() } else { c_body };
        let c_item = if constant.is_some() { quote!() } else { c_item };
        let b_terms = tables::input_terms(&dag, s);
        // Only the helpers that the row pairs use (no dead code in the emission).
        let longest = parts.iter().map(Vec::len).max().unwrap_or(0);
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
        let derivative = quote! {
            let _ = (t, &u);
            #mul
            #madd
            #add
            #c_body
            #xp
            #xs
            #(#rows)*
            #b_terms
        };
        Blocks {
            items: c_item,
            derivative,
        }
    }
}

/// `let a = ...;`: the row pair's sum of its parts, in two alternating accumulators from
/// [`TWO_ACCUMULATORS_FROM`] parts on; `None` for a row pair without parts.
fn pair_sum(parts: &[Part]) -> Option<TokenStream> {
    if parts.is_empty() {
        return None;
    }
    let accumulators = if parts.len() >= TWO_ACCUMULATORS_FROM {
        2
    } else {
        1
    };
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
        // 3 x 3 (a lone last row): [[1, 2, 0], [3, 4, 5], [0, 0, 6]].
        let rows = vec![
            vec![(0, 1.0), (1, 2.0)],
            vec![(0, 3.0), (1, 4.0), (2, 5.0)],
            vec![(2, 6.0)],
        ];
        let parts = row_pair_parts(&rows);
        let p = |values, col_pair, swapped| Part {
            values,
            col_pair,
            swapped,
        };
        assert_eq!(
            parts[0],
            vec![
                p([1.0, 4.0], 0, false),
                p([2.0, 3.0], 0, true),
                p([0.0, 5.0], 1, true),
            ]
        );
        assert_eq!(parts[1], vec![p([6.0, 0.0], 1, false)]);
    }
}
