//! The wheelset equations as a sum of named force laws.
//!
//! The first-order system `ẋ = f(x, Γ)` on the state `x = (z, ż, θ, θ̇)` is the sum of the
//! contributions `f_law(x, Γ)` of the laws in [`WheelsetLaws`]. Each law gives its value, its
//! Jacobian `∂f/∂x`, its derivative `∂f/∂Γ`, and its multilinear derivatives at the equilibrium
//! `x = 0` (`Dᵏf(0)[u₁, …, u_k]`, `k ≥ 2`, the terms the Hopf normal form needs). Everything
//! built on the model (the Hopf point, the first Lyapunov coefficient, the integrator, every
//! periodic orbit) uses the sum only ([`super::VectorField`]), so a new force is one new type
//! implementing [`ForceLaw`] and [`FromParams`], appended to [`super::WheelsetLaws`], plus its
//! parameters.
//!
//! Units: each contribution is in the units of `ẋ` (s⁻¹ for `z`, s⁻² for `ż`, rad/s for `θ`,
//! rad/s² for `θ̇`), with `z = y/b` nondimensional and time in seconds.

use crate::model::{Mat4, State, WheelsetParams};
use nalgebra::Vector4;
use num_complex::Complex64 as C64;

/// Complex 4-vector: directions for the multilinear derivatives (eigenvectors are complex).
pub type CVec4 = Vector4<C64>;

/// One term of the wheelset equations `ẋ = Σ f_law(x, Γ)`.
pub trait ForceLaw {
    /// The law's name, for listings and messages.
    const NAME: &'static str;

    /// Adds its contribution to `ẋ` at state `x` and reciprocal speed `Γ` (s⁻¹) to `acc`, term
    /// by term (so that the sum of the laws is evaluated in one fixed order of operations).
    fn add_value(&self, x: &State, gamma: f64, acc: &mut State);

    /// Adds its Jacobian `∂f_law/∂x` at `(x, Γ)` to `j`.
    fn add_jacobian(&self, x: &State, gamma: f64, j: &mut Mat4);

    /// Its derivative `∂f_law/∂Γ` at `x` (zero for laws that do not depend on the speed).
    fn d_gamma(&self, _x: &State) -> State {
        State::zeros()
    }

    /// Adds `∂²f_law/∂x∂Γ` at the equilibrium `x = 0` to `j` (the matrix `A¹` of eq. 52).
    fn add_d_gamma_jacobian_at_rest(&self, _j: &mut Mat4) {}

    /// The multilinear derivative `Dᵏf_law(0)[u₁, …, u_k]` at the equilibrium for `k =
    /// dirs.len() ≥ 2` (symmetric in its arguments; zero for a law linear in `x`).
    fn multilinear_at_rest(&self, _dirs: &[&CVec4]) -> CVec4 {
        CVec4::zeros()
    }
}

/// A law built from the parameter set.
pub trait FromParams {
    /// The law with the coefficients of `p`.
    fn from_params(p: &WheelsetParams) -> Self;
}

macro_rules! tuple_law {
    ($($t:ident . $i:tt),+) => {
        impl<$($t: ForceLaw),+> ForceLaw for ($($t,)+) {
            const NAME: &'static str = "sum";
            #[inline]
            fn add_value(&self, x: &State, gamma: f64, acc: &mut State) {
                $( self.$i.add_value(x, gamma, acc); )+
            }
            #[inline]
            fn add_jacobian(&self, x: &State, gamma: f64, j: &mut Mat4) {
                $( self.$i.add_jacobian(x, gamma, j); )+
            }
            #[inline]
            fn d_gamma(&self, x: &State) -> State {
                let mut v = State::zeros();
                $( v += self.$i.d_gamma(x); )+
                v
            }
            fn add_d_gamma_jacobian_at_rest(&self, j: &mut Mat4) {
                $( self.$i.add_d_gamma_jacobian_at_rest(j); )+
            }
            fn multilinear_at_rest(&self, dirs: &[&CVec4]) -> CVec4 {
                let mut v = CVec4::zeros();
                $( v += self.$i.multilinear_at_rest(dirs); )+
                v
            }
        }
        impl<$($t: FromParams),+> FromParams for ($($t,)+) {
            fn from_params(p: &WheelsetParams) -> Self {
                ($($t::from_params(p),)+)
            }
        }
    };
}

tuple_law!(A.0, B.1);
tuple_law!(A.0, B.1, C.2);
tuple_law!(A.0, B.1, C.2, D.3);
tuple_law!(A.0, B.1, C.2, D.3, E.4);
tuple_law!(A.0, B.1, C.2, D.3, E.4, F.5);
