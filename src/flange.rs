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

use crate::model::{Mat4, State, WheelsetParams};
use crate::ode::System;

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

/// The flange as the physical parameters give it (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlangeParams {
    /// Lateral flange contact stiffness (N/m); 0 = no flange.
    pub stiffness: f64,
    /// Lateral clearance between wheel flange and rail at the centred position (m).
    pub clearance: f64,
    /// Width of the C² transition from no contact to full stiffness (m).
    pub smoothing: f64,
}

impl Default for FlangeParams {
    /// No flange (stiffness 0), clearance 9.1 mm, smoothing 0.5 mm.
    fn default() -> Self {
        Self {
            stiffness: 0.0,
            clearance: 0.0091,
            smoothing: 0.0005,
        }
    }
}

impl FlangeParams {
    /// The issue's rules: stiffness finite and ≥ 0, clearance finite and > 0, smoothing finite,
    /// > 0 and < clearance. The error names the parameter and the rule.
    pub fn validate(&self) -> Result<(), crate::model::ParamError> {
        use crate::model::ParamError;
        let fields = [
            ("flange_stiffness", self.stiffness),
            ("flange_clearance", self.clearance),
            ("flange_smoothing", self.smoothing),
        ];
        for (name, v) in fields {
            if !v.is_finite() {
                return Err(ParamError::new(name, v, "must be a finite number"));
            }
        }
        if self.stiffness < 0.0 {
            return Err(ParamError::new(
                "flange_stiffness",
                self.stiffness,
                "must be >= 0 (N/m; 0 = no flange)",
            ));
        }
        if self.clearance <= 0.0 {
            return Err(ParamError::new(
                "flange_clearance",
                self.clearance,
                "must be positive (m)",
            ));
        }
        if self.smoothing <= 0.0 || self.smoothing >= self.clearance {
            return Err(ParamError::new(
                "flange_smoothing",
                self.smoothing,
                format!(
                    "must be positive and below flange_clearance = {} m",
                    crate::model::Readable(self.clearance)
                ),
            ));
        }
        Ok(())
    }

    /// The force law in model units for a wheelset of mass `m` (kg) and semi-gauge `b` (m).
    pub fn law(&self, p: &WheelsetParams) -> Flange {
        Flange {
            k: self.stiffness / p.mass,
            d: self.clearance / p.semi_gauge,
            w: self.smoothing / p.semi_gauge,
        }
    }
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

/// The wheelset with a flange at a fixed reciprocal speed Γ (s⁻¹), in physical time: today's
/// vector field (`WheelsetParams::rhs`) with `−φ(z)` added to `z̈`. With `flange.k == 0` it is
/// [`crate::ode::Wheelset`] bit for bit (the force is not even added).
#[derive(Debug, Clone, Copy)]
pub struct FlangedWheelset<'a> {
    /// Parameters.
    pub params: &'a WheelsetParams,
    /// The flange force law.
    pub flange: Flange,
    /// Reciprocal speed Γ (s⁻¹).
    pub gamma: f64,
}

impl System for FlangedWheelset<'_> {
    #[inline]
    fn f(&self, x: &State) -> State {
        let mut f = self.params.rhs(x, self.gamma);
        if self.flange.in_contact(x[0]) {
            f[1] -= self.flange.phi(x[0])[0];
        }
        f
    }
    #[inline]
    fn jac(&self, x: &State) -> Mat4 {
        let mut j = self.params.jacobian(x, self.gamma);
        if self.flange.in_contact(x[0]) {
            j[(1, 0)] -= self.flange.phi(x[0])[1];
        }
        j
    }
    #[inline]
    fn f_param(&self, x: &State) -> State {
        self.params.a1_matrix() * x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn worn() -> Flange {
        let p = WheelsetParams::paper();
        FlangeParams {
            stiffness: 1.46e7,
            ..FlangeParams::default()
        }
        .law(&p)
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
    fn flanged_system_matches_the_paper_vector_field_inside_the_clearance_bit_for_bit() {
        let p = WheelsetParams::paper_case(1.0, 0.2);
        let sys0 = crate::ode::Wheelset {
            params: &p,
            gamma: 9000.0,
        };
        let none = FlangedWheelset {
            params: &p,
            flange: Flange::NONE,
            gamma: 9000.0,
        };
        let with = FlangedWheelset {
            params: &p,
            flange: worn(),
            gamma: 9000.0,
        };
        for x in [
            State::new(0.3, -0.2, 0.05, 0.01),
            State::new(0.005, 0.01, -0.001, 0.002),
        ] {
            assert_eq!(sys0.f(&x), none.f(&x));
            assert_eq!(sys0.jac(&x), none.jac(&x));
            if x[0].abs() < worn().d {
                assert_eq!(sys0.f(&x), with.f(&x));
                assert_eq!(sys0.jac(&x), with.jac(&x));
            }
        }
        // in contact the Jacobian of the flanged field matches finite differences
        let x = State::new(worn().d + 0.4 * worn().w, 0.01, 0.002, -0.001);
        let j = with.jac(&x);
        let h = 1e-7 * worn().w;
        for c in 0..4 {
            let (mut xp, mut xm) = (x, x);
            xp[c] += h;
            xm[c] -= h;
            let fd = (with.f(&xp) - with.f(&xm)) / (2.0 * h);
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
        let ok = FlangeParams {
            stiffness: 1.46e7,
            ..FlangeParams::default()
        };
        assert!(ok.validate().is_ok());
        assert!(FlangeParams::default().validate().is_ok());
        let bad = |f: FlangeParams, name: &str, rule: &str| {
            let e = f.validate().unwrap_err();
            assert_eq!(e.parameter, name);
            assert!(e.to_string().contains(rule), "{e}");
        };
        bad(
            FlangeParams {
                stiffness: -1.0,
                ..ok
            },
            "flange_stiffness",
            "must be >= 0",
        );
        bad(
            FlangeParams {
                stiffness: f64::INFINITY,
                ..ok
            },
            "flange_stiffness",
            "finite",
        );
        bad(
            FlangeParams {
                clearance: 0.0,
                ..ok
            },
            "flange_clearance",
            "must be positive",
        );
        bad(
            FlangeParams {
                smoothing: 0.0,
                ..ok
            },
            "flange_smoothing",
            "below flange_clearance",
        );
        bad(
            FlangeParams {
                smoothing: 0.0091,
                ..ok
            },
            "flange_smoothing",
            "below flange_clearance = 0.0091 m",
        );
    }
}
