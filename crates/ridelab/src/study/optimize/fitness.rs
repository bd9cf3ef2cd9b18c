//! What an evaluation scored: its objective values and how far it violates the
//! constraints, compared by Deb's feasibility rules (K. Deb, "An efficient constraint
//! handling method for genetic algorithms", Comput. Methods Appl. Mech. Eng. 186 (2000)
//! 311–338): a feasible point beats an infeasible one, two feasible points compare by
//! objective, two infeasible ones by violation. No penalty weight to tune.

use std::cmp::Ordering;

/// Objective values (to minimise) and the total constraint violation (0 = feasible).
/// A failed run is infinitely bad on both.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitness {
    pub objectives: Vec<f64>,
    pub violation: f64,
}

impl Fitness {
    /// A fitness; NaN objectives or violation count as a failed run.
    pub fn new(objectives: Vec<f64>, violation: f64) -> Self {
        if objectives.iter().any(|v| v.is_nan()) || violation.is_nan() {
            return Self::failed(objectives.len());
        }
        Self {
            objectives,
            violation,
        }
    }

    /// The fitness of a run that failed (or lacks a metric).
    pub fn failed(objectives: usize) -> Self {
        Self {
            objectives: vec![f64::INFINITY; objectives],
            violation: f64::INFINITY,
        }
    }

    pub fn feasible(&self) -> bool {
        self.violation == 0.0
    }

    /// Deb's rules on the first objective.
    pub fn cmp_single(&self, other: &Self) -> Ordering {
        match (self.feasible(), other.feasible()) {
            (true, true) => self.objectives[0].total_cmp(&other.objectives[0]),
            (true, false) => Ordering::Less,
            (false, true) => Ordering::Greater,
            (false, false) => self.violation.total_cmp(&other.violation),
        }
    }

    /// Constrained domination (Deb et al. 2002, NSGA-II §VI): a feasible point dominates
    /// an infeasible one, the less violating of two infeasible ones dominates, and of two
    /// feasible points one dominates when it is no worse in every objective and better in
    /// one.
    pub fn dominates(&self, other: &Self) -> bool {
        match (self.feasible(), other.feasible()) {
            (true, false) => true,
            (false, true) => false,
            (false, false) => self.violation < other.violation,
            (true, true) => {
                let mut better = false;
                for (a, b) in self.objectives.iter().zip(&other.objectives) {
                    if a > b {
                        return false;
                    }
                    better |= a < b;
                }
                better
            }
        }
    }
}

/// The indices of the points no other point dominates (the first front).
pub fn non_dominated(f: &[Fitness]) -> Vec<usize> {
    (0..f.len())
        .filter(|&i| !(0..f.len()).any(|j| j != i && f[j].dominates(&f[i])))
        .collect()
}

/// The indices of the non-dominated points of a set of objective vectors (all feasible),
/// in lexicographic order of their objectives. Sorting first means a point can only be
/// dominated by one before it, so each is checked against the front so far: O(N log N +
/// N·F) for F points on the front, not O(N²).
pub fn pareto_front(points: &[&[f64]]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| {
        points[a]
            .iter()
            .zip(points[b])
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(Ordering::Equal)
            .then(a.cmp(&b))
    });
    let dominates = |q: &[f64], p: &[f64]| {
        q.iter().zip(p).all(|(a, b)| a <= b) && q.iter().zip(p).any(|(a, b)| a < b)
    };
    let mut front: Vec<usize> = Vec::new();
    for i in order {
        if !front.iter().any(|&q| dominates(points[q], points[i])) {
            front.push(i);
        }
    }
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deb_rules() {
        let a = Fitness::new(vec![1.0, 2.0], 0.0);
        let b = Fitness::new(vec![2.0, 2.0], 0.0);
        let c = Fitness::new(vec![0.0, 0.0], 0.1);
        let d = Fitness::new(vec![0.0, 0.0], 0.2);
        assert!(a.dominates(&b) && !b.dominates(&a));
        assert!(a.dominates(&c) && c.dominates(&d) && !d.dominates(&c));
        assert!(!a.dominates(&a));
        assert_eq!(a.cmp_single(&c), Ordering::Less);
        assert_eq!(c.cmp_single(&d), Ordering::Less);
        assert!(Fitness::new(vec![f64::NAN], 0.0) == Fitness::failed(1));
        assert_eq!(non_dominated(&[a, b, c, d]), [0]);
        let pts: Vec<Vec<f64>> = vec![
            vec![1.0, 3.0],
            vec![2.0, 2.0],
            vec![2.0, 3.0],
            vec![3.0, 1.0],
            vec![1.0, 3.0],
            vec![0.5, 4.0],
        ];
        let refs: Vec<&[f64]> = pts.iter().map(|p| p.as_slice()).collect();
        let mut front = pareto_front(&refs);
        front.sort_unstable();
        // (2, 3) is dominated; the two equal (1, 3) both stay.
        assert_eq!(front, [0, 1, 3, 4, 5]);
    }
}
