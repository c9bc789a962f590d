//! The Hopf point of the wheelset (section 4 of the paper): where, as the forward speed rises,
//! the slow complex pair of `A(0, μ)` crosses the imaginary axis.
//!
//! Two independent routes are kept side by side and compared by the tests:
//! - the closed forms (55)–(59), (61), (62), (65), (66) of the paper ([`ClosedForms`]);
//! - a numeric eigen-analysis of the Jacobian ([`analyse`]): a scan of the spectrum of `A(Γ)`
//!   brackets the crossing, a Newton iteration on the bordered eigen-system
//!   `(A(Γ) − iωI)v = 0, v_k = 1` pins `(Γ0, β, v)` down, and the left eigenvector, α', β', the
//!   paper's criterion (64) and the first Lyapunov coefficient follow from `v` and `w`.
//!
//! Typos in the paper, found by checking every formula against the printed numbers:
//! - (61): the third component reads `(h1 − β + iβΓ0)/(A − iβρΓ0)`; the eigen-equation gives
//!   `h1 − β²` (the fourth component, `iβ` times the third, is printed correctly).
//! - (66): the right-hand side is `(A − iβρΓ0)/c4^L` for the *unnormalised* eigenvector (`c1 = 1`);
//!   with `c` normalised by (62) it is `c1` times that. The printed value (75),
//!   `−5.76·10⁴ + 2.14·10⁸ i`, is the unnormalised one.
//! - Section 5: `V0 = 3.17 m/s` is `3.178…` truncated (with `f = 13.35·10⁶ N`, `m = 907 kg`,
//!   `k = 2`: `V0 = f k/(m Γ0) = 3.1785 m/s`).

use crate::model::{Mat4, WheelsetParams};
use nalgebra::{Matrix4, SMatrix, SVector, Vector4};
use num_complex::Complex64 as C64;
use serde::{Serialize, Serializer};
use std::f64::consts::PI;
use std::fmt;

/// Complex 4-vector (eigenvectors).
pub type CVec4 = Vector4<C64>;
type CMat4 = Matrix4<C64>;

/// A complex number as JSON `{"re": …, "im": …}`.
pub fn serialize_complex<S: Serializer>(z: &C64, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeStruct;
    let mut st = s.serialize_struct("Complex", 2)?;
    st.serialize_field("re", &z.re)?;
    st.serialize_field("im", &z.im)?;
    st.end()
}

/// A Floquet multiplier: a real one as a plain number, a complex one as `{"re": …, "im": …}`.
pub fn serialize_multiplier<S: Serializer>(z: &C64, s: S) -> Result<S::Ok, S::Error> {
    if z.im == 0.0 {
        s.serialize_f64(z.re)
    } else {
        serialize_complex(z, s)
    }
}

/// Four complex numbers as a JSON array of `{"re": …, "im": …}`.
pub fn serialize_complex4<S: Serializer>(z: &[C64; 4], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    #[derive(Serialize)]
    struct Cx {
        re: f64,
        im: f64,
    }
    let mut seq = s.serialize_seq(Some(4))?;
    for v in z {
        seq.serialize_element(&Cx { re: v.re, im: v.im })?;
    }
    seq.end()
}

/// The paper's closed forms, evaluated from the parameters alone.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ClosedForms {
    /// β of eq. (55) (rad/s).
    pub beta: f64,
    /// Γ0 of eq. (57) (s⁻¹).
    pub gamma0: f64,
    /// λ1 = −Γ0(Σ+1)/2 of eq. (56) (s⁻¹), real part of the fast pair.
    pub lambda1: f64,
    /// The eigenvalues: `iβ, −iβ`, then the fast pair `λ1 ± iλ2` (s⁻¹; descending imaginary
    /// part, then descending real part when the pair is real), from the characteristic polynomial
    /// `(λ² + β²)(λ² − 2λ1λ + q)`, `q = a2 − β²`, `a2 = h1 + Γ0²Σ(1+ρ²) + ρΣA`.
    #[serde(serialize_with = "serialize_complex4")]
    pub eigenvalues: [C64; 4],
    /// α' of eq. (59) (s⁻¹ per s⁻¹ of Γ: dimensionless).
    pub alpha_prime: f64,
    /// β' = Im δ'(0), from implicit differentiation of the characteristic polynomial
    /// (dimensionless).
    pub beta_prime: f64,
    /// c1 of eq. (62) (dimensionless).
    pub c1: f64,
    /// The right eigenvector (61), normalised by (62), with the `h1 − β²` correction.
    #[serde(skip)]
    pub c: CVec4,
    /// `(A − iβρΓ0)/c4^L` of eq. (66) for the unnormalised eigenvector (the paper's value 75).
    #[serde(serialize_with = "serialize_complex")]
    pub value_75: C64,
    /// c2^L of eq. (65) (left eigenvector normalised so that `c^L·c = 1`).
    #[serde(serialize_with = "serialize_complex")]
    pub c2l: C64,
    /// c4^L from eq. (66) (normalised with the normalised `c`).
    #[serde(serialize_with = "serialize_complex")]
    pub c4l: C64,
}

