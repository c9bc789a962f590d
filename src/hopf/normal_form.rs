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

/// The normal-form coefficients up to fifth order at a Hopf point: `c1 = G21/2`, `c2 = G32/12`
/// of `ẇ = iβw + c1 w|w|² + c2 w|w|⁴ + O(|w|⁶)` (physical time, `x = 2 Re(w q) + …`, `|q| = 1`),
/// and the Lyapunov coefficients `l1 = Re c1/β`, `l2 = Re c2/β` (dimensionless in the
/// normalisation `|q| = 1`, like [`first_lyapunov`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondLyapunov {
    /// `c1 = G21/2` (s⁻¹).
    pub c1: C64,
    /// `c2 = G32/12` (s⁻¹).
    pub c2: C64,
    /// First Lyapunov coefficient `Re c1/β`.
    pub l1: f64,
    /// Second Lyapunov coefficient `Re c2/β`; its sign decides the Bautin point's type
    /// (negative: a stable and an unstable cycle meet in a fold of cycles on the side l1 > 0).
    pub l2: f64,
}

/// The multilinear derivatives at rest and the resolvents of `A` a Bautin computation needs.
struct Derivatives<'a, L: ForceLaw> {
    field: &'a VectorField<L>,
    a: Matrix4<C64>,
    beta: f64,
}

impl<L: ForceLaw> Derivatives<'_, L> {
    fn d(&self, dirs: &[&CVec4]) -> CVec4 {
        self.field.laws.multilinear_at_rest(dirs)
    }
    /// `(z I − A)⁻¹ r` for `z = i k β` (zero for a zero right-hand side: the odd model).
    fn resolvent(&self, k: f64, r: &CVec4) -> CVec4 {
        if *r == CVec4::zeros() {
            return CVec4::zeros();
        }
        let m = Matrix4::<C64>::identity() * C64::new(0.0, k * self.beta) - self.a;
        m.lu().solve(r).unwrap_or_else(CVec4::zeros)
    }
    /// `h` with `(iβI − A) h = r`, `wᵀh = 0` (`r` in the range: `wᵀr = 0`), bordered by `q`, `w`.
    fn bordered(&self, q: &CVec4, w: &CVec4, r: &CVec4) -> CVec4 {
        let mut m = nalgebra::SMatrix::<C64, 5, 5>::zeros();
        let shifted = Matrix4::<C64>::identity() * C64::new(0.0, self.beta) - self.a;
        m.fixed_view_mut::<4, 4>(0, 0).copy_from(&shifted);
        for i in 0..4 {
            m[(i, 4)] = q[i];
            m[(4, i)] = w[i];
        }
        let mut rhs = nalgebra::SVector::<C64, 5>::zeros();
        rhs.fixed_rows_mut::<4>(0).copy_from(r);
        let h = m.lu().solve(&rhs).unwrap_or_else(nalgebra::SVector::zeros);
        h.fixed_rows::<4>(0).into()
    }
}

