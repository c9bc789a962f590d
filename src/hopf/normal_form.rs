//! The first Lyapunov coefficient from the model's multilinear derivatives at the equilibrium.

use super::CVec4;
use crate::model::{ForceLaw, Mat4, VectorField};
use nalgebra::Matrix4;
use num_complex::Complex64 as C64;

/// The first Lyapunov coefficient `l1` at a Hopf point with frequency `β` (rad/s), `A⁰` the
/// Jacobian there, `c` the right and `cl` the left (row) eigenvector for `iβ` with `cl·c = 1`
/// (Kuznetsov, *Elements of Applied Bifurcation Theory*, eq. 3.20, physical time):
///
/// ```text
/// l1 = Re[⟨p, C(q,q,q̄)⟩ − 2⟨p, B(q, A⁻¹B(q,q̄))⟩ + ⟨p, B(q̄, (2iβI − A)⁻¹B(q,q))⟩] / (2β)
/// ```
///
/// with `q = c/|c|`, `⟨p, ·⟩ = wᵀ·`, `w = |c|·cl` (so `⟨p, q⟩ = 1`), `B = D²f(0)` and
/// `C = D³f(0)` from [`VectorField`]. Negative: supercritical. Dimensionless in the
/// normalisation `|q| = 1` (units of `1/(s · z²)` with `z` nondimensional).
pub fn first_lyapunov<L: ForceLaw>(
    field: &VectorField<L>,
    a0: &Mat4,
    beta: f64,
    c: &CVec4,
    cl: &CVec4,
) -> f64 {
    let q = c / C64::new(c.norm(), 0.0);
    let w = cl * C64::new(c.norm(), 0.0); // w^T q = cl^T c = 1
    let qb = q.map(|z| z.conj());
    let dot = |v: &CVec4| (w.transpose() * v)[0];
    let mut sum = dot(&field.third_at_rest(&q, &q, &qb));
    let b11 = field.second_at_rest(&q, &qb);
    let b20 = field.second_at_rest(&q, &q);
    let ac = a0.map(|x| C64::new(x, 0.0));
    // an odd model (the paper's) has B = 0: the resolvent terms vanish exactly, no solve needed
    if b11 != CVec4::zeros() {
        if let Some(h) = ac.lu().solve(&b11) {
            sum -= 2.0 * dot(&field.second_at_rest(&q, &h));
        }
    }
    if b20 != CVec4::zeros() {
        let shifted = Matrix4::<C64>::identity() * C64::new(0.0, 2.0 * beta) - ac;
        if let Some(h) = shifted.lu().solve(&b20) {
            sum += dot(&field.second_at_rest(&qb, &h));
        }
    }
    sum.re / (2.0 * beta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::force::{CVec4, ForceLaw};
    use crate::model::{State, WheelsetParams};

    /// The wheelset in other coordinates `x = y + Q(y, y)` (`Q` a symmetric bilinear map):
    /// `g(y) = (I + 2Q(y, ·))⁻¹ f(y + Q(y, y))` has the same linear part but `D²g(0) ≠ 0`. Only
    /// its multilinear derivatives at rest are needed, from the expansion to third order:
    /// `g₂(y) = A Q(y,y) − 2Q(y, Ay)`, `g₃(y) = C(y,y,y)/6 − 2Q(y, A Q(y,y)) + 4Q(y, Q(y, Ay))`.
    struct Transformed {
        field: VectorField,
        a: Mat4,
        q: [[[f64; 4]; 4]; 4],
    }

    impl Transformed {
        fn quad(&self, u: &CVec4, v: &CVec4) -> CVec4 {
            let mut r = CVec4::zeros();
            for i in 0..4 {
                for j in 0..4 {
                    for k in 0..4 {
                        r[i] += u[j] * v[k] * self.q[i][j][k];
                    }
                }
            }
            r
        }
        fn ac(&self) -> Matrix4<C64> {
            self.a.map(|x| C64::new(x, 0.0))
        }
        /// `D²g(0)[y, y] = 2 g₂(y)`.
        fn second_diag(&self, y: &CVec4) -> CVec4 {
            let a = self.ac();
            (a * self.quad(y, y) - self.quad(y, &(a * y)) * C64::new(2.0, 0.0)) * C64::new(2.0, 0.0)
        }
        /// `D³g(0)[y, y, y] = 6 g₃(y)`.
        fn third_diag(&self, y: &CVec4) -> CVec4 {
            let a = self.ac();
            let c = self.field.third_at_rest(y, y, y) / C64::new(6.0, 0.0);
            let t2 = self.quad(y, &(a * self.quad(y, y))) * C64::new(2.0, 0.0);
            let t3 = self.quad(y, &self.quad(y, &(a * y))) * C64::new(4.0, 0.0);
            (c - t2 + t3) * C64::new(6.0, 0.0)
        }
    }

    impl ForceLaw for Transformed {
        const NAME: &'static str = "transformed";
        fn add_value(&self, _x: &State, _gamma: f64, _acc: &mut State) {
            unreachable!("only the derivatives at rest are used")
        }
        fn add_jacobian(&self, _x: &State, _gamma: f64, _j: &mut Mat4) {
            unreachable!("only the derivatives at rest are used")
        }
        /// Polarisation of the homogeneous forms.
        fn multilinear_at_rest(&self, d: &[&CVec4]) -> CVec4 {
            match d {
                [u, v] => {
                    (self.second_diag(&(*u + *v)) - self.second_diag(u) - self.second_diag(v))
                        / C64::new(2.0, 0.0)
                }
                [u, v, w] => {
                    let p = |y: CVec4| self.third_diag(&y);
                    (p(*u + *v + *w) - p(*u + *v) - p(*u + *w) - p(*v + *w)
                        + p(**u)
                        + p(**v)
                        + p(**w))
                        / C64::new(6.0, 0.0)
                }
                _ => CVec4::zeros(),
            }
        }
    }

    /// `l1` is invariant under a change of coordinates that keeps the linear part: the quadratic
    /// terms it creates (the resolvent terms of the formula, which vanish for the paper's odd
    /// model) must cancel against the new cubic ones.
    #[test]
    fn first_lyapunov_is_invariant_under_a_quadratic_change_of_coordinates() {
        for (h3r, p3r) in [(1.0, 0.0), (0.5, 0.2), (1.0, 1000.0)] {
            let p = WheelsetParams::paper_case(h3r, p3r);
            let h = crate::hopf::analyse(&p).unwrap();
            let field = VectorField::new(&p);
            let a0 = field.linear_matrix(h.gamma0);
            let base = first_lyapunov(&field, &a0, h.beta, &h.c, &h.cl);
            let mut q = [[[0.0; 4]; 4]; 4];
            for (n, v) in q.iter_mut().flatten().flatten().enumerate() {
                *v = 0.05 * ((n as f64 * 0.7).sin() + 0.3);
            }
            for i in 0..4 {
                for j in 0..4 {
                    for k in 0..j {
                        q[i][j][k] = q[i][k][j];
                    }
                }
            }
            let t = VectorField {
                laws: Transformed { field, a: a0, q },
            };
            assert!(
                t.second_at_rest(&h.c, &h.c).norm() > 1e-3,
                "B must not vanish"
            );
            let moved = first_lyapunov(&t, &a0, h.beta, &h.c, &h.cl);
            // the terms are of size |A||Q|²|q|³ ≈ 4e4·2.5e-3 against l1·2β ≈ 1e-3: cancellation
            // of round-off 1e-16·1e2 relative to 1e-3, i.e. about 1e-11; 1e-8 leaves margin
            assert!(
                (moved - base).abs() <= 1e-8 * base.abs(),
                "case ({h3r}, {p3r}): l1 = {base:e}, in other coordinates {moved:e}"
            );
        }
    }
}