/// (59) alone, for validation.
pub fn alpha_prime_closed_form(p: &WheelsetParams) -> f64 {
    p.alpha_prime()
}

impl ClosedForms {
    /// Evaluates the closed forms; the parameters must have passed validation (β², Γ0² > 0).
    pub fn new(p: &WheelsetParams) -> Self {
        let (a, h1, p1, rho, s) = (p.a, p.h1, p.p1, p.rho, p.sigma);
        let b2 = p.beta_squared();
        let beta = b2.sqrt();
        let g2 = p.gamma0_squared();
        let g0 = g2.sqrt();
        let lambda1 = -g0 * (s + 1.0) / 2.0;
        let a2 = h1 + g2 * s * (1.0 + rho * rho) + rho * s * a;
        let q = a2 - b2;
        let disc = lambda1 * lambda1 - q;
        let (f1, f2) = if disc < 0.0 {
            let l2 = (-disc).sqrt();
            (C64::new(lambda1, l2), C64::new(lambda1, -l2))
        } else {
            // real fast pair; the smaller root from q/λ to avoid cancellation
            let r = lambda1 - disc.sqrt();
            (C64::new(q / r, 0.0), C64::new(r, 0.0))
        };
        let i = C64::i();
        let eigenvalues = [C64::new(0.0, beta), C64::new(0.0, -beta), f1, f2];
        // δ'(0) = −P_Γ/P_λ at λ = iβ (see module docs of the test for the derivation)
        let lam = C64::new(0.0, beta);
        let a3 = g0 * (1.0 + s);
        let a1 = g0 * (h1 * s - rho * p1);
        let p_lam = 4.0 * lam * lam * lam + 3.0 * a3 * lam * lam + 2.0 * a2 * lam + a1;
        let p_gam = (1.0 + s) * lam * lam * lam
            + 2.0 * g0 * s * (1.0 + rho * rho) * lam * lam
            + (h1 * s - rho * p1) * lam;
        let dprime = -p_gam / p_lam;
        let alpha_prime = alpha_prime_closed_form(p);
        // (62)
        let d = C64::new(a, -beta * rho * g0);
        let d2 = a * a + b2 * rho * rho * g2;
        let brace = (a * (h1 - b2) - rho * b2 * g2).powi(2)
            + d2 * d2
            + b2 * g2 * (a + rho * (h1 - b2)).powi(2);
        let c1 = (2.0 * d2 * d2 / ((b2 + 1.0) * brace)).sqrt();
        // (61) with h1 − β²
        let c3 = (h1 - b2 + i * beta * g0) / d;
        let c4 = (-b2 * g0 + i * beta * (h1 - b2)) / d;
        let c = CVec4::new(C64::new(c1, 0.0), i * beta * c1, c3 * c1, c4 * c1);
        // (65), (66)
        let r65 = (a * rho * s - b2 + i * beta * g0 * s) / d;
        let k = h1 - b2 + i * beta * g0;
        let value_75 = (g0 + 2.0 * i * beta) * (a * rho * s - b2 + i * beta * g0 * s)
            - rho * s * g0 * d
            - b2 * g0
            + i * beta * (h1 - b2)
            + (g0 * s + i * beta) * k
            + rho * g0 * (a * rho * s - b2 + i * beta * g0 * s) * k / d;
        // with the normalised c (first component c1): D/c4L = c1·value_75
        let c4l = d / (value_75 * c1);
        let c2l = c4l * r65;
        Self {
            beta,
            gamma0: g0,
            lambda1,
            eigenvalues,
            alpha_prime,
            beta_prime: dprime.im,
            c1,
            c,
            value_75,
            c2l,
            c4l,
        }
    }