/// The second Lyapunov coefficient at a Hopf point with frequency `β` (rad/s), `A⁰` the
/// Jacobian there, `c`/`cl` the right/left eigenvectors for `iβ` with `cl·c = 1` (as for
/// [`first_lyapunov`]), by Kuznetsov's formula for the generalised Hopf (Bautin) point
/// (*Elements of Applied Bifurcation Theory*, 3rd ed., §8.3; Kuznetsov 1999, "Numerical
/// normalization techniques for all codim 2 bifurcations of equilibria in ODEs", as in MatCont):
///
/// ```text
/// h20 = (2iβ − A)⁻¹B(q,q),  h11 = −A⁻¹B(q,q̄),  G21 = ⟨p, C(q,q,q̄) + B(q̄,h20) + 2B(q,h11)⟩
/// h30 = (3iβ − A)⁻¹[C(q,q,q) + 3B(q,h20)]
/// (iβ − A)h21 = C(q,q,q̄) + B(q̄,h20) + 2B(q,h11) − G21 q,  ⟨p, h21⟩ = 0
/// h31 = (2iβ − A)⁻¹[D(q,q,q,q̄) + 3C(q,q,h11) + 3C(q,q̄,h20) + 3B(h20,h11) + B(q̄,h30) + 3B(q,h21) − 3G21 h20]
/// h22 = −A⁻¹[D(q,q,q̄,q̄) + 4C(q,q̄,h11) + C(q̄,q̄,h20) + C(q,q,h̄20) + 2B(h11,h11) + 2B(q,h̄21)
///            + 2B(q̄,h21) + B(h̄20,h20) − 4 Re(G21) h11]
/// G32 = ⟨p, E(q,q,q,q̄,q̄) + D(q,q,q,h̄20) + 3D(q,q̄,q̄,h20) + 6D(q,q,q̄,h11) + C(q̄,q̄,h30)
///          + 3C(q,q,h̄21) + 6C(q,q̄,h21) + 3C(q,h20,h̄20) + 6C(q,h11,h11) + 6C(q̄,h20,h11)
///          + 2B(q̄,h31) + 3B(q,h22) + B(h̄20,h30) + 3B(h̄21,h20) + 6B(h11,h21)⟩
/// l2 = Re G32/(12β)
/// ```
///
/// `B, C, D, E` are the model's 2nd to 5th multilinear derivatives at rest
/// ([`ForceLaw::multilinear_at_rest`]); the `G21` terms in h31 and h22 come from the invariance
/// equation of the centre manifold (they vanish where `B = 0`, as for the paper's odd model, and
/// at a Bautin point where `Re G21 = 0`).
pub fn second_lyapunov<L: ForceLaw>(
    field: &VectorField<L>,
    a0: &Mat4,
    beta: f64,
    c: &CVec4,
    cl: &CVec4,
) -> SecondLyapunov {
    let q = c / C64::new(c.norm(), 0.0);
    let w = cl * C64::new(c.norm(), 0.0);
    let qb = q.map(|z| z.conj());
    let dv = Derivatives {
        field,
        a: a0.map(|x| C64::new(x, 0.0)),
        beta,
    };
    let dot = |v: &CVec4| (w.transpose() * v)[0];
    let r = |x: f64| C64::new(x, 0.0);
    let h20 = dv.resolvent(2.0, &dv.d(&[&q, &q]));
    let h11 = dv.resolvent(0.0, &dv.d(&[&q, &qb]));
    let (h20b, q3) = (h20.map(|z| z.conj()), dv.d(&[&q, &q, &qb]));
    let r21 = q3 + dv.d(&[&qb, &h20]) + dv.d(&[&q, &h11]) * r(2.0);
    let g21 = dot(&r21);
    let h30 = dv.resolvent(3.0, &(dv.d(&[&q, &q, &q]) + dv.d(&[&q, &h20]) * r(3.0)));
    let h21 = dv.bordered(&q, &w, &(r21 - q * g21));
    let h21b = h21.map(|z| z.conj());
    let r31 = dv.d(&[&q, &q, &q, &qb])
        + (dv.d(&[&q, &q, &h11]) + dv.d(&[&q, &qb, &h20]) + dv.d(&[&h20, &h11])) * r(3.0)
        + dv.d(&[&qb, &h30])
        + dv.d(&[&q, &h21]) * r(3.0)
        - h20 * (g21 * 3.0);
    let h31 = dv.resolvent(2.0, &r31);
    let r22 = dv.d(&[&q, &q, &qb, &qb])
        + dv.d(&[&q, &qb, &h11]) * r(4.0)
        + dv.d(&[&qb, &qb, &h20])
        + dv.d(&[&q, &q, &h20b])
        + (dv.d(&[&h11, &h11]) + dv.d(&[&q, &h21b]) + dv.d(&[&qb, &h21])) * r(2.0)
        + dv.d(&[&h20b, &h20])
        - h11 * r(4.0 * g21.re);
    let h22 = dv.resolvent(0.0, &r22);
    let terms = [
        (1.0, dv.d(&[&q, &q, &q, &qb, &qb])),
        (1.0, dv.d(&[&q, &q, &q, &h20b])),
        (3.0, dv.d(&[&q, &qb, &qb, &h20])),
        (6.0, dv.d(&[&q, &q, &qb, &h11])),
        (1.0, dv.d(&[&qb, &qb, &h30])),
        (3.0, dv.d(&[&q, &q, &h21b])),
        (6.0, dv.d(&[&q, &qb, &h21])),
        (3.0, dv.d(&[&q, &h20, &h20b])),
        (6.0, dv.d(&[&q, &h11, &h11])),
        (6.0, dv.d(&[&qb, &h20, &h11])),
        (2.0, dv.d(&[&qb, &h31])),
        (3.0, dv.d(&[&q, &h22])),
        (1.0, dv.d(&[&h20b, &h30])),
        (3.0, dv.d(&[&h21b, &h20])),
        (6.0, dv.d(&[&h11, &h21])),
    ];
    let g32 = terms
        .iter()
        .fold(C64::new(0.0, 0.0), |acc, (k, v)| acc + dot(v) * *k);
    let (c1, c2) = (g21 / 2.0, g32 / 12.0);
    SecondLyapunov {
        c1,
        c2,
        l1: c1.re / beta,
        l2: c2.re / beta,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::force::{CVec4, ForceLaw};
    use crate::model::{State, WheelsetParams};

    /// A symmetric bilinear map (`Q[i][j][k] = Q[i][k][j]`) with entries of size `scale`,
    /// fixed (not random) so that the tests repeat exactly.
    fn symmetric_q(scale: f64) -> [[[f64; 4]; 4]; 4] {
        let mut q = [[[0.0; 4]; 4]; 4];
        for (n, v) in q.iter_mut().flatten().flatten().enumerate() {
            *v = scale * ((n as f64 * 0.7).sin() + 0.3);
        }
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..j {
                    q[i][j][k] = q[i][k][j];
                }
            }
        }
        q
    }

    /// `Q(u, v)_i = Σ_jk Q[i][j][k] u_j v_k`.
    fn bilinear(q: &[[[f64; 4]; 4]; 4], u: &CVec4, v: &CVec4) -> CVec4 {
        let mut r = CVec4::zeros();
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..4 {
                    r[i] += u[j] * v[k] * q[i][j][k];
                }
            }
        }
        r
    }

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
            bilinear(&self.q, u, v)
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
            let q = symmetric_q(0.05);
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

    /// The wheelset in the coordinates `x = y + Q(y, y)`, with its multilinear derivatives at
    /// rest of every order computed numerically: `g(y) = (I + 2Q(y,·))⁻¹ f(y + Q(y,y))` with
    /// `f(x) = A x + C(x,x,x)/6` (the paper's cubic model, exactly), its nonlinear part
    /// `r(y) = g(y) − A y = (I + 2Q(y,·))⁻¹[A Q(y,y) − 2Q(y, Ay) + C(x,x,x)/6]` (no large
    /// linear term to cancel), `Dᵏg(0)[v,…,v] = k!·[tᵏ] r(t v)` from the Taylor coefficients
    /// on a circle (N = 32 points of radius a fifth of the radius of convergence, so the
    /// aliasing error is 0.2³² ≈ 1e-22) and the mixed derivatives by polarisation.
    struct Warped {
        field: VectorField,
        a: Mat4,
        q: [[[f64; 4]; 4]; 4],
        /// `max_i Σ_jk |Q_ijk|`: `|Q(y,y)| ≤ qn |y|²` (componentwise bound).
        qn: f64,
    }

    impl Warped {
        fn quad(&self, u: &CVec4, v: &CVec4) -> CVec4 {
            bilinear(&self.q, u, v)
        }
        fn nonlinear(&self, y: &CVec4) -> CVec4 {
            let ac = self.a.map(|x| C64::new(x, 0.0));
            let qyy = self.quad(y, y);
            let x = y + qyy;
            let rhs = ac * qyy - self.quad(y, &(ac * y)) * C64::new(2.0, 0.0)
                + self.field.third_at_rest(&x, &x, &x) / C64::new(6.0, 0.0);
            let mut m = Matrix4::<C64>::identity();
            for j in 0..4 {
                let mut e = CVec4::zeros();
                e[j] = C64::new(1.0, 0.0);
                let col = self.quad(y, &e) * C64::new(2.0, 0.0);
                for i in 0..4 {
                    m[(i, j)] += col[i];
                }
            }
            m.lu()
                .solve(&rhs)
                .expect("I + 2Q(y,.) is invertible inside the circle")
        }
        /// `Dᵏg(0)[v, …, v]`.
        fn diagonal(&self, k: usize, v: &CVec4) -> CVec4 {
            let n = 32;
            let rho = 0.1 / (self.qn * v.norm());
            let mut acc = CVec4::zeros();
            for j in 0..n {
                let w = C64::from_polar(1.0, 2.0 * std::f64::consts::PI * j as f64 / n as f64);
                acc += self.nonlinear(&(v * (w * rho))) * w.powi(-(k as i32));
            }
            let fact: f64 = (1..=k).map(|i| i as f64).product();
            acc * C64::new(fact / (n as f64 * rho.powi(k as i32)), 0.0)
        }
    }

    impl ForceLaw for Warped {
        const NAME: &'static str = "warped";
        fn add_value(&self, _x: &State, _gamma: f64, _acc: &mut State) {
            unreachable!("only the derivatives at rest are used")
        }
        fn add_jacobian(&self, _x: &State, _gamma: f64, _j: &mut Mat4) {
            unreachable!("only the derivatives at rest are used")
        }
        /// `F(u₁…u_k) = (2ᵏ k!)⁻¹ Σ_{s ∈ {±1}ᵏ} s₁⋯s_k P(Σ s_i u_i)`.
        fn multilinear_at_rest(&self, d: &[&CVec4]) -> CVec4 {
            let k = d.len();
            let mut acc = CVec4::zeros();
            for signs in 0..(1usize << k) {
                let mut v = CVec4::zeros();
                let mut sign = 1.0;
                for (i, u) in d.iter().enumerate() {
                    if signs >> i & 1 == 1 {
                        v -= **u;
                        sign = -sign;
                    } else {
                        v += **u;
                    }
                }
                if v.norm() > 0.0 {
                    acc += self.diagonal(k, &v) * C64::new(sign, 0.0);
                }
            }
            let fact: f64 = (1..=k).map(|i| i as f64).product();
            acc / C64::new(fact * (1u64 << k) as f64, 0.0)
        }
    }

    /// `l2` at a Bautin point is invariant under a change of coordinates that keeps the linear
    /// part: in `x = y + Q(y, y)` every term of Kuznetsov's formula is present (`B, D, E ≠ 0`,
    /// `h20, h11 ≠ 0`), and they must add up to the `l2` of the paper's odd model, where only
    /// the three `C` terms are. The Bautin point of `(h3, p3)` is `p3 = ratio·h3` (bound 76).
    #[test]
    fn second_lyapunov_is_invariant_under_a_quadratic_change_of_coordinates() {
        for (h3r, scale) in [(1.0, 1e-3), (5.0, 3e-3)] {
            let mut p = WheelsetParams::paper_case(h3r, 0.0);
            p.p3 = crate::hopf::analyse(&p).unwrap().p3_bound_ratio * p.h3;
            let h = crate::hopf::analyse(&p).unwrap();
            let field = VectorField::new(&p);
            let a0 = field.linear_matrix(h.gamma0);
            let base = second_lyapunov(&field, &a0, h.beta, &h.c, &h.cl);
            let q = symmetric_q(scale);
            let qn = q
                .iter()
                .map(|m| m.iter().flatten().map(|x| x.abs()).sum::<f64>())
                .fold(0.0, f64::max);
            let t = VectorField {
                laws: Warped {
                    field,
                    a: a0,
                    q,
                    qn,
                },
            };
            assert!(
                t.second_at_rest(&h.c, &h.c).norm() > 1.0,
                "B must not vanish"
            );
            let moved = second_lyapunov(&t, &a0, h.beta, &h.c, &h.cl);
            // Re c2 is 1e-10 of |c2| here (Im c2 ≈ −0.52 s⁻¹, Re c2 ≈ −4e-11 s⁻¹): the real
            // parts cancel to that level, so the invariance holds to round-off of |c2|
            // (measured 6e-16·|c2|; a wrong coefficient of one term moves l2 by 1e-2); 1e-13
            // leaves margin
            assert!(
                (moved.c2.re - base.c2.re).abs() <= 1e-13 * base.c2.norm() && base.l2 != 0.0,
                "case h3 = {h3r} h1: l2 = {:e}, in other coordinates {:e}",
                base.l2,
                moved.l2
            );
        }
    }
}
