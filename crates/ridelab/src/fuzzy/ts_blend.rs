//! The T-S blend Σ_i h_i(θ) M_i of vertex matrices, evaluated as the multilinear
//! polynomial it is, with the terms that vanish dropped: the form a simulation calls at
//! every right-hand-side evaluation.
//!
//! With grades m_j = M_j^1(θ_j) ∈ [0, 1] (`takagi_sugeno` module docs) and rule i the
//! vertex whose premises at their upper bound form the set T_i,
//!
//! Σ_i h_i M_i = Σ_T M_T Π_{j∈T} m_j Π_{j∉T} (1 − m_j) = Σ_S (Π_{j∈S} m_j) C_S,
//! C_S = Σ_{T⊆S} (−1)^{|S∖T|} M_T
//!
//! (expand each 1 − m_j and collect the monomials; C_S is the Möbius inversion of the
//! vertex matrices over the subsets of premises, computed by the fast transform in
//! p·2^p operations per entry). Sector nonlinearity (Tanaka & Wang 2001, §2.2) makes
//! every matrix entry affine in each premise, and in a vehicle's T-S model each premise
//! enters a few entries only: so C_∅ (the all-lower vertex) is the one dense term, each
//! C_{j} holds the few entries premise j moves, and every C_S with |S| ≥ 2 is zero up to
//! round-off. Storing only the non-zero entries turns 2^p dense matrix-vector products
//! into about one sparse one.
//!
//! An entry of C_S is dropped when |C_S| ≤ 2^{|S|+2} ε max_T |M_T| at that position: the
//! round-off of the 2^{|S|} signed vertex values that form it. A genuinely multilinear
//! entry (θ₁θ₂ in one matrix entry) is far above that and kept. The result equals the
//! plain vertex sum (`TsSystem::rhs`) to round-off (tested in `tests/takagi_sugeno.rs`
//! against it at random θ inside and outside the sectors).

use super::takagi_sugeno::{grades_into, Premise, TsSystem, MAX_PREMISES};
use nalgebra::DMatrix;

/// One non-zero entry of a term: y[row] += c_S · value · v_block[col].
#[derive(Debug, Clone, Copy)]
struct Entry {
    row: u32,
    block: u32,
    col: u32,
    value: f64,
}

/// The monomial Π_{j∈S} m_j (S as a bit mask over the premises) and its entries.
#[derive(Debug, Clone)]
struct Term {
    mask: u32,
    entries: Vec<Entry>,
}

/// Σ_i h_i(θ) Σ_b M_{i,b} v_b for vertex matrices M_{i,b} (rule i, block b, e.g. A_i, B_i,
/// E_i against x, u, w), as the sparse multilinear polynomial of the module docs.
#[derive(Debug, Clone)]
pub struct VertexBlend {
    /// The premises and their sectors (the grades are taken against them).
    premises: Vec<Premise>,
    rows: usize,
    terms: Vec<Term>,
}

