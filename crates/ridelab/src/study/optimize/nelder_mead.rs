//! Nelder–Mead in ask-and-tell form over the unit cube [0, 1]ⁿ.
//!
//! J. A. Nelder and R. Mead, "A simplex method for function minimization", Comput. J. 7
//! (1965) 308–313, with the standard coefficients (reflection 1, expansion 2,
//! contraction ½, shrink ½) and the ordering of J. C. Lagarias et al., "Convergence
//! properties of the Nelder–Mead simplex method in low dimensions", SIAM J. Optim. 9
//! (1998) 112–147. Trial points are clamped to the cube; vertices are ordered by Deb's
//! rules ([`Fitness::cmp_single`]). The first simplex is the start and the start moved
//! by `step` along each axis (inwards at a face); it and every shrink are asked for in
//! one batch, so they evaluate in parallel.

use super::fitness::Fitness;
use super::Method;
use std::cmp::Ordering;

/// Settings of [`NelderMead`].
#[derive(Debug, Clone)]
pub struct NelderMeadSettings {
    pub start: Vec<f64>,
    /// Edge of the first simplex in the unit cube (default 0.1).
    pub step: f64,
    /// Converged when every vertex is within `tol_x` of the best (∞-norm, unit cube) and
    /// their fitnesses within `tol_fun` (relative) of the best's.
    pub tol_x: f64,
    pub tol_fun: f64,
}

#[derive(Debug, Clone)]
enum Stage {
    Start,
    Reflect,
    Expand { xr: Vec<f64>, fr: Fitness },
    ContractOutside { fr: Fitness },
    ContractInside,
    Shrink,
}

/// Nelder–Mead ([`Method`]).
#[derive(Debug, Clone)]
pub struct NelderMead {
    settings: NelderMeadSettings,
    simplex: Vec<(Vec<f64>, Fitness)>,
    stage: Stage,
    asked: Vec<Vec<f64>>,
    finished: Option<String>,
}

fn clamp(x: Vec<f64>) -> Vec<f64> {
    x.into_iter().map(|v| v.clamp(0.0, 1.0)).collect()
}

/// a + t (b − a).
fn lerp(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(a, b)| a + t * (b - a)).collect()
}

impl NelderMead {
    pub fn new(settings: NelderMeadSettings) -> Self {
        Self {
            settings,
            simplex: Vec::new(),
            stage: Stage::Start,
            asked: Vec::new(),
            finished: None,
        }
    }

    fn sort(&mut self) {
        self.simplex.sort_by(|a, b| a.1.cmp_single(&b.1));
    }

    /// The centroid of every vertex but the worst.
    fn centroid(&self) -> Vec<f64> {
        let n = self.simplex.len() - 1;
        let mut c = vec![0.0; self.settings.start.len()];
        for (x, _) in &self.simplex[..n] {
            for (ci, xi) in c.iter_mut().zip(x) {
                *ci += xi / n as f64;
            }
        }
        c
    }

    fn better(a: &Fitness, b: &Fitness) -> bool {
        a.cmp_single(b) == Ordering::Less
    }

    fn converged(&self) -> bool {
        let (best, fb) = &self.simplex[0];
        let spread_x = self
            .simplex
            .iter()
            .flat_map(|(x, _)| x.iter().zip(best).map(|(a, b)| (a - b).abs()))
            .fold(0.0, f64::max);
        let worst = &self.simplex[self.simplex.len() - 1].1;
        let spread_f = if fb.feasible() && worst.feasible() {
            (worst.objectives[0] - fb.objectives[0]).abs()
                <= self.settings.tol_fun * fb.objectives[0].abs().max(1e-300)
        } else {
            false
        };
        spread_x < self.settings.tol_x && spread_f
    }

