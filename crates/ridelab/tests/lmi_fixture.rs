//! The LMI layer against an independent SDP solver: every case of
//! tests/fixtures/lmi/lmi_cases.json (cvxpy 1.9.3 + CVXOPT 1.3.3, cross-checked with SCS;
//! script and pinned versions beside it) solved by `lmi::synthesize` (Clarabel). The
//! optimal value (tr X or γ) and the status must agree; gains are not unique, so ours are
//! checked by the eigenvalues of every LMI instead.
#![cfg(feature = "lmi")]

use nalgebra::DMatrix;
use ridelab::fuzzy::takagi_sugeno::{Premise, Rule, TsSystem};
use ridelab::lmi::pdc::{InputBound, PdcStatus};
use ridelab::lmi::{synthesize, PdcProblem, PdcSpec, Performance, SdpSettings};
use serde_json::Value;

fn mat(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).expect("matrix rows");
    let (r, c) = (rows.len(), rows.first().map_or(0, |x| x.len()));
    DMatrix::from_row_iterator(r, c, rows.into_iter().flatten())
}

fn mats(v: &Value) -> Vec<DMatrix<f64>> {
    v.as_array()
        .expect("list of matrices")
        .iter()
        .map(mat)
        .collect()
}

/// A T-S system with the fixture's vertex matrices (premise names are placeholders; the
/// LMIs only see the rules).
fn system(case: &Value) -> TsSystem {
    let a = mats(&case["A"]);
    let b = mats(&case["B"]);
    let (n, m) = (a[0].nrows(), b[0].ncols());
    let e = if case["E"].is_null() {
        vec![DMatrix::zeros(n, 1); a.len()]
    } else {
        mats(&case["E"])
    };
    let nw = e[0].ncols();
    TsSystem {
        states: (0..n).map(|k| format!("x{k}")).collect(),
        inputs: (0..m).map(|k| format!("u{k}")).collect(),
        disturbances: (0..nw).map(|k| format!("w{k}")).collect(),
        premises: vec![Premise {
            name: "p".into(),
            min: 0.0,
            max: 1.0,
        }],
        rules: a
            .into_iter()
            .zip(b)
            .zip(e)
            .map(|((a, b), e)| Rule {
                vertex: vec![0],
                a,
                b,
                e,
            })
            .collect(),
    }
}

#[test]
fn clarabel_matches_cvxopt_on_every_fixture_case() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/lmi/lmi_cases.json"
    ))
    .expect("fixture");
    let doc: Value = serde_json::from_str(&text).expect("json");
    let cases = doc["cases"].as_array().expect("cases");
    assert!(cases.len() >= 8);
    for case in cases {
        let name = case["name"].as_str().expect("name");
        let ts = system(case);
        let hinf = case["problem"] == "hinf";
        let performance = hinf.then(|| Performance {
            names: (0..mat(&case["C"][0]).nrows())
                .map(|k| format!("z{k}"))
                .collect(),
            c: mats(&case["C"]),
            d: mats(&case["D"]),
            f: mats(&case["F"]),
        });
        let input_bound = case["input_limit"].as_f64().map(|limit| InputBound {
            limit,
            points: serde_json::from_value(case["points"].clone()).expect("points"),
        });
        let spec = PdcSpec {
            problem: if hinf {
                PdcProblem::Hinf
            } else {
                PdcProblem::Stabilisation
            },
            decay_rate: case["alpha"].as_f64().expect("alpha"),
            performance,
            input_bound,
            margin: None,
            state_scale: None,
            fixed_gamma: None,
            refine_gamma: false,
            settings: SdpSettings::default(),
        };
        let d = synthesize(&ts, &spec).expect("synthesize");
        // The same problem solved in scaled coordinates (the path `ts synthesize` takes):
        // the same status and the same optimum (γ or tr X). The strictness margin acts in the
        // solved coordinates, so it is set small here (1e-7) for the optima to coincide.
        let n = ts.states.len();
        let scaled = PdcSpec {
            state_scale: Some((0..n).map(|k| [0.1, 7.0, 0.5, 3.0][k % 4]).collect()),
            fixed_gamma: None,
            refine_gamma: true,
            margin: Some(1e-7),
            ..spec.clone()
        };
        let ds = synthesize(&ts, &scaled).expect("synthesize scaled");
        if case["status"] == "infeasible" {
            assert_eq!(ds.status, PdcStatus::Infeasible, "{name} (scaled)");
        } else {
            assert_eq!(ds.status, PdcStatus::Feasible, "{name} (scaled)");
            assert!(ds.checks.iter().all(|c| c.holds()), "{name} (scaled)");
            let got = if hinf {
                ds.gamma.expect("γ")
            } else {
                ds.x.as_ref().expect("X").trace()
            };
            let want = case["objective"].as_f64().expect("objective");
            assert!(
                (got - want).abs() <= 1e-4 * want,
                "{name} scaled: {got} vs {want}"
            );
            // With refinement, the bracket [gamma_lower, gamma] holds the reference optimum.
            if let Some(lo) = ds.gamma_lower {
                assert!(
                    lo <= want * (1.0 + 1e-4),
                    "{name}: lower bound {lo} above {want}"
                );
            }
        }
        match case["status"].as_str().expect("status") {
            "infeasible" => {
                assert_eq!(d.status, PdcStatus::Infeasible, "{name}");
                assert!(d.gains.is_empty(), "{name}: no controller when infeasible");
            }
            _ => {
                assert_eq!(
                    d.status,
                    PdcStatus::Feasible,
                    "{name}: {:?}",
                    d.solver_status
                );
                let want = case["objective"].as_f64().expect("objective");
                let got = if hinf {
                    d.gamma.expect("gamma")
                } else {
                    d.x.as_ref().expect("X").trace()
                };
                assert!(
                    (got - want).abs() <= 1e-4 * want.abs(),
                    "{name}: ours {got}, CVXOPT {want}"
                );
                // Our own gains satisfy every LMI strictly (independent eigenvalue check).
                assert!(d.checks.iter().all(|c| c.holds()), "{name}");
                // X P = I, K_j = M_j X⁻¹ reproduces the closed-loop vertex Hurwitz property.
                let (x, p) = (d.x.as_ref().expect("X"), d.p.as_ref().expect("P"));
                assert!((x * p - DMatrix::identity(x.nrows(), x.nrows())).amax() < 1e-8);
                for (i, rule) in ts.rules.iter().enumerate() {
                    let g = &rule.a + &rule.b * &d.gains[i];
                    let max_re = g
                        .complex_eigenvalues()
                        .iter()
                        .map(|c| c.re)
                        .fold(f64::NEG_INFINITY, f64::max);
                    assert!(
                        max_re < -spec.decay_rate + 1e-6,
                        "{name} rule {i}: {max_re}"
                    );
                }
            }
        }
    }
}

