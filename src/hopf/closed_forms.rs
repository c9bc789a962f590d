//! The paper's closed forms (55)–(66) for its model (linear creep, cubic rail and wheel
//! profiles): kept beside the numeric analysis as its check, and for the quantities the paper
//! defines only for that model (criterion (64), the bound (76)).

use super::{serialize_complex, serialize_complex4, CVec4};
use crate::model::WheelsetParams;
use num_complex::Complex64 as C64;
use serde::Serialize;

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

/// (59) alone ([`WheelsetParams::alpha_prime`]), for validation.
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
