//! The optimisers on problems with known answers, before any vehicle: CMA-ES and
//! Nelder–Mead reach the minimiser of a shifted sphere and of Rosenbrock's valley, a
//! constraint active at the optimum is met with equality (Deb's rules, no penalty), and
//! NSGA-II's front on ZDT1 (E. Zitzler, K. Deb, L. Thiele, Evol. Comput. 8 (2000)
//! 173–195) lies on the true front f₂ = 1 − √f₁ and spans it.
#![allow(clippy::unwrap_used)]

use ridelab::study::optimize::cmaes::{CmaEs, CmaEsSettings};
use ridelab::study::optimize::fitness::non_dominated;
use ridelab::study::optimize::nelder_mead::{NelderMead, NelderMeadSettings};
use ridelab::study::optimize::nsga2::Nsga2;
use ridelab::study::optimize::{Fitness, Method};

/// Runs a method to its end or `budget` evaluations; every point and its fitness.
fn drive(
    m: &mut dyn Method,
    budget: usize,
    f: impl Fn(&[f64]) -> Fitness,
) -> Vec<(Vec<f64>, Fitness)> {
    let mut all = Vec::new();
    loop {
        let xs = m.ask();
        if xs.is_empty() || all.len() + xs.len() > budget {
            break;
        }
        for x in &xs {
            assert!(
                x.iter().all(|v| (0.0..=1.0).contains(v)),
                "{x:?} outside the cube"
            );
        }
        let fit: Vec<Fitness> = xs.iter().map(|x| f(x)).collect();
        m.tell(&fit);
        all.extend(xs.into_iter().zip(fit));
    }
    all
}

fn best(all: &[(Vec<f64>, Fitness)]) -> &(Vec<f64>, Fitness) {
    all.iter().min_by(|a, b| a.1.cmp_single(&b.1)).unwrap()
}

fn sphere(x: &[f64]) -> Fitness {
    Fitness::new(
        vec![x
            .iter()
            .enumerate()
            .map(|(i, v)| (v - 0.2 - 0.1 * i as f64).powi(2))
            .sum()],
        0.0,
    )
}

/// Rosenbrock on [-2, 2]ⁿ mapped to the cube: minimum 0 at x = 1, u = 0.75.
fn rosenbrock(u: &[f64]) -> Fitness {
    let x: Vec<f64> = u.iter().map(|v| 4.0 * v - 2.0).collect();
    let f = x
        .windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum();
    Fitness::new(vec![f], 0.0)
}

fn rng(seed: u64) -> rand_chacha::ChaCha8Rng {
    ridelab::scenario::build::rng(seed, 0)
}

fn cma(n: usize, seed: u64) -> CmaEs {
    CmaEs::new(
        CmaEsSettings {
            start: vec![0.5; n],
            sigma0: 0.3,
            population: 0,
            restarts: 2,
            tol_x: 1e-8,
            tol_fun: 1e-14,
        },
        rng(seed),
    )
}

#[test]
fn cma_es_finds_the_sphere_and_rosenbrock_minimisers() {
    let all = drive(&mut cma(5, 1), 4000, sphere);
    let (x, f) = best(&all);
    assert!(f.objectives[0] < 1e-10, "{f:?} at {x:?}");
    let all = drive(&mut cma(4, 2), 20_000, rosenbrock);
    let (x, f) = best(&all);
    assert!(f.objectives[0] < 1e-8, "{f:?}");
    assert!(x.iter().all(|v| (v - 0.75).abs() < 1e-4), "{x:?}");
    // Deterministic: the same seed asks for the same points.
    let again = drive(&mut cma(4, 2), 20_000, rosenbrock);
    assert_eq!(all.len(), again.len());
    assert!(all.iter().zip(&again).all(|(a, b)| a.0 == b.0));
}

#[test]
fn nelder_mead_finds_rosenbrock_in_two_dimensions() {
    let mut m = NelderMead::new(NelderMeadSettings {
        start: vec![0.3, 0.6],
        step: 0.1,
        tol_x: 1e-9,
        tol_fun: 1e-12,
    });
    let all = drive(&mut m, 5000, rosenbrock);
    assert!(
        m.finished().is_some(),
        "did not converge in {} evaluations",
        all.len()
    );
    let (x, f) = best(&all);
    assert!(
        f.objectives[0] < 1e-10 && x.iter().all(|v| (v - 0.75).abs() < 1e-4),
        "{x:?} {f:?}"
    );
}

#[test]
fn an_active_constraint_is_met_with_equality() {
    // Minimise the sphere centred at 0.2 subject to x0 >= 0.4: optimum x0 = 0.4.
    let f = |x: &[f64]| {
        let s = sphere(x);
        Fitness::new(s.objectives, (0.4 - x[0]).max(0.0))
    };
    let all = drive(&mut cma(2, 3), 4000, f);
    let (x, fit) = best(&all);
    assert!(
        fit.feasible() && (x[0] - 0.4).abs() < 1e-5 && (x[1] - 0.3).abs() < 1e-4,
        "{x:?}"
    );
    let mut nm = NelderMead::new(NelderMeadSettings {
        start: vec![0.8, 0.8],
        step: 0.1,
        tol_x: 1e-9,
        tol_fun: 1e-12,
    });
    let all = drive(&mut nm, 4000, f);
    let (x, fit) = best(&all);
    assert!(fit.feasible() && (x[0] - 0.4).abs() < 1e-4, "{x:?}");
}

#[test]
fn nsga2_front_on_zdt1_lies_on_and_spans_the_true_front() {
    let n = 6;
    let zdt1 = |x: &[f64]| {
        let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64;
        Fitness::new(vec![x[0], g * (1.0 - (x[0] / g).sqrt())], 0.0)
    };
    let mut m = Nsga2::new(n, 60, rng(4));
    let all = drive(&mut m, 60 * 150, zdt1);
    let fit: Vec<Fitness> = m.population().iter().map(|p| p.1.clone()).collect();
    let front: Vec<&Fitness> = non_dominated(&fit).into_iter().map(|k| &fit[k]).collect();
    assert!(front.len() >= 40, "{} points on the front", front.len());
    for f in &front {
        let (f1, f2) = (f.objectives[0], f.objectives[1]);
        assert!(
            f2 - (1.0 - f1.sqrt()) < 0.02,
            "({f1}, {f2}) is off the true front"
        );
    }
    let mut f1: Vec<f64> = front.iter().map(|f| f.objectives[0]).collect();
    f1.sort_by(f64::total_cmp);
    assert!(f1[0] < 0.02 && f1[f1.len() - 1] > 0.95, "{f1:?}");
    assert!(f1.windows(2).all(|w| w[1] - w[0] < 0.1), "gaps in {f1:?}");
    assert_eq!(all.len(), 60 * 150);
}
