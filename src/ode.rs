//! Stiff integration of the wheelset equations: the 3-stage Radau IIA method (order 5).
//!
//! Why Radau IIA: the linearisation has a fast pair near `−Γ0(Σ+1)/2 ≈ −9.3·10³ s⁻¹` against the
//! slow pair `±1.25i`, so an explicit method needs steps below `3/9.3·10³ s` (≈ 17 000 per
//! period). Radau IIA is L-stable (the fast modes are damped, not just kept bounded), stiffly
//! accurate (the step value is the last stage) and of order 5, so a few hundred steps per
//! period reach 1e-12. Steps are *fixed* (`n` per period): the orbit map `s ↦ x(T; s, μ, T)`
//! is then a smooth function of its arguments, which Weber's chord iteration (44) and Newton
//! shooting rely on; an adaptive controller makes it only piecewise smooth.
//!
//! Each step solves the 12×12 stage system by simplified Newton with the exact Jacobian at the
//! step's start (fixed-size nalgebra types, no allocation).

use crate::model::{Mat4, State, WheelsetParams};
use nalgebra::SMatrix;
use std::fmt;

/// `[∂x/∂x0 | ∂x/∂p]`: the derivative of the discrete flow with respect to the initial state
/// and the parameter.
pub type Sensitivity = SMatrix<f64, 4, 5>;

const SQ6: f64 = 2.449_489_742_783_178;
/// Radau IIA nodes.
pub const C: [f64; 3] = [(4.0 - SQ6) / 10.0, (4.0 + SQ6) / 10.0, 1.0];
/// Radau IIA coefficients.
pub const A: [[f64; 3]; 3] = [
    [
        (88.0 - 7.0 * SQ6) / 360.0,
        (296.0 - 169.0 * SQ6) / 1800.0,
        (-2.0 + 3.0 * SQ6) / 225.0,
    ],
    [
        (296.0 + 169.0 * SQ6) / 1800.0,
        (88.0 + 7.0 * SQ6) / 360.0,
        (-2.0 - 3.0 * SQ6) / 225.0,
    ],
    [(16.0 - SQ6) / 36.0, (16.0 + SQ6) / 36.0, 1.0 / 9.0],
];

/// An autonomous system `ẋ = f(x)` on the wheelset state with its Jacobian.
pub trait System {
    /// Right-hand side.
    fn f(&self, x: &State) -> State;
    /// Jacobian `∂f/∂x`.
    fn jac(&self, x: &State) -> Mat4;
    /// Derivative `∂f/∂p` with respect to the system's parameter (for the wheelset, Γ);
    /// zero for systems without one.
    fn f_param(&self, _x: &State) -> State {
        State::zeros()
    }
    /// Derivative `∂f/∂p_which` with respect to the system's parameter number `which` (for
    /// the wheelset: 0 = Γ), so that a periodic-orbit problem can leave several free;
    /// by default [`System::f_param`] for 0 and zero for the others.
    fn dparam(&self, x: &State, which: usize) -> State {
        if which == 0 {
            self.f_param(x)
        } else {
            State::zeros()
        }
    }
}

/// The wheelset at a fixed reciprocal speed Γ (s⁻¹), in physical time.
#[derive(Debug, Clone, Copy)]
pub struct Wheelset<'a> {
    /// Parameters.
    pub params: &'a WheelsetParams,
    /// Reciprocal speed Γ (s⁻¹).
    pub gamma: f64,
}

impl System for Wheelset<'_> {
    #[inline]
    fn f(&self, x: &State) -> State {
        self.params.rhs(x, self.gamma)
    }
    #[inline]
    fn jac(&self, x: &State) -> Mat4 {
        self.params.jacobian(x, self.gamma)
    }
    #[inline]
    fn f_param(&self, x: &State) -> State {
        self.params.a1_matrix() * x
    }
}

/// A failed integration.
#[derive(Debug, Clone, PartialEq)]
pub enum OdeError {
    /// The state left the finite numbers (the solution blew up).
    NonFinite {
        /// Time reached (s).
        time: f64,
    },
    /// The stage equations did not converge and halving the step did not help.
    NewtonFailed {
        /// Time reached (s).
        time: f64,
    },
}