impl VertexBlend {
    /// The blend of the vertex matrices `blocks[i]` of rule i (every rule the same number
    /// of blocks, block b of every rule the same shape with `rows` rows), rules in the
    /// binary order of `takagi_sugeno::build` (`vertices[i][j]` = 1 where premise j is at
    /// its upper bound).
    pub fn new(premises: &[Premise], vertices: &[Vec<u8>], blocks: &[Vec<&DMatrix<f64>>]) -> Self {
        let p = premises.len();
        let rows = blocks
            .first()
            .and_then(|b| b.first())
            .map_or(0, |m| m.nrows());
        // Rule index of each subset T (bit j of the mask = premise j at its upper bound).
        let mut rule_of = vec![0usize; 1 << p];
        for (i, v) in vertices.iter().enumerate() {
            let mask = v
                .iter()
                .enumerate()
                .fold(0usize, |a, (j, &b)| a | (usize::from(b == 1) << j));
            rule_of[mask] = i;
        }
        let mut by_mask: Vec<Vec<Entry>> = vec![Vec::new(); 1 << p];
        let mut c = vec![0.0; 1 << p];
        let first: &[&DMatrix<f64>] = blocks.first().map_or(&[], |b| b.as_slice());
        for (b, block0) in first.iter().enumerate() {
            let cols = block0.ncols();
            for col in 0..cols {
                for row in 0..rows {
                    let mut scale = 0.0f64;
                    for (mask, v) in c.iter_mut().enumerate() {
                        *v = blocks[rule_of[mask]][b][(row, col)];
                        scale = scale.max(v.abs());
                    }
                    if scale == 0.0 {
                        continue;
                    }
                    // Fast Möbius transform: C_S = Σ_{T⊆S} (−1)^{|S∖T|} M_T.
                    for j in 0..p {
                        for mask in 0..(1usize << p) {
                            if mask & (1 << j) != 0 {
                                c[mask] -= c[mask ^ (1 << j)];
                            }
                        }
                    }
                    for (mask, &v) in c.iter().enumerate() {
                        let bound = 4.0 * (1u64 << mask.count_ones()) as f64 * f64::EPSILON * scale;
                        if v.abs() > bound || (mask == 0 && v != 0.0) {
                            by_mask[mask].push(Entry {
                                row: row as u32,
                                block: b as u32,
                                col: col as u32,
                                value: v,
                            });
                        }
                    }
                }
            }
        }
        let terms = by_mask
            .into_iter()
            .enumerate()
            .filter(|(_, e)| !e.is_empty())
            .map(|(mask, entries)| Term {
                mask: mask as u32,
                entries,
            })
            .collect();
        VertexBlend {
            premises: premises.to_vec(),
            rows,
            terms,
        }
    }

    /// The blend of a T-S system's [A_i | B_i | E_i], applied to (x, u, w) by
    /// [`VertexBlend::apply`].
    pub fn of_system(ts: &TsSystem) -> Self {
        let vertices: Vec<Vec<u8>> = ts.rules.iter().map(|r| r.vertex.clone()).collect();
        let blocks: Vec<Vec<&DMatrix<f64>>> =
            ts.rules.iter().map(|r| vec![&r.a, &r.b, &r.e]).collect();
        Self::new(&ts.premises, &vertices, &blocks)
    }

