//! Where each degree of freedom and state sits in the state vector.

use super::Vehicle;
use nalgebra::DMatrix;

/// Generalised coordinates q = [heave, pitch?, roll?, seat?, wheel_1 … wheel_n] and the
/// state x = [q, q̇, element states].
#[derive(Debug, Clone)]
pub struct Layout {
    pub nq: usize,
    pub pitch: Option<usize>,
    pub roll: Option<usize>,
    pub seat: Option<usize>,
    pub wheel0: usize,
    /// Offset of each corner's damper states in x, and their count.
    pub elem: Vec<(usize, usize)>,
    /// Offset of each corner's lagged-actuator force state, if any.
    pub act: Vec<Option<usize>>,
    pub nx: usize,
}

impl Layout {
    pub fn new(v: &Vehicle) -> Self {
        let mut j = 1;
        let pitch = v.topology.has_pitch().then(|| {
            j += 1;
            j - 1
        });
        let roll = v.topology.has_roll().then(|| {
            j += 1;
            j - 1
        });
        let seat = v.seat.map(|_| {
            j += 1;
            j - 1
        });
        let wheel0 = j;
        let nq = j + v.corners.len();
        let mut off = 2 * nq;
        let elem = v
            .corners
            .iter()
            .map(|c| {
                let n = c.damper.as_ref().map_or(0, |d| d.n_states());
                off += n;
                (off - n, n)
            })
            .collect();
        let act = v
            .corners
            .iter()
            .map(|c| {
                c.actuator.filter(|a| a.n_states() > 0).map(|_| {
                    off += 1;
                    off - 1
                })
            })
            .collect();
        Self {
            nq,
            pitch,
            roll,
            seat,
            wheel0,
            elem,
            act,
            nx: off,
        }
    }

    pub fn wheel(&self, i: usize) -> usize {
        self.wheel0 + i
    }

    /// Row of the body-point Jacobian: z_c = z + x θ + y φ (small angles).
    pub fn body_point(&self, x: f64, y: f64) -> Vec<(usize, f64)> {
        let mut r = vec![(0, 1.0)];
        if let Some(p) = self.pitch {
            r.push((p, x));
        }
        if let Some(p) = self.roll {
            r.push((p, y));
        }
        r
    }

    /// Stiffness matrix K (N/m, N·m/rad) of springs, anti-roll bars, tyres and seat.
    pub fn stiffness_matrix(&self, v: &Vehicle) -> DMatrix<f64> {
        let mut k = DMatrix::zeros(self.nq, self.nq);
        // Adds a spring of rate `rate` on the relative coordinate Σ a_j q_j.
        let mut add = |terms: &[(usize, f64)], rate: f64| {
            for &(i, ai) in terms {
                for &(j, aj) in terms {
                    k[(i, j)] += rate * ai * aj;
                }
            }
        };
        let travel = |i: usize| {
            let c = &v.corners[i];
            let mut t = self.body_point(c.x, c.y);
            t.push((self.wheel(i), -1.0));
            t
        };
        for (i, c) in v.corners.iter().enumerate() {
            if let Some(s) = c.spring {
                add(&travel(i), s.stiffness);
            }
            add(&[(self.wheel(i), 1.0)], c.tire.stiffness);
        }
        for bar in &v.anti_roll_bars {
            let mut t = travel(bar.left);
            t.extend(travel(bar.right).into_iter().map(|(j, a)| (j, -a)));
            add(&t, bar.stiffness);
        }
        if let (Some(s), Some(js)) = (&v.seat, self.seat) {
            let mut t = vec![(js, 1.0)];
            t.extend(self.body_point(s.x, s.y).into_iter().map(|(j, a)| (j, -a)));
            add(&t, s.stiffness);
        }
        k
    }
}