impl fmt::Display for OdeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OdeError::NonFinite { time } => {
                write!(f, "the solution blew up (non-finite state) at t = {time:.6} s")
            }
            OdeError::NewtonFailed { time } => write!(
                f,
                "Radau IIA stage equations did not converge at t = {time:.6} s (solution too fast for the step)"
            ),
        }
    }
}

impl std::error::Error for OdeError {}

impl OdeError {
    /// The same failure, stamped with the time (s) at which the failing step started.
    pub fn at(self, time: f64) -> Self {
        match self {
            OdeError::NonFinite { .. } => OdeError::NonFinite { time },
            OdeError::NewtonFailed { .. } => OdeError::NewtonFailed { time },
        }
    }
}

/// Counters of the work done (for benchmarks).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Right-hand-side evaluations.
    pub f_evals: u64,
    /// LU factorisations of the 12×12 stage matrix.
    pub lu: u64,
}

/// One Radau IIA step of size `h` from `x`. Halves internally (up to 8 times) when the stage
/// Newton iteration fails, so that the caller always gets the state at `t + h`.
pub fn step<S: System>(sys: &S, x: &State, h: f64, stats: &mut Stats) -> Result<State, OdeError> {
    step_impl(sys, x, h, stats, None)
}

/// One step as [`step`], also returning the exact derivative `[∂x(t+h)/∂x(t) | ∂x(t+h)/∂p]`
/// of the discrete map (the stage equations differentiated at the converged stages), so that
/// products of these are the monodromy matrix of the discrete flow to round-off.
pub fn step_variational<S: System>(
    sys: &S,
    x: &State,
    h: f64,
    stats: &mut Stats,
) -> Result<(State, Sensitivity), OdeError> {
    let mut d = Sensitivity::zeros();
    let y = step_impl(sys, x, h, stats, Some(&mut d))?;
    Ok((y, d))
}

/// Chains a step's derivative `d` onto the accumulated one `acc` (both `[D | q]`).
#[inline]
fn chain(d: &Sensitivity, acc: &Sensitivity) -> Sensitivity {
    let dx = d.fixed_view::<4, 4>(0, 0);
    let mut out = Sensitivity::zeros();
    out.fixed_view_mut::<4, 4>(0, 0)
        .copy_from(&(dx * acc.fixed_view::<4, 4>(0, 0)));
    out.set_column(4, &(dx * acc.column(4) + d.column(4)));
    out
}

fn step_impl<S: System>(
    sys: &S,
    x: &State,
    h: f64,
    stats: &mut Stats,
    mut jac: Option<&mut Sensitivity>,
) -> Result<State, OdeError> {
    for split in 0..=8u32 {
        let n = 1u32 << split;
        let hh = h / n as f64;
        let mut yy = *x;
        let mut dd = identity_sensitivity();
        let mut ok = true;
        for _ in 0..n {
            match try_step(sys, &yy, hh, stats) {
                Some((v, z)) => {
                    if jac.is_some() {
                        match stage_sensitivity(sys, &yy, &z, hh) {
                            Some(d) => dd = chain(&d, &dd),
                            None => {
                                ok = false;
                                break;
                            }
                        }
                    }
                    yy = v
                }
                None => {
                    ok = false;
                    break;
                }
            }
        }
        if ok {
            if let Some(j) = jac.as_deref_mut() {
                *j = dd;
            }
            return Ok(yy);
        }
    }
    if x.iter().all(|v| v.is_finite()) {
        Err(OdeError::NewtonFailed { time: 0.0 })
    } else {
        Err(OdeError::NonFinite { time: 0.0 })
    }
}

fn identity_sensitivity() -> Sensitivity {
    let mut d = Sensitivity::zeros();
    d.fixed_view_mut::<4, 4>(0, 0).copy_from(&Mat4::identity());
    d
}