/// A pair whose input matrices agree (B_i = B_j) is implied by its two diagonal LMIs
/// (Υ_ij + Υ_ji = Υ_ii + Υ_jj), so it is not listed. Four rules whose B depends on the
/// second premise only: 4 diagonal and the 4 cross LMIs between the two B classes, plus
/// X ⪰ I. The design must meet all 10 pair conditions, the unlisted ones included
/// (checked here from X and M_j = K_j X with plain matrix products), and its decay bound.
#[test]
fn pairs_with_equal_input_matrices_are_implied_and_not_listed() {
    let a = |k: f64, c: f64| DMatrix::from_row_slice(2, 2, &[0.0, 1.0, k, -c]);
    let b = |g: f64| DMatrix::from_row_slice(2, 1, &[0.0, g]);
    let vertices = [
        (a(1.0, 0.1), 1.0),
        (a(1.0, 0.1), 2.0),
        (a(-2.0, 0.5), 1.0),
        (a(-2.0, 0.5), 2.0),
    ];
    let premise = |name: &str| Premise {
        name: name.into(),
        min: 0.0,
        max: 1.0,
    };
    let ts = TsSystem {
        states: vec!["x0".into(), "x1".into()],
        inputs: vec!["u".into()],
        disturbances: vec!["w".into()],
        premises: vec![premise("p0"), premise("p1")],
        rules: vertices
            .iter()
            .enumerate()
            .map(|(i, (a, g))| Rule {
                vertex: vec![(i >> 1) as u8, (i & 1) as u8],
                a: a.clone(),
                b: b(*g),
                e: DMatrix::zeros(2, 1),
            })
            .collect(),
    };
    let spec = PdcSpec {
        problem: PdcProblem::Stabilisation,
        decay_rate: 0.5,
        performance: None,
        input_bound: None,
        margin: None,
        fixed_gamma: None,
        refine_gamma: false,
        state_scale: None,
        settings: SdpSettings::default(),
    };
    let d = synthesize(&ts, &spec).expect("synthesis");
    assert_eq!(d.status, PdcStatus::Feasible);
    assert_eq!(d.n_lmis, 4 + 4 + 1, "{:?}", d.checks);
    let listed: Vec<&str> = d.checks.iter().map(|c| c.name.as_str()).collect();
    assert!(listed.contains(&"rules 0,1") && !listed.contains(&"rules 0,2"));
    let x = d.x.as_ref().expect("X");
    let m: Vec<DMatrix<f64>> = d.gains.iter().map(|k| k * x).collect();
    let ups = |i: usize, j: usize| {
        let q = &ts.rules[i].a * x + &ts.rules[i].b * &m[j];
        &q + q.transpose() + x * (2.0 * spec.decay_rate)
    };
    for i in 0..4 {
        for j in i..4 {
            let s = if i == j {
                ups(i, i)
            } else {
                ups(i, j) + ups(j, i)
            };
            let max = s.symmetric_eigenvalues().max();
            assert!(max < 0.0, "pair ({i}, {j}): largest eigenvalue {max}");
        }
    }
}
