//! The force laws of the paper's model, eq. (49):
//!
//! ```text
//! z̈ + Γ ż − A θ + ρ Γ θ̇ + h(z) = 0,            h(z) = h1 z + h3 z³     (rail profile)
//! θ̈ + Γ Σ θ̇ + A Σ ρ θ − ρ Σ Γ ż = p(z),         p(z) = −p1 z − p3 z³    (wheel profile)
//! ```
//!
//! split into the kinematic rows (`ż`, `θ̇`), the creep forces (every term with `Γ` or `A`), the
//! rail profile `h(z)` and the wheel profile `p(z)`. Coefficients in s⁻² unless stated.

use super::force::{CVec4, ForceLaw, FromParams};
use crate::model::{Mat4, State, WheelsetParams};

/// The kinematic rows `d z/dt = ż`, `d θ/dt = θ̇`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Kinematics;

impl ForceLaw for Kinematics {
    const NAME: &'static str = "kinematics";
    #[inline]
    fn add_value(&self, x: &State, _gamma: f64, acc: &mut State) {
        acc[0] += x[1];
        acc[2] += x[3];
    }
    #[inline]
    fn add_jacobian(&self, _x: &State, _gamma: f64, j: &mut Mat4) {
        j[(0, 1)] += 1.0;
        j[(2, 3)] += 1.0;
    }
}

impl FromParams for Kinematics {
    fn from_params(_p: &WheelsetParams) -> Self {
        Self
    }
}

/// Linear creep forces and moments (Kalker's linear theory as in eq. 46–49): lateral
/// `−Γ ż + A θ − ρ Γ θ̇`, yaw `ρ Σ Γ ż − A Σ ρ θ − Γ Σ θ̇`.
#[derive(Debug, Clone, Copy)]
pub struct Creep {
    /// `A = f k/(m b)` (s⁻²).
    pub a: f64,
    /// `ρ = f23/(f b)` (dimensionless).
    pub rho: f64,
    /// `Σ = 2 m b²/(I k)` (dimensionless).
    pub sigma: f64,
}

impl ForceLaw for Creep {
    const NAME: &'static str = "creep";
    #[inline]
    fn add_value(&self, x: &State, gamma: f64, acc: &mut State) {
        let (a, rho, s) = (self.a, self.rho, self.sigma);
        acc[1] -= gamma * x[1];
        acc[1] += a * x[2];
        acc[1] -= rho * gamma * x[3];
        acc[3] += s * rho * gamma * x[1];
        acc[3] -= a * s * rho * x[2];
        acc[3] -= gamma * s * x[3];
    }
    #[inline]
    fn add_jacobian(&self, _x: &State, gamma: f64, j: &mut Mat4) {
        let (a, rho, s) = (self.a, self.rho, self.sigma);
        j[(1, 1)] += -gamma;
        j[(1, 2)] += a;
        j[(1, 3)] += -rho * gamma;
        j[(3, 1)] += rho * s * gamma;
        j[(3, 2)] += -rho * s * a;
        j[(3, 3)] += -gamma * s;
    }
    #[inline]
    fn d_gamma(&self, x: &State) -> State {
        let (rho, s) = (self.rho, self.sigma);
        State::new(0.0, -x[1] - rho * x[3], 0.0, rho * s * x[1] - s * x[3])
    }
    fn add_d_gamma_jacobian_at_rest(&self, j: &mut Mat4) {
        let (rho, s) = (self.rho, self.sigma);
        j[(1, 1)] += -1.0;
        j[(1, 3)] += -rho;
        j[(3, 1)] += rho * s;
        j[(3, 3)] += -s;
    }
}

impl FromParams for Creep {
    fn from_params(p: &WheelsetParams) -> Self {
        Self {
            a: p.a,
            rho: p.rho,
            sigma: p.sigma,
        }
    }
}

/// A cubic profile term `−(c1 z + c3 z³)` in one row of the system: the rail's `h(z)` in the
/// lateral row, the wheel's `p(z) = −p1 z − p3 z³` in the yaw row.
#[derive(Debug, Clone, Copy)]
pub struct CubicProfile<const ROW: usize> {
    /// Linear coefficient (s⁻²).
    pub c1: f64,
    /// Cubic coefficient (s⁻²).
    pub c3: f64,
}

/// The rail profile's restoring force `−h(z)`, `h(z) = h1 z + h3 z³` (lateral row).
pub type RailProfile = CubicProfile<1>;
/// The wheel profile's yaw moment `p(z) = −p1 z − p3 z³` (yaw row).
pub type WheelProfile = CubicProfile<3>;

