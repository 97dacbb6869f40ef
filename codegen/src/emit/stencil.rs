//! Stencil runs of a constant sparse matrix: rows `i0, i0 + s, i0 + 2 s, ...` whose entries
//! sit at identical column offsets `col - row`. In a regular mesh the interior nodes of a mesh
//! row (and the nodes of an edge, a mesh row apart) are such runs, and so are the rows
//! `dq = M^-1 p`. The values may differ from row to row in the last bits (the assembly sums
//! element contributions in different orders), so a run keeps each row's values; a position
//! whose value is the same to the bit in every row of the run becomes an immediate. The table
//! form emits each run as one loop with the offsets as constants, so no column index is read.

use std::collections::HashMap;

/// Rows `first + r * stride` for `r` in `0..len`, each `dx[i] += sum_k v_rk x[i + o_k]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    pub first: usize,
    pub stride: usize,
    pub len: usize,
    /// The columns of the first row, ascending; row `r` has them plus `r * stride`.
    pub cols: Vec<usize>,
    /// `values[r][k]`: row `r`'s value at `cols[k] + r * stride`.
    pub values: Vec<Vec<f64>>,
}

impl Run {
    /// Rows covered.
    #[cfg(test)]
    pub fn rows(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.len).map(|r| self.first + r * self.stride)
    }

    /// The value at position `k` when it is the same (to the bit) in every row.
    pub fn shared(&self, k: usize) -> Option<f64> {
        let v = self.values[0][k];
        self.values
            .iter()
            .all(|row| row[k].to_bits() == v.to_bits())
            .then_some(v)
    }
}

/// A cover of the rows of a matrix by runs and left-over rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Plan {
    /// Ordered by first row.
    pub runs: Vec<Run>,
    /// Rows with entries in no run, ascending.
    pub rest: Vec<usize>,
}

impl Plan {
    /// Nonzeros in runs and in the left-over rows.
    #[cfg(test)]
    pub fn nonzeros(&self, rows: &[Vec<(usize, f64)>]) -> (usize, usize) {
        let in_runs = self.runs.iter().map(|r| r.len * r.cols.len()).sum();
        let rest = self.rest.iter().map(|&i| rows[i].len()).sum();
        (in_runs, rest)
    }
}

/// Runs of at least `min_len` rows of the matrix whose row `i` has the entries `rows[i]`
/// (`(column, value)`, columns ascending). Rows with the same column offsets are grouped, and
/// each group, in row order, is split greedily into maximal arithmetic progressions; what is
/// left (shorter progressions) goes to `rest`. Empty rows are in neither.
pub fn plan(rows: &[Vec<(usize, f64)>], min_len: usize) -> Plan {
    let min_len = min_len.max(2);
    let mut groups: HashMap<Vec<isize>, Vec<usize>> = HashMap::new();
    let mut order: Vec<Vec<isize>> = Vec::new();
    for (i, row) in rows.iter().enumerate() {
        if row.is_empty() {
            continue;
        }
        let key: Vec<isize> = row.iter().map(|&(c, _)| c as isize - i as isize).collect();
        groups
            .entry(key)
            .or_insert_with_key(|k| {
                order.push(k.clone());
                Vec::new()
            })
            .push(i);
    }
    let mut plan = Plan::default();
    for key in &order {
        let members = &groups[key];
        let mut j = 0;
        while j < members.len() {
            let mut k = j;
            if j + 1 < members.len() {
                let d = members[j + 1] - members[j];
                k = j + 1;
                while k + 1 < members.len() && members[k + 1] - members[k] == d {
                    k += 1;
                }
            }
            let len = k - j + 1;
            if len >= min_len {
                let first = members[j];
                plan.runs.push(Run {
                    first,
                    stride: members[j + 1] - first,
                    len,
                    cols: rows[first].iter().map(|&(c, _)| c).collect(),
                    values: members[j..=k]
                        .iter()
                        .map(|&i| rows[i].iter().map(|&(_, v)| v).collect())
                        .collect(),
                });
            } else {
                plan.rest.extend(&members[j..=k]);
            }
            j = k + 1;
        }
    }
    plan.runs.sort_by_key(|r| r.first);
    plan.rest.sort_unstable();
    plan
}

