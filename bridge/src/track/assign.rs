//! The assignment problem: each row (a body seen anew) to a distinct column (a slot it may
//! belong to) at the least total cost, by the Hungarian method (Kuhn–Munkres, O(rows² · columns)).
//!
//! Written here rather than taken from a crate: the tracker's matrices are at most a dozen wide,
//! and the crates that offer it (pathfinding, lsap) want integer weights or bring a numeric
//! stack with them; these forty lines are checked against every permutation below.

/// A cost that forbids a pairing: an assignment that uses it means "no column for this row".
pub const FORBIDDEN: f64 = 1e9;

/// For each row, the column it gets; every row gets a different column. `costs` is `rows` rows
/// of `columns` each, with `rows <= columns` (callers add a "none of these" column per row).
pub fn minimum_cost(costs: &[Vec<f64>]) -> Vec<usize> {
    let rows = costs.len();
    let columns = costs.first().map_or(0, Vec::len);
    if rows == 0 || columns < rows {
        return Vec::new();
    }
    // Potentials of rows (`u`) and columns (`v`); `owner[j]` the row matched to column j, 1-based
    // with column 0 the search's virtual start.
    let mut u = vec![0.0; rows + 1];
    let mut v = vec![0.0; columns + 1];
    let mut owner = vec![0usize; columns + 1];
    let mut way = vec![0usize; columns + 1];
    for row in 1..=rows {
        owner[0] = row;
        let mut j0 = 0;
        let mut min_slack = vec![f64::INFINITY; columns + 1];
        let mut used = vec![false; columns + 1];
        loop {
            used[j0] = true;
            let i0 = owner[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=columns {
                if used[j] {
                    continue;
                }
                let slack = costs[i0 - 1][j - 1] - u[i0] - v[j];
                if slack < min_slack[j] {
                    min_slack[j] = slack;
                    way[j] = j0;
                }
                if min_slack[j] < delta {
                    delta = min_slack[j];
                    j1 = j;
                }
            }
            for j in 0..=columns {
                if used[j] {
                    u[owner[j]] += delta;
                    v[j] -= delta;
                } else {
                    min_slack[j] -= delta;
                }
            }
            j0 = j1;
            if owner[j0] == 0 {
                break;
            }
        }
        // Flip the augmenting path.
        loop {
            let j1 = way[j0];
            owner[j0] = owner[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut column_of = vec![0usize; rows];
    for j in 1..=columns {
        if owner[j] != 0 {
            column_of[owner[j] - 1] = j - 1;
        }
    }
    column_of
}

#[cfg(test)]
mod tests {
    use super::*;

    fn total(costs: &[Vec<f64>], columns: &[usize]) -> f64 {
        columns.iter().enumerate().map(|(r, &c)| costs[r][c]).sum()
    }

    /// The least total over every way of giving `rows` rows distinct columns.
    fn brute_force(costs: &[Vec<f64>]) -> f64 {
        fn go(costs: &[Vec<f64>], row: usize, used: &mut Vec<bool>) -> f64 {
            if row == costs.len() {
                return 0.0;
            }
            let mut best = f64::INFINITY;
            for c in 0..used.len() {
                if !used[c] {
                    used[c] = true;
                    best = best.min(costs[row][c] + go(costs, row + 1, used));
                    used[c] = false;
                }
            }
            best
        }
        go(costs, 0, &mut vec![false; costs[0].len()])
    }

    #[test]
    fn finds_the_least_total_of_every_permutation() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..400 {
            let rows = 1 + case % 6;
            let columns = rows + case % 5;
            let costs: Vec<Vec<f64>> = (0..rows)
                .map(|_| {
                    (0..columns)
                        .map(|_| {
                            // Ties, forbidden pairs and spread-out values all occur.
                            let x = next();
                            if x < 0.1 {
                                FORBIDDEN
                            } else {
                                (x * 8.0).round() / 4.0
                            }
                        })
                        .collect()
                })
                .collect();
            let columns_of = minimum_cost(&costs);
            assert_eq!(columns_of.len(), rows);
            let mut seen = columns_of.clone();
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len(), rows, "distinct columns: {columns_of:?}");
            let (got, best) = (total(&costs, &columns_of), brute_force(&costs));
            assert!((got - best).abs() < 1e-9, "{costs:?}: {got} vs {best}");
        }
    }

    #[test]
    fn first_come_first_served_is_not_what_it_does() {
        // Body 0 is a little closer to slot 0, but body 1 can only be slot 0's performer.
        let costs = vec![vec![0.2, 0.3], vec![0.25, FORBIDDEN]];
        assert_eq!(minimum_cost(&costs), vec![1, 0]);
    }

    #[test]
    fn empty_and_impossible_shapes_give_nothing() {
        assert!(minimum_cost(&[]).is_empty());
        assert!(minimum_cost(&[vec![1.0], vec![2.0]]).is_empty());
    }
}
