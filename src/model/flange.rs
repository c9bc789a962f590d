//! The flange contact force of issue 11, added to the lateral equation of (49):
//!
//! ```text
//! z̈ + Γ ż − A θ + ρ Γ θ̇ + h(z) + φ(z) = 0            (the yaw equation is unchanged)
//! φ(z) = K · sign(z) · g(|z| − d),   K = flange_stiffness / mass   [s⁻²],
//! d = flange_clearance / semi_gauge,  w = flange_smoothing / semi_gauge   [nondimensional],
//! g(u) = 0 (u ≤ 0);   u³/w² − u⁴/(2 w³) (0 < u < w);   u − w/2 (u ≥ w)
//! ```
//!
//! `g` is C² (value, first and second derivative continuous at `u = 0` and `u = w`; the third
//! derivative jumps from 0 to `6/w²` at `u = 0` and from `−6/w²` to 0 at `u = w`) and exactly
//! zero inside the clearance, so every derivative of φ vanishes at `z = 0`: the Hopf point,
//! α', criterion (64) and the first Lyapunov coefficient do not change with the flange.
//!
//! Units: `z` is `y/b` (nondimensional), φ is in s⁻² (an acceleration divided by `b`, like
//! `h(z)`), its `k`-th z-derivative in s⁻².

use super::force::{ForceLaw, FromParams};
use crate::model::{Mat4, State, WheelsetParams};

/// The flange force law φ(z) in the model's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flange {
    /// `K = flange_stiffness / mass` (s⁻²); 0 means no flange (the paper's model).
    pub k: f64,
    /// Clearance `d = flange_clearance / semi_gauge` (nondimensional).
    pub d: f64,
    /// Smoothing width `w = flange_smoothing / semi_gauge` (nondimensional).
    pub w: f64,
}

impl FromParams for Flange {
    /// `K = flange_stiffness/mass`, `d = flange_clearance/semi_gauge`,
    /// `w = flange_smoothing/semi_gauge` (the rules on them are the parameter table's:
    /// stiffness ≥ 0, clearance > 0, 0 < smoothing < clearance).
    fn from_params(p: &WheelsetParams) -> Self {
        Flange {
            k: p.flange_stiffness / p.mass,
            d: p.flange_clearance / p.semi_gauge,
            w: p.flange_smoothing / p.semi_gauge,
        }
    }
}

impl ForceLaw for Flange {
    const NAME: &'static str = "flange";
    /// `−φ(z)` in the lateral row; nothing at all without contact (bit-identical results).
    #[inline]
    fn add_value(&self, x: &State, _gamma: f64, acc: &mut State) {
        if self.in_contact(x[0]) {
            acc[1] -= self.phi(x[0])[0];
        }
    }
    #[inline]
    fn add_jacobian(&self, x: &State, _gamma: f64, j: &mut Mat4) {
        if self.in_contact(x[0]) {
            j[(1, 0)] -= self.phi(x[0])[1];
        }
    }
    // every derivative of φ vanishes at z = 0 (d > 0): nothing at rest, no Γ dependence
}

impl Flange {
    /// No flange.
    pub const NONE: Flange = Flange {
        k: 0.0,
        d: 1.0,
        w: 0.1,
    };

    /// Whether the force is identically zero.
    #[inline]
    pub fn is_none(&self) -> bool {
        self.k == 0.0
    }

    /// `g(u)` and its first three derivatives (one-sided from below at the kinks `u = 0`,
    /// `u = w` for the third).
    #[inline]
    pub fn g(&self, u: f64) -> [f64; 4] {
        let w = self.w;
        if u <= 0.0 {
            [0.0; 4]
        } else if u < w {
            let (w2, w3) = (w * w, w * w * w);
            [
                u * u * u / w2 - u * u * u * u / (2.0 * w3),
                3.0 * u * u / w2 - 2.0 * u * u * u / w3,
                6.0 * u / w2 - 6.0 * u * u / w3,
                6.0 / w2 - 12.0 * u / w3,
            ]
        } else {
            [u - 0.5 * w, 1.0, 0.0, 0.0]
        }
    }

    /// `φ(z)` and its first three z-derivatives (s⁻²): `φ = K sign(z) g(|z| − d)`,
    /// `φ' = K g'(|z| − d)`, `φ'' = K sign(z) g''(|z| − d)`, `φ''' = K g'''(|z| − d)`.
    /// All zero for `|z| ≤ d`.
    #[inline]
    pub fn phi(&self, z: f64) -> [f64; 4] {
        if self.k == 0.0 {
            return [0.0; 4];
        }
        let s = if z < 0.0 { -1.0 } else { 1.0 };
        let g = self.g(z.abs() - self.d);
        [
            self.k * s * g[0],
            self.k * g[1],
            self.k * s * g[2],
            self.k * g[3],
        ]
    }