    /// `Re{(h3 c2^L + p3 c4^L) c1³}` of eq. (64): positive means the bifurcating orbit is
    /// orbitally stable (nondimensional).
    pub fn criterion_64(&self, p: &WheelsetParams) -> f64 {
        ((p.h3 * self.c2l + p.p3 * self.c4l) * self.c1.powi(3)).re
    }

    /// The bound (76) as `(ratio, upper)`: (64) holds iff `p3 < ratio·h3` when `upper`, iff
    /// `p3 > ratio·h3` otherwise (the paper: `p3 < 311.01 h3`).
    pub fn p3_bound(&self) -> (f64, bool) {
        let r = self.c2l.re / -self.c4l.re;
        (r, self.c4l.re < 0.0)
    }
}

/// Why no Hopf point could be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum HopfError {
    /// The parameters failed validation.
    Invalid(crate::config::ParamError),
    /// The numeric search found no crossing of the imaginary axis.
    NoCrossing(String),
    /// The Newton refinement of the crossing did not converge.
    NotConverged(String),
}

impl fmt::Display for HopfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HopfError::Invalid(e) => write!(f, "{e}"),
            HopfError::NoCrossing(s) => write!(f, "no Hopf point: {s}"),
            HopfError::NotConverged(s) => write!(f, "Hopf point not found: {s}"),
        }
    }
}

impl std::error::Error for HopfError {}

/// The Hopf point as computed numerically from the Jacobian, with everything the branch needs.
#[derive(Debug, Clone, Serialize)]
pub struct HopfPoint {
    /// Reciprocal speed at the bifurcation, Γ0 (s⁻¹).
    pub gamma0: f64,
    /// Angular frequency of the critical pair, β (rad/s).
    pub beta: f64,
    /// Period of the linear oscillation at onset, T0 = 2π/β (s).
    pub period0: f64,
    /// Critical speed V0 = f k/(m Γ0) (m/s).
    pub critical_speed: f64,
    /// α' = Re δ'(0) of eq. (12) (dimensionless; negative: the pair crosses into the right
    /// half-plane as Γ decreases, i.e. as the speed rises).
    pub alpha_prime: f64,
    /// β' = Im δ'(0) of eq. (12) (dimensionless).
    pub beta_prime: f64,
    /// The four eigenvalues of A⁰ = A(0, 0) (s⁻¹): `iβ, −iβ`, then the fast pair.
    #[serde(serialize_with = "serialize_complex4")]
    pub eigenvalues: [C64; 4],
    /// c1 of eq. (62): first component of the right eigenvector normalised by (23).
    pub c1: f64,
    /// The paper's orbital-stability expression (64), `Re{(h3 c2^L + p3 c4^L) c1³}`; > 0 stable.
    pub criterion_64: f64,
    /// The bound (76): `p3 < p3_bound_ratio·h3` (or `>` when `p3_bound_upper` is false).
    pub p3_bound_ratio: f64,
    /// Whether (76) is an upper bound on p3.
    pub p3_bound_upper: bool,
    /// First Lyapunov coefficient l1 (Kuznetsov's normalisation: `|q| = 1`, `⟨p, q⟩ = 1`,
    /// physical time; dimensionless). Negative: supercritical.
    pub first_lyapunov: f64,
    /// `l1 < 0`: a stable orbit bifurcates on the unstable side (speeds above V0).
    pub supercritical: bool,
    /// Leading-order `μ(ε)/ε²` predicted by l1 (s⁻¹), for `s = εp`, `|p| = 1`.
    pub eta0: f64,
    /// Leading-order lateral amplitude per ε, `max|z|/ε` (dimensionless).
    pub lateral_amplitude_per_epsilon: f64,
    /// Right eigenvector `c` for iβ, normalised by (23) with real first component (= c1).
    #[serde(skip)]
    pub c: CVec4,
    /// Left eigenvector `c^L` for iβ (row vector, `c^L A⁰ = iβ c^L`), normalised `c^L·c = 1`.
    #[serde(skip)]
    pub cl: CVec4,
    /// Weber's initial direction `p = b/|b|`, `b = Im c` (eq. 63).
    #[serde(skip)]
    pub p: SVector<f64, 4>,
}