/// The runs of `plan` in groups that one loop can serve: the same stride and length, first
/// rows within one stride of the group's first (the `x` and `y` rows of the same nodes). Each
/// group lists indices into `plan.runs`, ascending; every run is in one group.
pub fn side_by_side(plan: &Plan) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut open: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
    for (j, run) in plan.runs.iter().enumerate() {
        let key = (run.stride, run.len);
        let slot = open.entry(key).or_default();
        let joined = slot.iter().copied().find(|&g| {
            let first = plan.runs[groups[g][0]].first;
            run.first < first + run.stride
        });
        match joined {
            Some(g) => groups[g].push(j),
            None => {
                slot.push(groups.len());
                groups.push(vec![j]);
            }
        }
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1D Laplacian-like matrix of `n` rows: interior rows alike, the two end rows not.
    fn tridiagonal(n: usize) -> Vec<Vec<(usize, f64)>> {
        (0..n)
            .map(|i| {
                let mut row = Vec::new();
                if i > 0 {
                    row.push((i - 1, 1.0));
                }
                row.push((i, -2.0 - i as f64));
                if i + 1 < n {
                    row.push((i + 1, 1.0));
                }
                row
            })
            .collect()
    }

    #[test]
    fn interior_rows_form_one_run() {
        let rows = tridiagonal(10);
        let p = plan(&rows, 2);
        assert_eq!(p.runs.len(), 1);
        let r = &p.runs[0];
        assert_eq!((r.first, r.stride, r.len), (1, 1, 8));
        assert_eq!(r.cols, vec![0, 1, 2]);
        assert_eq!(r.values[2], vec![1.0, -5.0, 1.0]);
        assert_eq!(
            (r.shared(0), r.shared(1), r.shared(2)),
            (Some(1.0), None, Some(1.0))
        );
        assert_eq!(p.rest, vec![0, 9]);
        assert_eq!(p.nonzeros(&rows), (24, 4));
    }

    #[test]
    fn strided_runs_and_rest() {
        // Even rows share one pattern, odd rows another except row 5 (other offsets).
        let rows: Vec<Vec<(usize, f64)>> = (0..12)
            .map(|i| {
                if i % 2 == 0 {
                    vec![(i, 3.0)]
                } else if i == 5 {
                    vec![(i, 7.0), (i + 1, 1.0)]
                } else {
                    vec![(i - 1, 0.5), (i, 4.0)]
                }
            })
            .collect();
        let p = plan(&rows, 3);
        let covered: Vec<Vec<usize>> = p.runs.iter().map(|r| r.rows().collect()).collect();
        // 1, 3 then 7, 9, 11: the pair is too short.
        assert_eq!(covered, vec![vec![0, 2, 4, 6, 8, 10], vec![7, 9, 11]]);
        assert_eq!(p.rest, vec![1, 3, 5]);
        // The two runs interleave at stride 2 but differ in length: two loops.
        assert_eq!(side_by_side(&p), vec![vec![0], vec![1]]);
    }

    #[test]
    fn x_and_y_rows_share_a_loop() {
        // Rows 2m and 2m+1 of "nodes" m = 1..5: two patterns at stride 2.
        let rows: Vec<Vec<(usize, f64)>> = (0..12)
            .map(|i| match i {
                0 | 1 | 10 | 11 => vec![],
                _ if i % 2 == 0 => vec![(i - 2, 1.0), (i, 2.0), (i + 1, 3.0)],
                _ => vec![(i - 1, 4.0), (i, 5.0)],
            })
            .collect();
        let p = plan(&rows, 2);
        let firsts: Vec<usize> = p.runs.iter().map(|r| r.first).collect();
        assert_eq!(firsts, vec![2, 3]);
        assert_eq!(side_by_side(&p), vec![vec![0, 1]]);
    }

    #[test]
    fn offsets_must_match() {
        let mut rows = tridiagonal(8);
        rows[3].pop();
        let p = plan(&rows, 3);
        let covered: Vec<usize> = p.runs.iter().flat_map(|r| r.rows()).collect();
        assert_eq!(covered, vec![4, 5, 6]);
        assert_eq!(p.rest, vec![0, 1, 2, 3, 7]);
    }
}