    /// Penetration `max(|z| − d, 0)` beyond the clearance (nondimensional).
    #[inline]
    pub fn penetration(&self, z: f64) -> f64 {
        if self.k == 0.0 {
            0.0
        } else {
            (z.abs() - self.d).max(0.0)
        }
    }

    /// Whether `z` lies in the smoothing band or beyond (the force is non-zero).
    #[inline]
    pub fn in_contact(&self, z: f64) -> bool {
        self.k != 0.0 && z.abs() > self.d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flanged(p3: f64) -> WheelsetParams {
        WheelsetParams {
            p3,
            flange_stiffness: 1.46e7,
            ..WheelsetParams::paper()
        }
    }

    fn worn() -> Flange {
        Flange::from_params(&flanged(2.0e6))
    }

    #[test]
    fn model_units_from_si() {
        let f = worn();
        // K = 1.46e7/907 s^-2, sqrt(K) = 126.9 rad/s; d = 9.1/711.2, w = 0.5/711.2
        assert!((f.k - 1.46e7 / 907.0).abs() < 1e-12 * f.k);
        assert!((f.k - 16097.023).abs() < 1e-3);
        assert!((f.k.sqrt() - 126.87).abs() < 0.01);
        assert!((f.d - 0.0091 / 0.7112).abs() < 1e-18);
        assert!((f.w - 0.0005 / 0.7112).abs() < 1e-18);
    }

    #[test]
    fn g_is_c2_at_both_ends_of_the_band_and_zero_inside_the_clearance() {
        let f = worn();
        let w = f.w;
        // inside (u <= 0) every derivative is exactly zero
        for u in [-1.0, -w, -1e-300, 0.0] {
            assert_eq!(f.g(u), [0.0; 4]);
        }
        // exact values at the ends of the band from the polynomial (limits from inside)
        let inside = |u: f64| {
            let (w2, w3) = (w * w, w * w * w);
            [
                u * u * u / w2 - u * u * u * u / (2.0 * w3),
                3.0 * u * u / w2 - 2.0 * u * u * u / w3,
                6.0 * u / w2 - 6.0 * u * u / w3,
                6.0 / w2 - 12.0 * u / w3,
            ]
        };
        let at_w = inside(w);
        // value, slope and curvature match the straight line u - w/2 at u = w (to round-off)
        assert!((at_w[0] - 0.5 * w).abs() <= 4.0 * f64::EPSILON * w);
        assert!((at_w[1] - 1.0).abs() <= 8.0 * f64::EPSILON);
        assert!(at_w[2].abs() <= 16.0 * f64::EPSILON / w);
        // the third derivative jumps (g is C2, not C3): 6/w^2 at 0+, -6/w^2 at w-
        assert!((inside(0.0)[3] - 6.0 / (w * w)).abs() < 1e-9 / (w * w));
        assert!((at_w[3] + 6.0 / (w * w)).abs() < 1e-9 / (w * w));
        // one-sided limits approach the same values from both sides of each end
        for (u0, tol) in [(0.0, 1e-6), (w, 1e-6)] {
            let e = 1e-9 * w;
            let (lo, hi) = (f.g(u0 - e), f.g(u0 + e));
            for k in 0..3 {
                // |jump| <= |g^{k+1}| e: e = 1e-9 w and g''' ~ 6/w^2
                let scale = w.powi(1 - k as i32);
                assert!(
                    (lo[k] - hi[k]).abs() <= tol * scale,
                    "g^({k}) jumps at u = {u0}: {} vs {}",
                    lo[k],
                    hi[k]
                );
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let f = worn();
        let (d, w) = (f.d, f.w);
        // points inside the band, beyond it, both signs; away from the kinks by more than h
        for z in [
            d + 0.1 * w,
            d + 0.5 * w,
            d + 0.93 * w,
            d + 2.0 * w,
            d + 40.0 * w,
            -(d + 0.3 * w),
            -(d + 3.0 * w),
        ] {
            let h = 1e-4 * w;
            let p = f.phi(z);
            let (pp, pm) = (f.phi(z + h), f.phi(z - h));
            for k in 0..3 {
                let fd = (pp[k] - pm[k]) / (2.0 * h);
                // central difference error h^2/6 |phi^(k+3)|: phi'''' = K 12/w^3 in the band,
                // so h^2 2K/w^3 = 2e-8 K/w relative to the scale K w^(-k); round-off
                // 1e-16 |phi^(k)|/h
                let scale = f.k * w.powi(-(k as i32));
                assert!(
                    (fd - p[k + 1]).abs() <= 1e-6 * scale,
                    "z = {z}: d phi^({k})/dz = {fd} vs {}",
                    p[k + 1]
                );
            }
        }
        // odd force, even stiffness
        let z = d + 0.37 * w;
        let (a, b) = (f.phi(z), f.phi(-z));
        assert_eq!(a[0], -b[0]);
        assert_eq!(a[1], b[1]);
        assert_eq!(a[2], -b[2]);
        assert_eq!(a[3], b[3]);
        // inside the clearance (and at z = 0, where the Hopf normal form is taken) all zero
        for z in [0.0, 0.5 * d, -d, d] {
            assert_eq!(f.phi(z), [0.0; 4]);
        }
        // full contact: K (|z| - d - w/2)
        let z = d + 3.0 * w;
        assert!((f.phi(z)[0] - f.k * 2.5 * w).abs() < 1e-12 * f.k * w);
    }

    #[test]
    fn the_flanged_field_is_the_paper_field_inside_the_clearance_bit_for_bit() {
        use crate::model::VectorField;
        let paper = WheelsetParams::paper_case(1.0, 0.2);
        let with = WheelsetParams {
            flange_stiffness: 1.46e7,
            ..paper
        };
        let (f0, f1) = (VectorField::new(&paper), VectorField::new(&with));
        let g = 9000.0;
        for x in [
            State::new(0.3, -0.2, 0.05, 0.01),
            State::new(0.005, 0.01, -0.001, 0.002),
            State::new(-0.0127, 0.01, -0.001, 0.002),
        ] {
            if x[0].abs() < worn().d {
                assert_eq!(f0.rhs(&x, g), f1.rhs(&x, g));
                assert_eq!(f0.jacobian(&x, g), f1.jacobian(&x, g));
            } else {
                assert_ne!(f0.rhs(&x, g), f1.rhs(&x, g));
            }
        }
        // at rest: the Hopf normal form's ingredients are unchanged
        assert_eq!(f0.linear_matrix(g), f1.linear_matrix(g));
        assert_eq!(f0.a1_matrix(), f1.a1_matrix());
        let h0 = crate::hopf::analyse(&paper).unwrap();
        let h1 = crate::hopf::analyse(&with).unwrap();
        assert_eq!(h0.gamma0, h1.gamma0);
        assert_eq!(h0.first_lyapunov, h1.first_lyapunov);
        assert_eq!(h0.alpha_prime, h1.alpha_prime);
        assert_eq!(h0.criterion_64, h1.criterion_64);
        // in contact the Jacobian of the flanged field matches finite differences
        let x = State::new(worn().d + 0.4 * worn().w, 0.01, 0.002, -0.001);
        let j = f1.jacobian(&x, g);
        let h = 1e-7 * worn().w;
        for c in 0..4 {
            let (mut xp, mut xm) = (x, x);
            xp[c] += h;
            xm[c] -= h;
            let fd = (f1.rhs(&xp, g) - f1.rhs(&xm, g)) / (2.0 * h);
            for r in 0..4 {
                assert!(
                    (fd[r] - j[(r, c)]).abs() <= 1e-5 * (1.0 + j[(r, c)].abs()),
                    "J[{r},{c}] = {} vs {}",
                    j[(r, c)],
                    fd[r]
                );
            }
        }
    }

    #[test]
    fn refusals_name_the_parameter_and_the_rule() {
        let ok = flanged(0.0);
        assert!(ok.validate().is_ok());
        let bad = |p: WheelsetParams, name: &str, rule: &str| {
            let e = p.validate().unwrap_err();
            assert_eq!(e.parameter, name);
            assert!(e.to_string().contains(rule), "{e}");
        };
        bad(
            WheelsetParams {
                flange_stiffness: -1.0,
                ..ok
            },
            "flange_stiffness",
            "must be >= 0",
        );
        bad(
            WheelsetParams {
                flange_stiffness: f64::INFINITY,
                ..ok
            },
            "flange_stiffness",
            "finite",
        );
        bad(
            WheelsetParams {
                flange_clearance: 0.0,
                ..ok
            },
            "flange_clearance",
            "must be positive",
        );
        bad(
            WheelsetParams {
                flange_smoothing: 0.0,
                ..ok
            },
            "flange_smoothing",
            "must be positive",
        );
        bad(
            WheelsetParams {
                flange_smoothing: 0.0091,
                ..ok
            },
            "flange_smoothing",
            "the smoothing must be below the clearance",
        );
    }
}
