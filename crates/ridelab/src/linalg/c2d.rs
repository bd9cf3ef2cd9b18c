//! Zero-order-hold discretisation of a continuous linear system.

use nalgebra::DMatrix;

/// Zero-order-hold discretisation: exp([[A, B], [0, 0]] T) = [[A_d, B_d], [0, I]].
/// (Van Loan, "Computing integrals involving the matrix exponential", IEEE Trans.
/// Automatic Control 23(3):395–404, 1978.)
pub fn c2d(a: &DMatrix<f64>, b: &DMatrix<f64>, ts: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * ts));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * ts));
    let e = aug.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}
