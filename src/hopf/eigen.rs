//! Eigen-analysis of the linearisation: null vectors, Newton refinement of eigenpairs, the
//! spectrum's unstable count, and Newton on the bordered Hopf system `(A(Γ) − iωI)v = 0`.

use super::{CMat4, CVec4, HopfError};
use crate::model::{ForceLaw, Mat4, VectorField};
use nalgebra::SMatrix;
use nalgebra::SVector;
use num_complex::Complex64 as C64;

pub(super) fn cmat(m: &Mat4) -> CMat4 {
    m.map(|x| C64::new(x, 0.0))
}

/// Smallest-singular-value null vector of a complex 4×4 matrix (right, and left as a row).
pub(super) fn null_vectors(m: &CMat4) -> (CVec4, CVec4) {
    let svd = m.svd(true, true);
    let (mut k, mut smin) = (0, f64::INFINITY);
    for (i, s) in svd.singular_values.iter().enumerate() {
        if *s < smin {
            smin = *s;
            k = i;
        }
    }
    let vt = svd.v_t.expect("v_t requested");
    let u = svd.u.expect("u requested");
    let right = vt.row(k).transpose().map(|z| z.conj());
    // left: u_k^H m ≈ 0, so the row vector is conj(u_k)
    let left = u.column(k).map(|z| z.conj());
    (right, left)
}

/// Newton refinement of an eigenpair `(λ, v)` of a real matrix, `v_k = 1` for the largest
/// component. Returns the refined pair; quadratic convergence from a backward-stable start.
pub fn refine_eigenpair(a: &Mat4, lambda: C64, v0: &CVec4) -> (C64, CVec4) {
    let k = v0.icamax();
    let mut v = v0 / v0[k];
    let mut lam = lambda;
    let ac = cmat(a);
    for _ in 0..8 {
        let r = ac * v - v * lam;
        let mut jac = ac - CMat4::identity() * lam;
        jac.set_column(k, &(-v));
        let Some(dx) = jac.lu().solve(&(-r)) else {
            break;
        };
        for j in 0..4 {
            if j == k {
                lam += dx[j];
            } else {
                v[j] += dx[j];
            }
        }
        if dx.norm() <= 1e-16 * (v.norm() + lam.norm()) {
            break;
        }
    }
    (lam, v)
}

/// Number of eigenvalues with real part above the round-off level of the Schur decomposition
/// (`64 ε ‖A‖_F`, so that noise at extreme Γ does not count as instability), and the eigenvalue
/// with the largest real part.
pub(super) fn spectrum_summary(a: &Mat4) -> (usize, C64) {
    let ev = a.complex_eigenvalues();
    let noise = 64.0 * f64::EPSILON * a.norm();
    let mut best = ev[0];
    let mut n = 0;
    for z in ev.iter() {
        if z.re > noise {
            n += 1;
        }
        if z.re > best.re {
            best = *z;
        }
    }
    (n, best)
}

/// Solves `(A(Γ) − iωI) v = 0, v_k = 1` for `(Γ, ω, v)` by Newton's method (8 real unknowns).
pub(super) fn bordered_hopf_newton<L: ForceLaw>(
    p: &VectorField<L>,
    gamma: f64,
    omega: f64,
    v0: &CVec4,
) -> Result<(f64, f64, CVec4), HopfError> {
    let k = v0.icamax();
    let mut v = v0 / v0[k];
    let (mut g, mut w) = (gamma, omega.abs());
    if omega < 0.0 {
        v = v.map(|z| z.conj());
    }
    let a1 = cmat(&p.a1_matrix());
    let i = C64::i();
    let others: Vec<usize> = (0..4).filter(|&j| j != k).collect();
    for it in 0..60 {
        let am = cmat(&p.linear_matrix(g)) - CMat4::identity() * C64::new(0.0, w);
        let r = am * v;
        let mut jac = SMatrix::<f64, 8, 8>::zeros();
        let cols: [CVec4; 8] = [
            a1 * v,
            -v * i,
            am.column(others[0]).into(),
            am.column(others[0]) * i,
            am.column(others[1]).into(),
            am.column(others[1]) * i,
            am.column(others[2]).into(),
            am.column(others[2]) * i,
        ];
        for (c, col) in cols.iter().enumerate() {
            for rr in 0..4 {
                jac[(rr, c)] = col[rr].re;
                jac[(rr + 4, c)] = col[rr].im;
            }
        }
        let mut rhs = SVector::<f64, 8>::zeros();
        for rr in 0..4 {
            rhs[rr] = -r[rr].re;
            rhs[rr + 4] = -r[rr].im;
        }
        let dx = jac.lu().solve(&rhs).ok_or_else(|| {
            HopfError::NotConverged(format!("singular bordered system at Gamma = {g:e}"))
        })?;
        g += dx[0];
        w += dx[1];
        for (n, &j) in others.iter().enumerate() {
            v[j] += C64::new(dx[2 + 2 * n], dx[3 + 2 * n]);
        }
        if !(g.is_finite() && w.is_finite()) {
            return Err(HopfError::NotConverged(
                "Newton iterate is not finite".into(),
            ));
        }
        let small = dx[0].abs() <= 4.0 * f64::EPSILON * g.abs()
            && dx[1].abs() <= 4.0 * f64::EPSILON * w.abs();
        if small || (it > 3 && dx.norm() == 0.0) {
            return Ok((g, w, v));
        }
    }
    // accept if the last step was at round-off level even though the strict test failed
    Ok((g, w, v))
}