/// `[∂y/∂x | ∂y/∂p]` for the step `y = x + Z₃` with converged stages `Z`: differentiating
/// `Z = h (A ⊗ I) F(x + Z)` gives
/// `(I − h (A ⊗ I) diag(J_i)) dZ = h (A ⊗ I) [diag(J_i) (1 ⊗ I) dx + F_p(x + Z) dp]`.
fn stage_sensitivity<S: System>(sys: &S, x: &State, z: &[State; 3], h: f64) -> Option<Sensitivity> {
    let xs = [x + z[0], x + z[1], x + z[2]];
    let js = [sys.jac(&xs[0]), sys.jac(&xs[1]), sys.jac(&xs[2])];
    let fp = [
        sys.f_param(&xs[0]),
        sys.f_param(&xs[1]),
        sys.f_param(&xs[2]),
    ];
    let mut k = [[0.0f64; 12]; 12];
    let mut rhs = [[0.0f64; 5]; 12];
    for i in 0..12 {
        let (r, a) = (i / 4, i % 4);
        for c in 0..3 {
            let w = h * A[r][c];
            for b in 0..4 {
                k[i][4 * c + b] = -w * js[c][(a, b)];
                rhs[i][b] += w * js[c][(a, b)];
            }
            rhs[i][4] += w * fp[c][a];
        }
        k[i][i] += 1.0;
    }
    if !gauss_solve(&mut k, &mut rhs) {
        return None;
    }
    let mut d = identity_sensitivity();
    for i in 0..4 {
        for j in 0..5 {
            d[(i, j)] += rhs[8 + i][j];
        }
    }
    Some(d)
}

