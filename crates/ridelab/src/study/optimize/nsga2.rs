//! NSGA-II in ask-and-tell form over the unit cube [0, 1]ⁿ.
//!
//! K. Deb, A. Pratap, S. Agarwal and T. Meyarivan, "A fast and elitist multiobjective
//! genetic algorithm: NSGA-II", IEEE Trans. Evol. Comput. 6 (2002) 182–197: fast
//! non-dominated sorting with constrained domination ([`Fitness::dominates`]), crowding
//! distance, binary tournaments on (rank, crowding), simulated binary crossover
//! (probability 0.9, η_c = 15; K. Deb and R. B. Agrawal, Complex Syst. 9 (1995) 115–148,
//! in its bounded form) and polynomial mutation (probability 1/n per variable, η_m = 20).
//! Each generation's offspring are asked for in one batch, so they evaluate in
//! parallel. It runs until the driver's evaluation budget ends.

use super::cmaes::uniform;
use super::fitness::Fitness;
use super::Method;
use rand_chacha::ChaCha8Rng;

const ETA_C: f64 = 15.0;
const ETA_M: f64 = 20.0;
const P_CROSS: f64 = 0.9;

/// NSGA-II ([`Method`]).
#[derive(Debug, Clone)]
pub struct Nsga2 {
    n: usize,
    size: usize,
    rng: ChaCha8Rng,
    /// The parents with their fitness, rank and crowding distance.
    population: Vec<(Vec<f64>, Fitness)>,
    rank: Vec<usize>,
    crowding: Vec<f64>,
    asked: Vec<Vec<f64>>,
    generation: usize,
}

/// Fronts of a set by constrained domination: `fronts[0]` is non-dominated.
pub fn fronts(f: &[Fitness]) -> Vec<Vec<usize>> {
    let n = f.len();
    let mut dominated_by = vec![0usize; n];
    let mut dominates: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in 0..n {
            if i != j && f[i].dominates(&f[j]) {
                dominates[i].push(j);
            } else if i != j && f[j].dominates(&f[i]) {
                dominated_by[i] += 1;
            }
        }
    }
    let mut out = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| dominated_by[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &dominates[i] {
                dominated_by[j] -= 1;
                if dominated_by[j] == 0 {
                    next.push(j);
                }
            }
        }
        out.push(std::mem::take(&mut current));
        next.sort_unstable();
        current = next;
    }
    out
}

/// Crowding distance of each member of one front (∞ at each objective's extremes).
pub fn crowding(front: &[usize], f: &[Fitness]) -> Vec<f64> {
    let m = front.len();
    let mut d = vec![0.0; m];
    if m <= 2 {
        return vec![f64::INFINITY; m];
    }
    let k = f[front[0]].objectives.len();
    for o in 0..k {
        let mut idx: Vec<usize> = (0..m).collect();
        idx.sort_by(|&a, &b| f[front[a]].objectives[o].total_cmp(&f[front[b]].objectives[o]));
        let lo = f[front[idx[0]]].objectives[o];
        let hi = f[front[idx[m - 1]]].objectives[o];
        d[idx[0]] = f64::INFINITY;
        d[idx[m - 1]] = f64::INFINITY;
        let span = hi - lo;
        if !(span.is_finite() && span > 0.0) {
            continue;
        }
        for w in 1..m - 1 {
            d[idx[w]] +=
                (f[front[idx[w + 1]]].objectives[o] - f[front[idx[w - 1]]].objectives[o]) / span;
        }
    }
    d
}

impl Nsga2 {
    /// `size` is the population (rounded up to even, at least 4).
    pub fn new(n: usize, size: usize, rng: ChaCha8Rng) -> Self {
        let size = size.max(4).div_ceil(2) * 2;
        Self {
            n,
            size,
            rng,
            population: Vec::new(),
            rank: Vec::new(),
            crowding: Vec::new(),
            asked: Vec::new(),
            generation: 0,
        }
    }

    /// Keeps `size` of the given points: whole fronts, the last by crowding.
    fn select(&mut self, pool: Vec<(Vec<f64>, Fitness)>) {
        let f: Vec<Fitness> = pool.iter().map(|p| p.1.clone()).collect();
        let mut keep: Vec<(usize, usize, f64)> = Vec::new();
        for (r, front) in fronts(&f).iter().enumerate() {
            let d = crowding(front, &f);
            if keep.len() + front.len() <= self.size {
                keep.extend(front.iter().zip(&d).map(|(&i, &c)| (i, r, c)));
            } else {
                let mut by: Vec<(usize, f64)> = front.iter().copied().zip(d).collect();
                by.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
                let room = self.size - keep.len();
                keep.extend(by[..room].iter().map(|&(i, c)| (i, r, c)));
            }
            if keep.len() == self.size {
                break;
            }
        }
        self.population = keep.iter().map(|&(i, _, _)| pool[i].clone()).collect();
        self.rank = keep.iter().map(|&(_, r, _)| r).collect();
        self.crowding = keep.iter().map(|&(_, _, c)| c).collect();
    }