impl<const ROW: usize> ForceLaw for CubicProfile<ROW> {
    const NAME: &'static str = if ROW == 1 {
        "rail_profile"
    } else {
        "wheel_profile"
    };
    #[inline]
    fn add_value(&self, x: &State, _gamma: f64, acc: &mut State) {
        let z = x[0];
        acc[ROW] -= self.c1 * z;
        acc[ROW] -= self.c3 * (z * z * z);
    }
    #[inline]
    fn add_jacobian(&self, x: &State, _gamma: f64, j: &mut Mat4) {
        j[(ROW, 0)] -= self.c1;
        j[(ROW, 0)] -= 3.0 * self.c3 * (x[0] * x[0]);
    }
    fn multilinear_at_rest(&self, dirs: &[&CVec4]) -> CVec4 {
        let mut v = CVec4::zeros();
        if let [u, w, y] = dirs {
            // d³/dz³ of −c3 z³ is −6 c3; every other derivative of order ≥ 2 vanishes at 0
            v[ROW] = u[0] * w[0] * y[0] * (-6.0 * self.c3);
        }
        v
    }
}

impl FromParams for RailProfile {
    fn from_params(p: &WheelsetParams) -> Self {
        Self { c1: p.h1, c3: p.h3 }
    }
}

impl FromParams for WheelProfile {
    fn from_params(p: &WheelsetParams) -> Self {
        Self { c1: p.p1, c3: p.p3 }
    }
}

#[cfg(test)]
mod tests {
    use super::super::field::{VectorField, WheelsetLaws};
    use super::*;
    use num_complex::Complex64 as C64;

    fn field() -> VectorField<WheelsetLaws> {
        VectorField::new(&WheelsetParams::paper_case(5.0, 0.2))
    }

    /// The sum of the laws is eq. (49) written out in one expression.
    #[test]
    fn the_laws_sum_to_equation_49() {
        let p = WheelsetParams::paper_case(5.0, 0.2);
        let (x, g) = (State::new(0.3, -0.2, 0.05, 0.01), 9000.0);
        let z3 = x[0].powi(3);
        let want = State::new(
            x[1],
            -p.h1 * x[0] - p.h3 * z3 - g * x[1] + p.a * x[2] - p.rho * g * x[3],
            x[3],
            -p.p1 * x[0] - p.p3 * z3 + p.sigma * p.rho * g * x[1]
                - p.a * p.sigma * p.rho * x[2]
                - g * p.sigma * x[3],
        );
        let got = field().rhs(&x, g);
        // the same terms summed in another order: round-off of the largest term, 4e4·1e-16
        assert!((got - want).amax() < 1e-11, "{got} vs {want}");
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let f = field();
        let (x, g) = (State::new(0.3, -0.2, 0.05, 0.01), 9000.0);
        let h = 1e-6;
        let j = f.jacobian(&x, g);
        for c in 0..4 {
            let mut xp = x;
            xp[c] += h;
            let mut xm = x;
            xm[c] -= h;
            let fd = (f.rhs(&xp, g) - f.rhs(&xm, g)) / (2.0 * h);
            // central differences of a cubic: error h²·h3 ≈ 1e-10; round-off 1e-16·4e4/1e-6
            assert!((fd - j.column(c)).amax() < 1e-4, "column {c}");
        }
        let fd = (f.rhs(&x, g + 1.0) - f.rhs(&x, g - 1.0)) / 2.0;
        // f is linear in Γ: central differences are exact to round-off 1e-16·|f|
        assert!((fd - f.d_gamma(&x)).amax() < 1e-9);
        let fd = (f.linear_matrix(g + 1.0) - f.linear_matrix(g - 1.0)) / 2.0;
        assert!((fd - f.a1_matrix()).amax() < 1e-9);
    }

    /// `D³f(0)[u, u, u]` is the third derivative of `t ↦ f(t u)` at 0, `D²f(0)` vanishes (the
    /// model is odd in `x`).
    #[test]
    fn multilinear_derivatives_match_finite_differences() {
        let f = field();
        let u = State::new(0.7, -0.3, 0.2, 0.5);
        let cu = u.map(|v| C64::new(v, 0.0));
        let g = 9000.0;
        let at = |t: f64| f.rhs(&(u * t), g);
        let h = 1e-2;
        // third central difference: exact for a cubic up to round-off (1e4·1e-16/1e-6)
        let d3 = (at(2.0 * h) - 2.0 * at(h) + 2.0 * at(-h) - at(-2.0 * h)) / (2.0 * h * h * h);
        let c = f.third_at_rest(&cu, &cu, &cu).map(|z| z.re);
        assert!((d3 - c).amax() < 1e-6 * c.amax().max(1.0), "{d3} vs {c}");
        assert_eq!(f.second_at_rest(&cu, &cu), CVec4::zeros());
        assert_eq!(f.laws.multilinear_at_rest(&[&cu; 4]), CVec4::zeros());
    }
}
