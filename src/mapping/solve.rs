//! Sparse solves with faer: Cholesky for the symmetric positive definite cotangent system,
//! LU for the non-symmetric mean-value system. faer runs sequentially here (no `rayon`
//! feature), so results are bit-identical for any thread count; parallelism is across patches.

use faer::linalg::solvers::SolveCore;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, Side};

fn matrix(n: usize, triplets: &[(u32, u32, f64)]) -> Result<SparseColMat<usize, f64>, String> {
    let entries: Vec<Triplet<usize, usize, f64>> = triplets
        .iter()
        .map(|&(i, j, v)| Triplet::new(i as usize, j as usize, v))
        .collect();
    SparseColMat::try_new_from_triplets(n, n, &entries).map_err(|e| format!("{e:?}"))
}

fn rhs_matrix(rhs: &[[f64; 2]]) -> Mat<f64> {
    Mat::from_fn(rhs.len(), 2, |i, j| rhs[i][j])
}

fn columns(m: &Mat<f64>) -> Vec<[f64; 2]> {
    (0..m.nrows()).map(|i| [m[(i, 0)], m[(i, 1)]]).collect()
}

/// Solves `A x = b` for two right-hand sides with a sparse Cholesky factorisation of the SPD
/// matrix `A` given as triplets (duplicates are summed; only the lower triangle is read).
pub fn solve_spd(
    n: usize,
    triplets: &[(u32, u32, f64)],
    rhs: &[[f64; 2]],
) -> Result<Vec<[f64; 2]>, String> {
    let a = matrix(n, triplets)?;
    let llt = a.sp_cholesky(Side::Lower).map_err(|e| format!("{e:?}"))?;
    let mut x = rhs_matrix(rhs);
    llt.solve_in_place_with_conj(Conj::No, x.as_mut());
    Ok(columns(&x))
}

/// Solves `A x = b` for two right-hand sides with a sparse LU factorisation (partial
/// pivoting) of the general matrix `A` given as triplets (duplicates are summed).
pub fn solve_general(
    n: usize,
    triplets: &[(u32, u32, f64)],
    rhs: &[[f64; 2]],
) -> Result<Vec<[f64; 2]>, String> {
    let a = matrix(n, triplets)?;
    let lu = a.sp_lu().map_err(|e| format!("{e:?}"))?;
    let mut x = rhs_matrix(rhs);
    lu.solve_in_place_with_conj(Conj::No, x.as_mut());
    Ok(columns(&x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_solvers_solve_a_small_system() {
        // Tridiagonal SPD [2 -1 0; -1 2 -1; 0 -1 2], x = (1, 2, 3) and (0, 1, 0).
        let t = [
            (0, 0, 2.0),
            (0, 1, -1.0),
            (1, 0, -1.0),
            (1, 1, 1.0),
            (1, 1, 1.0),
            (1, 2, -1.0),
            (2, 1, -1.0),
            (2, 2, 2.0),
        ];
        let b = [[0.0, -1.0], [0.0, 2.0], [4.0, -1.0]];
        for x in [
            solve_spd(3, &t, &b).unwrap(),
            solve_general(3, &t, &b).unwrap(),
        ] {
            for (xi, want) in x.iter().zip([[1.0, 0.0], [2.0, 1.0], [3.0, 0.0]]) {
                assert!((xi[0] - want[0]).abs() < 1e-14 && (xi[1] - want[1]).abs() < 1e-14);
            }
        }
        // Non-symmetric.
        let t = [(0, 0, 2.0), (0, 1, 1.0), (1, 1, 3.0)];
        let x = solve_general(2, &t, &[[4.0, 1.0], [3.0, 0.0]]).unwrap();
        assert!((x[0][0] - 1.5).abs() < 1e-15 && (x[1][0] - 1.0).abs() < 1e-15);
        assert!((x[0][1] - 0.5).abs() < 1e-15 && x[1][1].abs() < 1e-15);
    }
}