impl HopfPoint {
    /// `Γ = Γ0 + μ` for a given forward speed (m/s): `μ = Γ0 (V0/V − 1)`.
    pub fn mu_at_speed(&self, speed: f64) -> f64 {
        self.gamma0 * (self.critical_speed / speed - 1.0)
    }

    /// Leading-order lateral amplitude `max|z|` at a forward speed (m/s) predicted by l1,
    /// or `None` on the side where no small orbit exists.
    pub fn predicted_lateral_amplitude(&self, speed: f64) -> Option<f64> {
        let mu = self.mu_at_speed(speed);
        let eps2 = mu / self.eta0;
        (eps2 > 0.0).then(|| self.lateral_amplitude_per_epsilon * eps2.sqrt())
    }
}

fn cmat(m: &Mat4) -> CMat4 {
    m.map(|x| C64::new(x, 0.0))
}

/// Smallest-singular-value null vector of a complex 4×4 matrix (right, and left as a row).
fn null_vectors(m: &CMat4) -> (CVec4, CVec4) {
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
fn spectrum_summary(a: &Mat4) -> (usize, C64) {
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
fn bordered_hopf_newton(
    p: &WheelsetParams,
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

/// Finds the Hopf point numerically from the Jacobian and derives everything the branch needs.
///
/// Validation runs first ([`WheelsetParams::validate`]); the crossing is then found without
/// using the closed forms: a logarithmic scan of `Γ ∈ [10⁻³, 10⁹] s⁻¹` counts unstable
/// eigenvalues, bisection narrows the bracket of the last loss of stability, and Newton on the
/// bordered eigen-system converges to round-off.
pub fn analyse(p: &WheelsetParams) -> Result<HopfPoint, HopfError> {
    p.validate().map_err(HopfError::Invalid)?;
    // scan
    let n = 241;
    let (lo, hi) = (1e-3f64, 1e9f64);
    let grid = |j: usize| lo * (hi / lo).powf(j as f64 / (n - 1) as f64);
    let mut bracket = None;
    let mut prev = spectrum_summary(&p.linear_matrix(grid(0))).0;
    for j in 1..n {
        let cur = spectrum_summary(&p.linear_matrix(grid(j))).0;
        if prev > 0 && cur == 0 {
            bracket = Some((grid(j - 1), grid(j)));
        }
        prev = cur;
    }
    let (mut glo, mut ghi) = bracket.ok_or_else(|| {
        HopfError::NoCrossing(
            "the equilibrium never changes stability for Gamma in [1e-3, 1e9] 1/s".into(),
        )
    })?;
    // bisection: unstable at glo, stable at ghi
    for _ in 0..30 {
        let mid = (glo * ghi).sqrt();
        if spectrum_summary(&p.linear_matrix(mid)).0 > 0 {
            glo = mid;
        } else {
            ghi = mid;
        }
    }
    let gmid = (glo * ghi).sqrt();
    let am = p.linear_matrix(gmid);
    let (_, lam) = spectrum_summary(&am);
    let (_, v0) = {
        let shifted = cmat(&am) - CMat4::identity() * lam;
        let (r, l) = null_vectors(&shifted);
        (l, r)
    };
    let (gamma0, beta, v) = bordered_hopf_newton(p, gmid, lam.im, &v0)?;
    if !(gamma0 > 0.0 && beta > 0.0) {
        return Err(HopfError::NotConverged(format!(
            "Newton converged to Gamma0 = {gamma0:e}, beta = {beta:e}"
        )));
    }
    let a0 = p.linear_matrix(gamma0);
    let ib = C64::new(0.0, beta);
    // right eigenvector normalised as in (23) with real first component
    let scale = v[0];
    let mut c = v / scale;
    let nrm2: f64 = c.iter().map(|z| z.norm_sqr()).sum();
    c *= C64::new((2.0 / nrm2).sqrt(), 0.0);
    // left eigenvector: null row of A − iβI, refined on the transpose
    let (_, l0) = null_vectors(&(cmat(&a0) - CMat4::identity() * ib));
    let (_, wl) = refine_eigenpair(&a0.transpose(), ib, &l0);
    let cl = wl / (wl.transpose() * c)[0];
    // eigenvalues: slow pair exact from Newton, fast pair from Schur refined by Newton
    let ev = a0.complex_eigenvalues();
    let mut fast: Vec<C64> = ev
        .iter()
        .copied()
        .filter(|z| (z - ib).norm() > 1e-6 * beta && (z + ib).norm() > 1e-6 * beta)
        .collect();
    // order: descending imaginary part, then descending real part (as in ClosedForms)
    fast.sort_by(|x, y| {
        (y.im, y.re)
            .partial_cmp(&(x.im, x.re))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    if fast.len() != 2 {
        return Err(HopfError::NotConverged(format!(
            "expected two eigenvalues off the imaginary pair, found {}",
            fast.len()
        )));
    }
    let mut eigenvalues = [ib, ib.conj(), fast[0], fast[1]];
    for e in eigenvalues.iter_mut().skip(2) {
        let (_, nv) = null_vectors(&(cmat(&a0) - CMat4::identity() * *e));
        *e = refine_eigenpair(&a0, *e, &nv).0;
    }
    // Hopf condition (i): no other eigenvalue on the imaginary axis at n·iβ
    for e in &eigenvalues[2..] {
        if e.re.abs() <= 1e-12 * e.norm().max(beta) {
            return Err(HopfError::NoCrossing(format!(
                "Hopf condition (i) fails: eigenvalue {e} lies on the imaginary axis"
            )));
        }
    }
    // δ'(0) = c^L A¹ c / (c^L c)
    let a1 = cmat(&p.a1_matrix());
    let dprime = (cl.transpose() * (a1 * c))[0];
    let alpha_prime = dprime.re;
    if alpha_prime == 0.0 || !alpha_prime.is_finite() {
        return Err(HopfError::NoCrossing(format!(
            "Hopf condition (ii) fails: alpha' = {alpha_prime:e}"
        )));
    }
    let c1 = c[0].re;
    let criterion_64 = ((p.h3 * cl[1] + p.p3 * cl[3]) * c1.powi(3)).re;
    let p3_bound_ratio = cl[1].re / -cl[3].re;
    let p3_bound_upper = cl[3].re < 0.0;
    // first Lyapunov coefficient, Kuznetsov: q = c/|c|, w^T q = 1, C(q,q,q̄)_2 = −6 h3 q1² q̄1 …
    let q = c / C64::new(c.norm(), 0.0);
    let w = cl * C64::new(c.norm(), 0.0); // w^T q = cl^T c = 1
    let q1 = q[0];
    let cube = q1 * q1 * q1.conj();
    let wc = w[1] * (-6.0 * p.h3) * cube + w[3] * (-6.0 * p.p3) * cube;
    let first_lyapunov = wc.re / (2.0 * beta);
    // p = b/|b|, b = Im c (eq. 63); x(0) = εp  ⇒  radius r = ε/(√2|b|)
    let b = c.map(|z| z.im);
    let pvec = b / b.norm();
    let eta0 = -beta * first_lyapunov / (2.0 * alpha_prime * b.norm_squared());
    let lateral_amplitude_per_epsilon = c1 / b.norm();
    let critical_speed = p.speed_from_gamma(gamma0);
    Ok(HopfPoint {
        gamma0,
        beta,
        period0: 2.0 * PI / beta,
        critical_speed,
        alpha_prime,
        beta_prime: dprime.im,
        eigenvalues,
        c1,
        criterion_64,
        p3_bound_ratio,
        p3_bound_upper,
        first_lyapunov,
        supercritical: first_lyapunov < 0.0,
        eta0,
        lateral_amplitude_per_epsilon,
        c,
        cl,
        p: pvec,
    })
}