    fn tournament(&mut self) -> usize {
        let n = self.population.len();
        let a = (uniform(&mut self.rng) * n as f64) as usize % n;
        let b = (uniform(&mut self.rng) * n as f64) as usize % n;
        let better = |x: usize, y: usize| {
            self.rank[x] < self.rank[y]
                || (self.rank[x] == self.rank[y] && self.crowding[x] > self.crowding[y])
        };
        if better(b, a) {
            b
        } else {
            a
        }
    }

    /// Bounded SBX on one pair of variables in [0, 1].
    fn sbx(&mut self, x1: f64, x2: f64) -> (f64, f64) {
        if uniform(&mut self.rng) > 0.5 || (x1 - x2).abs() < 1e-14 {
            return (x1, x2);
        }
        let (y1, y2) = (x1.min(x2), x1.max(x2));
        let spread = |beta: f64, u: f64| {
            let alpha = 2.0 - beta.powf(-(ETA_C + 1.0));
            if u <= 1.0 / alpha {
                (u * alpha).powf(1.0 / (ETA_C + 1.0))
            } else {
                (1.0 / (2.0 - u * alpha)).powf(1.0 / (ETA_C + 1.0))
            }
        };
        let u = uniform(&mut self.rng);
        let bq1 = spread(1.0 + 2.0 * y1 / (y2 - y1), u);
        let bq2 = spread(1.0 + 2.0 * (1.0 - y2) / (y2 - y1), u);
        let c1 = (0.5 * ((y1 + y2) - bq1 * (y2 - y1))).clamp(0.0, 1.0);
        let c2 = (0.5 * ((y1 + y2) + bq2 * (y2 - y1))).clamp(0.0, 1.0);
        if uniform(&mut self.rng) < 0.5 {
            (c2, c1)
        } else {
            (c1, c2)
        }
    }

    /// Bounded polynomial mutation of one variable in [0, 1].
    fn mutate(&mut self, y: f64) -> f64 {
        if uniform(&mut self.rng) >= 1.0 / self.n as f64 {
            return y;
        }
        let u = uniform(&mut self.rng);
        let mp = 1.0 / (ETA_M + 1.0);
        let dq = if u < 0.5 {
            let xy = 1.0 - y;
            (2.0 * u + (1.0 - 2.0 * u) * xy.powf(ETA_M + 1.0)).powf(mp) - 1.0
        } else {
            let xy = y;
            1.0 - (2.0 * (1.0 - u) + 2.0 * (u - 0.5) * xy.powf(ETA_M + 1.0)).powf(mp)
        };
        (y + dq).clamp(0.0, 1.0)
    }

    fn offspring(&mut self) -> Vec<Vec<f64>> {
        let mut kids = Vec::with_capacity(self.size);
        while kids.len() < self.size {
            let (a, b) = (self.tournament(), self.tournament());
            let (pa, pb) = (self.population[a].0.clone(), self.population[b].0.clone());
            let (mut c1, mut c2) = (pa.clone(), pb.clone());
            if uniform(&mut self.rng) < P_CROSS {
                for i in 0..self.n {
                    let (u, v) = self.sbx(pa[i], pb[i]);
                    c1[i] = u;
                    c2[i] = v;
                }
            }
            for i in 0..self.n {
                c1[i] = self.mutate(c1[i]);
                c2[i] = self.mutate(c2[i]);
            }
            kids.push(c1);
            kids.push(c2);
        }
        kids
    }

    /// The current parents with their fitness.
    pub fn population(&self) -> &[(Vec<f64>, Fitness)] {
        &self.population
    }
}

impl Method for Nsga2 {
    fn ask(&mut self) -> Vec<Vec<f64>> {
        self.asked = if self.population.is_empty() {
            (0..self.size)
                .map(|_| (0..self.n).map(|_| uniform(&mut self.rng)).collect())
                .collect()
        } else {
            self.offspring()
        };
        self.asked.clone()
    }

    fn tell(&mut self, fitness: &[Fitness]) {
        let mut pool = std::mem::take(&mut self.population);
        pool.extend(
            std::mem::take(&mut self.asked)
                .into_iter()
                .zip(fitness.iter().cloned()),
        );
        self.select(pool);
        self.generation += 1;
    }

    fn finished(&self) -> Option<&str> {
        None
    }

    fn describe(&self) -> String {
        format!(
            "NSGA-II, population {}, generation {}",
            self.size, self.generation
        )
    }
}
