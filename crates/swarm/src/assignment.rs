//! Optimal assignment of robots to slots: the Hungarian method (Kuhn 1955, Munkres 1957) in
//! its O(n²m) shortest-augmenting-path form with potentials, and Bertsekas' auction algorithm
//! (1988) with ε-scaling for the distributed case.

use crate::error::{Result, SwarmError};

/// A dense cost matrix: `rows` robots × `cols` slots, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct CostMatrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl CostMatrix {
    /// A matrix from row-major data; fails when the sizes disagree, `rows > cols`, or a cost is
    /// not finite.
    pub fn new(rows: usize, cols: usize, data: Vec<f64>) -> Result<Self> {
        if data.len() != rows * cols {
            return Err(SwarmError::Parameter {
                name: "cost matrix",
                message: format!("{rows}×{cols} needs {} entries, got {}", rows * cols, data.len()),
            });
        }
        if rows > cols {
            return Err(SwarmError::Parameter {
                name: "cost matrix",
                message: format!("{rows} robots cannot all get one of {cols} slots"),
            });
        }
        if let Some(i) = data.iter().position(|c| !c.is_finite()) {
            return Err(SwarmError::Parameter {
                name: "cost matrix",
                message: format!("entry ({}, {}) is {}", i / cols, i % cols, data[i]),
            });
        }
        Ok(Self { rows, cols, data })
    }

    /// Squared (or, with `squared = false`, plain) Euclidean distances from robots to slots.
    pub fn from_distances(robots: &[(f64, f64)], slots: &[(f64, f64)], squared: bool) -> Result<Self> {
        let mut data = Vec::with_capacity(robots.len() * slots.len());
        for r in robots {
            for s in slots {
                let d2 = (r.0 - s.0).powi(2) + (r.1 - s.1).powi(2);
                data.push(if squared { d2 } else { d2.sqrt() });
            }
        }
        Self::new(robots.len(), slots.len(), data)
    }

    /// Number of robots.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of slots.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Cost of robot `r` taking slot `c`.
    #[inline]
    pub fn get(&self, r: usize, c: usize) -> f64 {
        self.data[r * self.cols + c]
    }

    /// Total cost of an assignment (`slot_of[robot]`).
    pub fn total(&self, slot_of: &[usize]) -> f64 {
        slot_of.iter().enumerate().map(|(r, &c)| self.get(r, c)).sum()
    }
}

/// Minimum-cost assignment of every robot (row) to a distinct slot (column): returns
/// `slot_of[robot]`. O(rows² · cols); deterministic (ties go to the lowest column).
///
/// ```
/// use ferrobot_swarm::{CostMatrix, hungarian};
/// let costs = CostMatrix::new(3, 3, vec![4.0, 1.0, 3.0, 2.0, 0.0, 5.0, 3.0, 2.0, 2.0])?;
/// let slot_of = hungarian(&costs);
/// assert_eq!(slot_of, vec![1, 0, 2]);
/// assert_eq!(costs.total(&slot_of), 5.0);
/// # Ok::<(), ferrobot_swarm::SwarmError>(())
/// ```
pub fn hungarian(costs: &CostMatrix) -> Vec<usize> {
    let (n, m) = (costs.rows, costs.cols);
    if n == 0 {
        return Vec::new();
    }
    // 1-based arrays as in the classic formulation; column 0 is the virtual start.
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; m + 1];
    let mut row_of = vec![0usize; m + 1];
    let mut way = vec![0usize; m + 1];
    let mut min_to = vec![0.0; m + 1];
    let mut used = vec![false; m + 1];
    for i in 1..=n {
        row_of[0] = i;
        let mut j0 = 0;
        min_to.iter_mut().for_each(|x| *x = f64::INFINITY);
        used.iter_mut().for_each(|x| *x = false);
        loop {
            used[j0] = true;
            let i0 = row_of[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=m {
                if used[j] {
                    continue;
                }
                let reduced = costs.get(i0 - 1, j - 1) - u[i0] - v[j];
                if reduced < min_to[j] {
                    min_to[j] = reduced;
                    way[j] = j0;
                }
                if min_to[j] < delta {
                    delta = min_to[j];
                    j1 = j;
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[row_of[j]] += delta;
                    v[j] -= delta;
                } else {
                    min_to[j] -= delta;
                }
            }
            j0 = j1;
            if row_of[j0] == 0 {
                break;
            }
        }
        // Augment along the alternating path.
        loop {
            let j1 = way[j0];
            row_of[j0] = row_of[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut slot_of = vec![0; n];
    for j in 1..=m {
        if row_of[j] != 0 {
            slot_of[row_of[j] - 1] = j - 1;
        }
    }
    slot_of
}

/// Bertsekas' forward auction with ε-scaling: robots bid for slots as if each decided alone
/// from the current prices, which is what a distributed team can run with broadcast prices.
/// The result's total cost is within `rows · final_epsilon` of the optimum, where
/// `final_epsilon = max_cost · 1e-9 / rows` here, so it is optimal to ~1e-9 relative.
/// Returns `slot_of[robot]` and the number of bids made.
pub fn auction(costs: &CostMatrix) -> (Vec<usize>, usize) {
    let (n, m) = (costs.rows, costs.cols);
    if n == 0 {
        return (Vec::new(), 0);
    }
    let max_cost = costs.data.iter().fold(0.0f64, |a, &c| a.max(c.abs())).max(1e-12);
    let final_epsilon = max_cost * 1e-9 / n as f64;
    let mut epsilon = max_cost / 4.0;
    let mut price = vec![0.0; m];
    let mut slot_of = vec![usize::MAX; n];
    let mut owner = vec![usize::MAX; m];
    let mut bids = 0;
    loop {
        slot_of.iter_mut().for_each(|s| *s = usize::MAX);
        owner.iter_mut().for_each(|o| *o = usize::MAX);
        let mut unassigned: Vec<usize> = (0..n).rev().collect();
        while let Some(i) = unassigned.pop() {
            // Value of slot j to robot i: −cost − price. Find the best and second best.
            let (mut best, mut best_value, mut second_value) = (0, f64::NEG_INFINITY, f64::NEG_INFINITY);
            for (j, &p) in price.iter().enumerate() {
                let value = -costs.get(i, j) - p;
                if value > best_value {
                    second_value = best_value;
                    best_value = value;
                    best = j;
                } else if value > second_value {
                    second_value = value;
                }
            }
            let increment = if second_value.is_finite() { best_value - second_value } else { 0.0 } + epsilon;
            price[best] += increment;
            bids += 1;
            if owner[best] != usize::MAX {
                slot_of[owner[best]] = usize::MAX;
                unassigned.push(owner[best]);
            }
            owner[best] = i;
            slot_of[i] = best;
        }
        if epsilon <= final_epsilon {
            break;
        }
        epsilon = (epsilon / 5.0).max(final_epsilon);
    }
    (slot_of, bids)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangular_problem_leaves_the_worst_slot_free() {
        let costs = CostMatrix::new(2, 3, vec![1.0, 9.0, 2.0, 9.0, 1.0, 2.0]).unwrap();
        assert_eq!(hungarian(&costs), vec![0, 1]);
    }

    #[test]
    fn matrix_errors_say_what_is_wrong() {
        let e = CostMatrix::new(3, 2, vec![0.0; 6]).unwrap_err().to_string();
        assert_eq!(e, "invalid cost matrix: 3 robots cannot all get one of 2 slots");
        let e = CostMatrix::new(1, 2, vec![0.0, f64::NAN]).unwrap_err().to_string();
        assert_eq!(e, "invalid cost matrix: entry (0, 1) is NaN");
    }
}
