//! The wheelset's vector field: the laws in use ([`WheelsetLaws`]) and their sum.

use super::force::{CVec4, ForceLaw, FromParams};
use super::laws::{Creep, Kinematics, RailProfile, WheelProfile};
use crate::model::{Mat4, State, WheelsetParams};

/// The laws of the wheelset, summed in this order (a tuple of laws is a law). The order is
/// the one eq. (49) was evaluated in before the model was split into laws, so the vector field
/// is the same to the last bit.
pub type WheelsetLaws = (Kinematics, RailProfile, WheelProfile, Creep);

/// The wheelset's vector field `f(x, Γ)`: the sum of its laws, with the derivatives everything
/// downstream needs.
#[derive(Debug, Clone, Copy)]
pub struct VectorField<L = WheelsetLaws> {
    /// The laws, summed.
    pub laws: L,
}

impl VectorField<WheelsetLaws> {
    /// The wheelset model of `p`.
    #[inline]
    pub fn new(p: &WheelsetParams) -> Self {
        Self {
            laws: WheelsetLaws::from_params(p),
        }
    }
}

impl<L: ForceLaw> VectorField<L> {
    /// `f(x, Γ)` (units of `ẋ`).
    #[inline]
    pub fn rhs(&self, x: &State, gamma: f64) -> State {
        let mut v = State::zeros();
        self.laws.add_value(x, gamma, &mut v);
        v
    }

    /// `∂f/∂x` at `(x, Γ)`.
    #[inline]
    pub fn jacobian(&self, x: &State, gamma: f64) -> Mat4 {
        let mut j = Mat4::zeros();
        self.laws.add_jacobian(x, gamma, &mut j);
        j
    }

    /// `∂f/∂Γ` at `x` (s per s⁻¹ of Γ, i.e. units of `ẋ` times s).
    #[inline]
    pub fn d_gamma(&self, x: &State) -> State {
        self.laws.d_gamma(x)
    }

    /// `A(Γ) = ∂f/∂x(0, Γ)`, the Jacobian at the equilibrium (eq. 51).
    pub fn linear_matrix(&self, gamma: f64) -> Mat4 {
        self.jacobian(&State::zeros(), gamma)
    }

    /// `A¹ = ∂A/∂Γ` at the equilibrium (eq. 52, dimensionless).
    pub fn a1_matrix(&self) -> Mat4 {
        let mut j = Mat4::zeros();
        self.laws.add_d_gamma_jacobian_at_rest(&mut j);
        j
    }

    /// `B(u, v) = D²f(0)[u, v]`.
    pub fn second_at_rest(&self, u: &CVec4, v: &CVec4) -> CVec4 {
        self.laws.multilinear_at_rest(&[u, v])
    }

    /// `C(u, v, w) = D³f(0)[u, v, w]`.
    pub fn third_at_rest(&self, u: &CVec4, v: &CVec4, w: &CVec4) -> CVec4 {
        self.laws.multilinear_at_rest(&[u, v, w])
    }
}