/// Solves `a x = b` in place (`b` becomes `x`) by Gaussian elimination with partial pivoting
/// on plain arrays: for the small fixed systems of every step this is several times faster
/// than a general LU that is factored once and used once. `false` if `a` is singular.
fn gauss_solve<const N: usize, const M: usize>(
    a: &mut [[f64; N]; N],
    b: &mut [[f64; M]; N],
) -> bool {
    for col in 0..N {
        let mut piv = col;
        for r in col + 1..N {
            if a[r][col].abs() > a[piv][col].abs() {
                piv = r;
            }
        }
        if a[piv][col] == 0.0 || !a[piv][col].is_finite() {
            return false;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let (top, rest) = a.split_at_mut(col + 1);
        let (btop, brest) = b.split_at_mut(col + 1);
        let (prow, bp) = (&top[col], &btop[col]);
        let inv = 1.0 / prow[col];
        for (row, brow) in rest.iter_mut().zip(brest.iter_mut()) {
            let l = row[col] * inv;
            if l != 0.0 {
                for j in col + 1..N {
                    row[j] -= l * prow[j];
                }
                for j in 0..M {
                    brow[j] -= l * bp[j];
                }
            }
        }
    }
    for i in (0..N).rev() {
        let inv = 1.0 / a[i][i];
        for j in 0..M {
            let mut s = b[i][j];
            for c in i + 1..N {
                s -= a[i][c] * b[c][j];
            }
            b[i][j] = s * inv;
        }
    }
    true
}

/// Hairer & Wanner's transformation of the Radau IIA stage system (RADAU5): with
/// `A⁻¹ = T Λ T⁻¹`, `Λ = diag(γ, α ± iβ)`, the simplified Newton system `I − h A ⊗ J`
/// decouples into one real 4×4 system `(γ/h − J)` and one complex 4×4 system
/// `((α + iβ)/h − J)` instead of a 12×12 one.
// the constants are RADAU5's, to the digits Hairer prints
#[allow(clippy::excessive_precision)]
mod radau5 {
    pub const T: [[f64; 3]; 3] = [
        [
            9.123_239_487_089_294e-2,
            -0.141_255_295_020_954_2,
            -3.002_919_410_514_742_4e-2,
        ],
        [
            0.241_717_932_707_107,
            0.204_129_352_293_799_93,
            0.382_942_112_757_261_94,
        ],
        [0.966_048_182_615_092_9, 1.0, 0.0],
    ];
    pub const TI: [[f64; 3]; 3] = [
        [
            4.325_579_890_063_155,
            0.339_199_251_815_809_87,
            0.541_770_539_935_874_9,
        ],
        [
            -4.178_718_591_551_905,
            -0.327_682_820_761_062_4,
            0.476_623_554_500_550_45,
        ],
        [
            -0.502_872_634_945_786_9,
            2.571_926_949_855_605_4,
            -0.596_039_204_828_224_9,
        ],
    ];
    /// `(γ, α, β)` of the eigenvalues of `A⁻¹` (computed once).
    pub fn eigen() -> (f64, f64, f64) {
        static E: std::sync::LazyLock<(f64, f64, f64)> = std::sync::LazyLock::new(compute);
        *E
    }
    fn compute() -> (f64, f64, f64) {
        let c81 = 81f64.cbrt();
        let c9 = 9f64.cbrt();
        let u1 = (6.0 + c81 - c9) / 30.0;
        let alph = (12.0 - c81 + c9) / 60.0;
        let beta = (c81 + c9) * 3f64.sqrt() / 60.0;
        let cno = alph * alph + beta * beta;
        (1.0 / u1, alph / cno, beta / cno)
    }
}

/// Scalars of the 4×4 stage systems (real, and complex for RADAU5's conjugate pair).
trait Scalar:
    Copy + std::ops::Sub<Output = Self> + std::ops::Mul<Output = Self> + std::ops::Div<Output = Self>
{
    /// Size for pivoting (`|re| + |im|` for complex numbers, as LAPACK's `cabs1`).
    fn mag(self) -> f64;
}

impl Scalar for f64 {
    #[inline]
    fn mag(self) -> f64 {
        self.abs()
    }
}

impl Scalar for num_complex::Complex64 {
    #[inline]
    fn mag(self) -> f64 {
        self.re.abs() + self.im.abs()
    }
}

/// LU factors of a 4×4 matrix with partial pivoting (unit lower triangle below the diagonal),
/// on plain arrays: factored once per step and used by every stage Newton iteration.
struct Lu4<T> {
    lu: [[T; 4]; 4],
    perm: [usize; 4],
}

impl<T: Scalar> Lu4<T> {
    /// `None` if the matrix is singular (or not finite).
    #[inline]
    fn new(mut a: [[T; 4]; 4]) -> Option<Self> {
        let mut perm = [0, 1, 2, 3];
        for col in 0..4 {
            let mut piv = col;
            for r in col + 1..4 {
                if a[r][col].mag() > a[piv][col].mag() {
                    piv = r;
                }
            }
            let m = a[piv][col].mag();
            if m == 0.0 || !m.is_finite() {
                return None;
            }
            a.swap(col, piv);
            perm.swap(col, piv);
            for r in col + 1..4 {
                let l = a[r][col] / a[col][col];
                a[r][col] = l;
                for c in col + 1..4 {
                    a[r][c] = a[r][c] - l * a[col][c];
                }
            }
        }
        Some(Self { lu: a, perm })
    }

    /// The solution of `A x = b`.
    #[inline]
    fn solve(&self, b: [T; 4]) -> [T; 4] {
        let a = &self.lu;
        let mut x: [T; 4] = std::array::from_fn(|i| b[self.perm[i]]);
        for i in 1..4 {
            for c in 0..i {
                x[i] = x[i] - a[i][c] * x[c];
            }
        }
        for i in (0..4).rev() {
            for c in i + 1..4 {
                x[i] = x[i] - a[i][c] * x[c];
            }
            x[i] = x[i] / a[i][i];
        }
        x
    }
}

/// One attempt at a step: simplified Newton on the stage equations with the Jacobian at `x`,
/// in Hairer's transformed variables. Returns the new state and the stage increments `Z_i`,
/// or `None` if Newton fails.
#[inline]
fn try_step<S: System>(
    sys: &S,
    x: &State,
    h: f64,
    stats: &mut Stats,
) -> Option<(State, [State; 3])> {
    use num_complex::Complex64 as Cx;
    use radau5::{T, TI};
    let (g, al, be) = radau5::eigen();
    let (fac1, alphn, betan) = (g / h, al / h, be / h);
    let j = sys.jac(x);
    let mut m1 = [[0.0f64; 4]; 4];
    let mut m2 = [[Cx::new(0.0, 0.0); 4]; 4];
    for r in 0..4 {
        for c in 0..4 {
            m1[r][c] = -j[(r, c)];
            m2[r][c] = Cx::new(-j[(r, c)], 0.0);
        }
        m1[r][r] += fac1;
        m2[r][r] += Cx::new(alphn, betan);
    }
    let e1 = Lu4::new(m1)?;
    let e2 = Lu4::new(m2)?;
    stats.lu += 1;
    let f0 = sys.f(x);
    stats.f_evals += 1;
    // initial guess Z_i = c_i h f(x), transformed: W = T⁻¹ Z
    let mut z = [f0 * (C[0] * h), f0 * (C[1] * h), f0 * (C[2] * h)];
    let mut w = [State::zeros(); 3];
    for (r, wr) in w.iter_mut().enumerate() {
        *wr = z[0] * TI[r][0] + z[1] * TI[r][1] + z[2] * TI[r][2];
    }
    // Tolerances relative to the size of the state (not 1 + |x|): the discrete flow is then
    // homogeneous in the amplitude to round-off, as the linear part of the true flow is, and
    // a tiny perturbation (a column of the fundamental matrix) is integrated as accurately as
    // a large one.
    let scale = x.norm() + z[2].norm() + f64::MIN_POSITIVE;
    let mut prev_norm = f64::INFINITY;
    for _ in 0..12 {
        let fz = [sys.f(&(x + z[0])), sys.f(&(x + z[1])), sys.f(&(x + z[2]))];
        stats.f_evals += 3;
        // right-hand sides in transformed variables: T⁻¹F − Λ W / h
        let mut r1 = State::zeros();
        let mut r2 = State::zeros();
        let mut r3 = State::zeros();
        for k in 0..4 {
            let (a1, a2, a3) = (fz[0][k], fz[1][k], fz[2][k]);
            let t1 = TI[0][0] * a1 + TI[0][1] * a2 + TI[0][2] * a3;
            let t2 = TI[1][0] * a1 + TI[1][1] * a2 + TI[1][2] * a3;
            let t3 = TI[2][0] * a1 + TI[2][1] * a2 + TI[2][2] * a3;
            r1[k] = t1 - fac1 * w[0][k];
            r2[k] = t2 - alphn * w[1][k] + betan * w[2][k];
            r3[k] = t3 - betan * w[1][k] - alphn * w[2][k];
        }
        let d1 = State::from(e1.solve([r1[0], r1[1], r1[2], r1[3]]));
        let dc = e2.solve(std::array::from_fn(|k| Cx::new(r2[k], r3[k])));
        let d2 = State::from_fn(|k, _| dc[k].re);
        let d3 = State::from_fn(|k, _| dc[k].im);
        w[0] += d1;
        w[1] += d2;
        w[2] += d3;
        let nrm = (d1.norm_squared() + d2.norm_squared() + d3.norm_squared()).sqrt();
        for (r, zr) in z.iter_mut().enumerate() {
            *zr = w[0] * T[r][0] + w[1] * T[r][1] + w[2] * T[r][2];
        }
        if !nrm.is_finite() {
            return None;
        }
        if nrm <= 4.0 * f64::EPSILON * scale || (nrm <= 1e-12 * scale && nrm >= 0.5 * prev_norm) {
            stats.steps += 1;
            let y: State = x + z[2];
            return y.iter().all(|v| v.is_finite()).then_some((y, z));
        }
        if nrm > 2.0 * prev_norm && prev_norm < f64::INFINITY {
            return None;
        }
        prev_norm = nrm;
    }
    None
}

/// Integrates from `x0` over `duration` seconds in `n` equal steps, calling `observe(k, t, x)`
/// after each step (`k = 1..=n`). Errors report the time reached.
pub fn integrate_observed<S: System>(
    sys: &S,
    x0: &State,
    duration: f64,
    n: usize,
    stats: &mut Stats,
    mut observe: impl FnMut(usize, f64, &State),
) -> Result<State, OdeError> {
    let h = duration / n as f64;
    let mut x = *x0;
    for k in 1..=n {
        x = step(sys, &x, h, stats).map_err(|e| e.at((k - 1) as f64 * h))?;
        observe(k, k as f64 * h, &x);
    }
    Ok(x)
}

/// Integrates from `x0` over `duration` seconds in `n` equal Radau IIA steps.
pub fn integrate<S: System>(
    sys: &S,
    x0: &State,
    duration: f64,
    n: usize,
    stats: &mut Stats,
) -> Result<State, OdeError> {
    integrate_observed(sys, x0, duration, n, stats, |_, _, _| {})
}

/// Integrates as [`integrate`] and returns the end state with the derivative of the discrete
/// flow map `∂x(duration)/∂x0` (the monodromy matrix when `duration` is a period).
pub fn integrate_variational<S: System>(
    sys: &S,
    x0: &State,
    duration: f64,
    n: usize,
    stats: &mut Stats,
) -> Result<(State, Mat4), OdeError> {
    let (x, d) = integrate_sensitivity(sys, x0, duration, n, stats)?;
    Ok((x, d.fixed_view::<4, 4>(0, 0).into_owned()))
}

/// Integrates as [`integrate`] and returns the end state with `[∂x/∂x0 | ∂x/∂p]` of the
/// discrete flow (the parameter derivative is what pseudo-arclength continuation needs).
pub fn integrate_sensitivity<S: System>(
    sys: &S,
    x0: &State,
    duration: f64,
    n: usize,
    stats: &mut Stats,
) -> Result<(State, Sensitivity), OdeError> {
    integrate_sensitivity_observed(sys, x0, duration, n, stats, |_, _, _| {})
}

/// [`integrate_sensitivity`], calling `observe(x, y, h)` after each step from `x` to `y` of
/// size `h` (s).
pub fn integrate_sensitivity_observed<S: System>(
    sys: &S,
    x0: &State,
    duration: f64,
    n: usize,
    stats: &mut Stats,
    mut observe: impl FnMut(&State, &State, f64),
) -> Result<(State, Sensitivity), OdeError> {
    let h = duration / n as f64;
    let mut x = *x0;
    let mut acc = identity_sensitivity();
    for k in 1..=n {
        let (y, d) = step_variational(sys, &x, h, stats).map_err(|e| e.at((k - 1) as f64 * h))?;
        acc = chain(&d, &acc);
        observe(&x, &y, h);
        x = y;
    }
    Ok((x, acc))
}

/// Classical explicit Runge–Kutta 4 with `n` fixed steps: the independent reference the tests
/// compare Radau IIA with (stable only for `h·|λ_fast| < 2.78`).
pub fn integrate_rk4<S: System>(sys: &S, x0: &State, duration: f64, n: usize) -> State {
    let h = duration / n as f64;
    let mut x = *x0;
    for _ in 0..n {
        let k1 = sys.f(&x);
        let k2 = sys.f(&(x + k1 * (h / 2.0)));
        let k3 = sys.f(&(x + k2 * (h / 2.0)));
        let k4 = sys.f(&(x + k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Linear(Mat4);
    impl System for Linear {
        fn f(&self, x: &State) -> State {
            self.0 * x
        }
        fn jac(&self, _: &State) -> Mat4 {
            self.0
        }
    }

    /// Regression guard: this exact test failed (O(1) errors) when the crate was built at
    /// opt-level 3 by rustc 1.95.0, and passed after unrelated edits — a miscompilation, see
    /// Cargo.toml. Kept inside the crate, where it was seen to fail.
    #[test]
    fn order_five_on_an_oscillator() {
        #[rustfmt::skip]
        let m = Mat4::new(
            0.0, 1.0, 0.0, 0.0,
            -1.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            0.0, 0.0, -4.0, 0.0,
        );
        let sys = Linear(m);
        let x0 = State::new(1.0, 0.0, 1.0, 0.0);
        let exact = State::new(
            1.0f64.cos(),
            -(1.0f64.sin()),
            2.0f64.cos(),
            -2.0 * 2.0f64.sin(),
        );
        let mut st = Stats::default();
        let e1 = (integrate(&sys, &x0, 1.0, 10, &mut st).unwrap() - exact).norm();
        let e2 = (integrate(&sys, &x0, 1.0, 20, &mut st).unwrap() - exact).norm();
        let ratio = e1 / e2;
        assert!(ratio > 25.0 && ratio < 40.0, "observed ratio {ratio}");
    }
}