    /// Sets up the next reflection (or finishes).
    fn next(&mut self) -> Vec<Vec<f64>> {
        self.sort();
        if self.converged() {
            self.finished = Some("the simplex shrank below tol_x and tol_fun".into());
            return Vec::new();
        }
        let c = self.centroid();
        let worst = &self.simplex[self.simplex.len() - 1].0;
        self.stage = Stage::Reflect;
        vec![clamp(lerp(&c, worst, -1.0))]
    }
}

impl Method for NelderMead {
    fn ask(&mut self) -> Vec<Vec<f64>> {
        if self.finished.is_some() {
            return Vec::new();
        }
        if !self.asked.is_empty() {
            return self.asked.clone();
        }
        let asked = match &self.stage {
            Stage::Start => {
                let x0 = clamp(self.settings.start.clone());
                let mut pts = vec![x0.clone()];
                for i in 0..x0.len() {
                    let mut x = x0.clone();
                    x[i] = if x[i] + self.settings.step <= 1.0 {
                        x[i] + self.settings.step
                    } else {
                        x[i] - self.settings.step
                    };
                    pts.push(x);
                }
                pts
            }
            _ => self.next(),
        };
        self.asked = asked.clone();
        asked
    }

    fn tell(&mut self, fitness: &[Fitness]) {
        let asked = std::mem::take(&mut self.asked);
        let last = self.simplex.len().saturating_sub(1);
        let stage = std::mem::replace(&mut self.stage, Stage::Reflect);
        let mut follow_up: Option<Vec<Vec<f64>>> = None;
        match stage {
            Stage::Start => {
                self.simplex = asked.into_iter().zip(fitness.iter().cloned()).collect();
            }
            Stage::Shrink => {
                for (k, (x, f)) in asked.into_iter().zip(fitness.iter().cloned()).enumerate() {
                    self.simplex[k + 1] = (x, f);
                }
            }
            Stage::Reflect => {
                let (xr, fr) = (asked[0].clone(), fitness[0].clone());
                let c = self.centroid();
                if Self::better(&fr, &self.simplex[0].1) {
                    self.stage = Stage::Expand { xr: xr.clone(), fr };
                    follow_up = Some(vec![clamp(lerp(&c, &xr, 2.0))]);
                } else if Self::better(&fr, &self.simplex[last - 1].1) {
                    self.simplex[last] = (xr, fr);
                } else if Self::better(&fr, &self.simplex[last].1) {
                    self.stage = Stage::ContractOutside { fr };
                    follow_up = Some(vec![clamp(lerp(&c, &xr, 0.5))]);
                } else {
                    self.stage = Stage::ContractInside;
                    follow_up = Some(vec![clamp(lerp(&c, &self.simplex[last].0, 0.5))]);
                }
            }
            Stage::Expand { xr, fr } => {
                let (xe, fe) = (asked[0].clone(), fitness[0].clone());
                self.simplex[last] = if Self::better(&fe, &fr) {
                    (xe, fe)
                } else {
                    (xr, fr)
                };
            }
            Stage::ContractOutside { fr } => {
                if fitness[0].cmp_single(&fr) != Ordering::Greater {
                    self.simplex[last] = (asked[0].clone(), fitness[0].clone());
                } else {
                    self.stage = Stage::Shrink;
                }
            }
            Stage::ContractInside => {
                if Self::better(&fitness[0], &self.simplex[last].1) {
                    self.simplex[last] = (asked[0].clone(), fitness[0].clone());
                } else {
                    self.stage = Stage::Shrink;
                }
            }
        }
        if matches!(self.stage, Stage::Shrink) {
            let best = self.simplex[0].0.clone();
            follow_up = Some(
                self.simplex[1..]
                    .iter()
                    .map(|(x, _)| lerp(&best, x, 0.5))
                    .collect(),
            );
        }
        if let Some(f) = follow_up {
            self.asked = f;
        }
    }

    fn finished(&self) -> Option<&str> {
        self.finished.as_deref()
    }

    fn describe(&self) -> String {
        "Nelder–Mead".into()
    }
}