    /// Number of rows of the result.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The monomials kept: per term, its premise set S as a bit mask (bit j for premise j)
    /// and how many non-zero entries C_S has.
    pub fn terms(&self) -> impl Iterator<Item = (u32, usize)> + '_ {
        self.terms.iter().map(|t| (t.mask, t.entries.len()))
    }

    /// Non-zero coefficients kept over all terms (the work of one `apply`).
    pub fn nonzeros(&self) -> usize {
        self.terms.iter().map(|t| t.entries.len()).sum()
    }

    /// y = Σ_i h_i(θ) Σ_b M_{i,b} v_b, θ clipped to the sectors; `v[b]` is block b's
    /// vector. Allocates nothing.
    pub fn apply(&self, theta: &[f64], v: &[&[f64]], y: &mut [f64]) {
        let mut m = [0.0; MAX_PREMISES];
        grades_into(&self.premises, theta, &mut m[..self.premises.len()]);
        y.fill(0.0);
        for term in &self.terms {
            let mut c = 1.0;
            let mut bits = term.mask;
            while bits != 0 {
                c *= m[bits.trailing_zeros() as usize];
                bits &= bits - 1;
            }
            if c == 0.0 {
                continue;
            }
            for e in &term.entries {
                y[e.row as usize] += c * e.value * v[e.block as usize][e.col as usize];
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::fuzzy::takagi_sugeno::{build, TsModel};
    use rand_chacha::ChaCha8Rng;
    use rand_core::{Rng, SeedableRng};

    /// Three premises. Multilinear (not affine) in θ: A₀₀ = −1 + θ₀θ₁,
    /// A₁₁ = −2 + θ₀θ₁θ₂, A₁₂ = 0.7 θ₂, B₁ = 1 + θ₂, so that single, pair and triple terms
    /// are all non-zero. Affine: A₀₀ = −1 + θ₀ + θ₁, A₁₁ = −2 + θ₂, the rest the same, so
    /// that every term of two or more premises vanishes. Constant entries around them.
    struct Multilinear {
        affine: bool,
    }

    impl TsModel for Multilinear {
        fn states(&self) -> Vec<String> {
            vec!["x0".into(), "x1".into(), "x2".into()]
        }
        fn inputs(&self) -> Vec<String> {
            vec!["u".into()]
        }
        fn disturbances(&self) -> Vec<String> {
            vec!["w0".into(), "w1".into()]
        }
        fn premises(&self) -> Vec<Premise> {
            [(-1.0, 2.0), (0.5, 4.0), (-3.0, -1.0)]
                .iter()
                .enumerate()
                .map(|(j, &(min, max))| Premise {
                    name: format!("p{j}"),
                    min,
                    max,
                })
                .collect()
        }
        fn premise_values(&self, x: &[f64], _u: &[f64]) -> Vec<f64> {
            x.to_vec()
        }
        fn matrices(&self, t: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
            let (a00, a11) = if self.affine {
                (-1.0 + t[0] + t[1], -2.0 + t[2])
            } else {
                (-1.0 + t[0] * t[1], -2.0 + t[0] * t[1] * t[2])
            };
            let a = DMatrix::from_row_slice(
                3,
                3,
                &[a00, 0.3, 0.0, 0.1, a11, 0.7 * t[2], 0.0, 1.5, -0.5],
            );
            let b = DMatrix::from_row_slice(3, 1, &[0.0, 1.0 + t[2], 0.2]);
            let e = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 0.4, 0.0, 0.0]);
            (a, b, e)
        }
    }

    #[test]
    fn the_blend_equals_the_vertex_sum_inside_and_outside_the_sectors() {
        for affine in [false, true] {
            let ts = build(&Multilinear { affine }).unwrap();
            let blend = VertexBlend::of_system(&ts);
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let mut r =
                |lo: f64, hi: f64| lo + (hi - lo) * (rng.next_u64() as f64 / u64::MAX as f64);
            for _ in 0..200 {
                // Up to 50 % beyond each sector, so that clipping is exercised too.
                let theta = [r(-2.5, 3.5), r(-1.25, 5.75), r(-4.0, 0.0)];
                let x = [r(-1.0, 1.0), r(-1.0, 1.0), r(-1.0, 1.0)];
                let (u, w) = ([r(-1.0, 1.0)], [r(-1.0, 1.0), r(-1.0, 1.0)]);
                let want = ts.rhs(&theta, &x, &u, &w);
                let mut got = [0.0; 3];
                blend.apply(&theta, &[&x, &u, &w], &mut got);
                for (g, e) in got.iter().zip(&want) {
                    assert!(
                        (g - e).abs() <= 1e-13 * (1.0 + e.abs()),
                        "affine {affine}: {got:?} vs {want:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn only_the_terms_that_do_not_vanish_are_kept() {
        // Multilinear: every subset of premises has a monomial.
        let blend = VertexBlend::of_system(&build(&Multilinear { affine: false }).unwrap());
        let masks: Vec<u32> = blend.terms.iter().map(|t| t.mask).collect();
        assert_eq!(masks, (0..8).collect::<Vec<u32>>());
        // Affine: the constant term and one per premise, whose round-off pairs are dropped.
        let blend = VertexBlend::of_system(&build(&Multilinear { affine: true }).unwrap());
        let kept: Vec<(u32, usize)> = blend
            .terms
            .iter()
            .map(|t| (t.mask, t.entries.len()))
            .collect();
        // ∅: A's 7 non-zero entries at the all-lower vertex, B's 2, E's 2; {0} and {1}: A₀₀;
        // {2}: A₁₁, A₁₂ and B₁.
        assert_eq!(kept, vec![(0b000, 11), (0b001, 1), (0b010, 1), (0b100, 3)]);
        assert_eq!(blend.nonzeros(), 16);
    }
}
