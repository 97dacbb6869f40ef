//! The profile of a polyline body: its vertices, checked to be a simple closed polygon
//! listed counter-clockwise.

use crate::diagnostic::Diagnostic;
use crate::sema::eval::const_value;
use crate::syntax::ast::{Expr, ExprKind};
use std::collections::HashMap;

/// The vertices of a polyline body, `[[x, y], ...]` about its `at`: at least three, listed
/// counter-clockwise (positive area), no two vertices equal and no two edges crossing.
pub(super) fn polygon(
    e: &Expr,
    params: &HashMap<String, f64>,
    what: &str,
) -> Result<Vec<[f64; 2]>, Diagnostic> {
    let usage =
        "`points: [[x0, y0], [x1, y1], [x2, y2], ...]`, a closed polygon listed counter-clockwise";
    let ExprKind::Vector(items) = &e.kind else {
        return Err(Diagnostic::new(
            e.span,
            format!("{what} is a list of vertices: {usage}"),
        ));
    };
    let mut pts = Vec::with_capacity(items.len());
    for it in items {
        match &it.kind {
            ExprKind::Vector(v) if v.len() == 2 => {
                pts.push([
                    const_value(&v[0], params, what)?,
                    const_value(&v[1], params, what)?,
                ]);
            }
            _ => {
                return Err(Diagnostic::new(
                    it.span,
                    format!("a vertex of {what} is a position `[x, y]`: {usage}"),
                ));
            }
        }
    }
    let n = pts.len();
    if n < 3 {
        return Err(Diagnostic::new(
            e.span,
            format!("{what} has {n} vertices: a closed polyline needs at least 3 ({usage})"),
        ));
    }
    let edge = |k: usize| (pts[k], pts[(k + 1) % n]);
    for k in 0..n {
        let (a, b) = edge(k);
        if a == b {
            return Err(Diagnostic::new(
                items[(k + 1) % n].span,
                format!(
                    "vertices {k} and {} of {what} are equal: remove one",
                    (k + 1) % n
                ),
            ));
        }
    }
    for i in 0..n {
        for j in i + 1..n {
            // Adjacent edges share a vertex; the first and the last are adjacent too.
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            let (a, b) = edge(i);
            let (c, d) = edge(j);
            if segments_meet(a, b, c, d) {
                return Err(Diagnostic::new(
                    e.span,
                    format!(
                        "{what} intersects itself: edge {i} ({:?} to {:?}) meets edge {j} ({:?} to {:?}); a polyline body is a simple closed polygon",
                        a, b, c, d
                    ),
                ));
            }
        }
    }
    let area: f64 = (0..n)
        .map(|k| {
            let (a, b) = edge(k);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        / 2.0;
    if area <= 0.0 {
        return Err(Diagnostic::new(
            e.span,
            format!(
                "{what} is listed clockwise (signed area {area:e}): list the vertices counter-clockwise"
            ),
        ));
    }
    Ok(pts)
}

/// Whether the closed segments `ab` and `cd` have a point in common.
fn segments_meet(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let cross = |o: [f64; 2], p: [f64; 2], q: [f64; 2]| {
        (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])
    };
    let on = |o: [f64; 2], p: [f64; 2], q: [f64; 2]| {
        q[0] >= o[0].min(p[0])
            && q[0] <= o[0].max(p[0])
            && q[1] >= o[1].min(p[1])
            && q[1] <= o[1].max(p[1])
    };
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}
