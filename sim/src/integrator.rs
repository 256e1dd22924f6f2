//! Propagators, apart from the equations of motion they integrate (as a plant's derivative is
//! apart from the scheme that steps it): [`Equations`] is ẋ = f(x) over one step, with what the
//! plant holds over it (its commands, environment and any slowly varying data, such as the LPV
//! plant's interpolated tables) and the stiff diagonal it may name; [`Propagator`] advances a
//! state by one step of such equations, and [`Propagator::step`] by one step of a [`Plant`]
//! (whose [`Plant::step_equations`] prepares the equations once a step). The step length is the
//! caller's at every step (the runner takes [`Plant::step_s`] of the state), so a propagator
//! holds no step of its own.
//!
//! [`Rk4`] is the fixed-step classical Runge–Kutta scheme, with scratch buffers allocated once
//! so that a step allocates nothing, and its exponential variant ETDRK4 for equations with a
//! stiff diagonal ([`Rk4::step_exponential`]).

use crate::controls::Controls;
use crate::plant::{Environment, Plant};

/// The equations of motion over one step: ẋ = f(x) with everything else held.
pub trait Equations {
    /// Writes ẋ = f(x) into `dx`.
    fn derivative(&self, x: &[f64], dx: &mut [f64]);
    /// The diagonal D (1/s, one entry per state, zero for a state that is not stiff) of a stiff
    /// linear part of f, which a propagator may integrate exactly; None when no state is stiff.
    fn stiff_diagonal(&self) -> Option<&[f64]> {
        None
    }
}

/// A plant's exact equations, commands and environment held: what [`Plant::step_equations`]
/// hands a propagator unless the plant holds more over a step.
pub struct Exact<'a, P: ?Sized> {
    pub plant: &'a P,
    pub u: &'a Controls,
    pub env: &'a Environment,
}

impl<P: Plant + ?Sized> Equations for Exact<'_, P> {
    fn derivative(&self, x: &[f64], dx: &mut [f64]) {
        self.plant.derivative(x, self.u, self.env, dx);
    }
}

/// A one-step integration scheme with its scratch.
pub trait Propagator {
    /// Advances `x` by one step of `dt_s` of `equations`.
    fn propagate(&mut self, equations: &dyn Equations, x: &mut [f64], dt_s: f64);

    /// Advances `x` by one step of `dt_s` of `plant`, commands `u` and environment `env` held
    /// over it: the plant prepares its equations for the step ([`Plant::step_equations`]),
    /// this propagator integrates them.
    fn step<P: Plant + ?Sized>(
        &mut self,
        plant: &P,
        x: &mut [f64],
        u: &Controls,
        env: &Environment,
        dt_s: f64,
    ) where
        Self: Sized,
    {
        plant.step_equations(x, u, env, dt_s, &mut |equations, x| {
            self.propagate(equations, x, dt_s)
        });
    }
}

/// Zeroes the derivatives of the `frozen` states (held by [`Rk4::step_masked`]).
pub fn zero_frozen(dx: &mut [f64], frozen: &[bool]) {
    for (di, &fi) in dx.iter_mut().zip(frozen) {
        if fi {
            *di = 0.0;
        }
    }
}

/// RK4 stepper for state vectors of one length.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    /// The exponential step's second stage state and per-state coefficients.
    stage: Vec<f64>,
    coefficients: Vec<Etd>,
}

/// Coefficients of the exponential step for one state over a step h with z = h d:
/// e^z, e^(z/2), (e^(z/2) − 1)/d, and the weights of N1, N2 and N3 (the same), N4.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Etd {
    e: f64,
    e_half: f64,
    q: f64,
    w1: f64,
    w23: f64,
    w4: f64,
}

impl Etd {
    fn new(d: f64, h: f64) -> Self {
        if d == 0.0 {
            // RK4's weights: what the general case gives at z = 0, without its arithmetic.
            return Self {
                e: 1.0,
                e_half: 1.0,
                q: 0.5 * h,
                w1: h / 6.0,
                w23: h / 6.0,
                w4: h / 6.0,
            };
        }
        let z = h * d;
        let (p1, p2, p3) = phi123(z);
        let e_half = (0.5 * z).exp();
        Self {
            e: z.exp(),
            e_half,
            q: 0.5 * h * phi123(0.5 * z).0,
            w1: h * (p1 - 3.0 * p2 + 4.0 * p3),
            w23: h * (p2 - 2.0 * p3),
            w4: h * (4.0 * p3 - p2),
        }
    }
}

/// φ1, φ2, φ3 of z (φk(z) = Σj z^j / (j + k)!): closed forms away from 0, the series near it
/// (where the closed forms cancel).
fn phi123(z: f64) -> (f64, f64, f64) {
    if z.abs() >= 0.5 {
        let em1 = z.exp_m1();
        let p1 = em1 / z;
        let p2 = (em1 - z) / (z * z);
        let p3 = (em1 - z - 0.5 * z * z) / (z * z * z);
        return (p1, p2, p3);
    }
    // Σ z^j/(j+k)! for k = 1, 2, 3; 16 terms leave < 1e-17 at |z| = 0.5.
    let (mut p1, mut p2, mut p3) = (0.0, 0.0, 0.0);
    let mut zj = 1.0;
    let mut fact = [1.0, 2.0, 6.0]; // (j+1)!, (j+2)!, (j+3)! at j = 0
    for j in 0..16 {
        p1 += zj / fact[0];
        p2 += zj / fact[1];
        p3 += zj / fact[2];
        zj *= z;
        let n = j as f64;
        fact[0] *= n + 2.0;
        fact[1] *= n + 3.0;
        fact[2] *= n + 4.0;
    }
    (p1, p2, p3)
}

impl Rk4 {
    pub fn new(len: usize) -> Self {
        Self {
            k1: vec![0.0; len],
            k2: vec![0.0; len],
            k3: vec![0.0; len],
            k4: vec![0.0; len],
            tmp: vec![0.0; len],
            stage: vec![0.0; len],
            coefficients: vec![Etd::new(0.0, 0.0); len],
        }
    }

    /// One RK4 step of `plant`'s exact derivative with the states whose `frozen` entry is true
    /// held constant (the periodic orbit's search holds the rigid body).
    pub fn step_masked<P: Plant + ?Sized>(
        &mut self,
        plant: &P,
        x: &mut [f64],
        u: &Controls,
        env: &Environment,
        dt_s: f64,
        frozen: &[bool],
    ) {
        self.step_with(
            |x, dx| {
                plant.derivative(x, u, env, dx);
                zero_frozen(dx, frozen);
            },
            x,
            dt_s,
        );
    }

    /// Advances `x` by `dt_s` for ẋ = `f(x)` (`f` writes ẋ into its second argument).
    pub fn step_with(&mut self, mut f: impl FnMut(&[f64], &mut [f64]), x: &mut [f64], dt_s: f64) {
        f(x, &mut self.k1);
        axpy(&mut self.tmp, x, 0.5 * dt_s, &self.k1);
        f(&self.tmp, &mut self.k2);
        axpy(&mut self.tmp, x, 0.5 * dt_s, &self.k2);
        f(&self.tmp, &mut self.k3);
        axpy(&mut self.tmp, x, dt_s, &self.k3);
        f(&self.tmp, &mut self.k4);
        let h = dt_s / 6.0;
        for (((xi, a), (b, c)), d) in x
            .iter_mut()
            .zip(&self.k1)
            .zip(self.k2.iter().zip(&self.k3))
            .zip(&self.k4)
        {
            *xi += h * (a + 2.0 * b + 2.0 * c + d);
        }
    }

    /// Advances `x` by `dt_s` for ẋ = `f(x)` = D x + N(x) with a diagonal D = `diag` holding
    /// the stiff part (zero for the other states): the fourth-order exponential Runge–Kutta
    /// method ETDRK4 of Cox & Matthews ("Exponential time differencing for stiff systems",
    /// J. Comput. Phys. 176, 2002), which integrates the diagonal exactly, so a state with
    /// h d ≪ −2.8 (beyond RK4's stability) stays stable and follows its quasi-steady value.
    /// With D = 0 it is [`Rk4::step_with`] (the same stages and weights).
    pub fn step_exponential(
        &mut self,
        mut f: impl FnMut(&[f64], &mut [f64]),
        diag: &[f64],
        x: &mut [f64],
        dt_s: f64,
    ) {
        for (c, &d) in self.coefficients.iter_mut().zip(diag) {
            *c = Etd::new(d, dt_s);
        }
        let c = &self.coefficients;
        // N(y) = f(y) − D y, in place.
        let nonlinear = |k: &mut [f64], y: &[f64]| {
            for ((ki, yi), d) in k.iter_mut().zip(y).zip(diag) {
                *ki -= d * yi;
            }
        };
        f(x, &mut self.k1);
        nonlinear(&mut self.k1, x);
        for (i, ci) in c.iter().enumerate() {
            self.stage[i] = ci.e_half * x[i] + ci.q * self.k1[i];
        }
        f(&self.stage, &mut self.k2);
        nonlinear(&mut self.k2, &self.stage);
        for (i, ci) in c.iter().enumerate() {
            self.tmp[i] = ci.e_half * x[i] + ci.q * self.k2[i];
        }
        f(&self.tmp, &mut self.k3);
        nonlinear(&mut self.k3, &self.tmp);
        for (i, ci) in c.iter().enumerate() {
            self.tmp[i] = ci.e_half * self.stage[i] + ci.q * (2.0 * self.k3[i] - self.k1[i]);
        }
        f(&self.tmp, &mut self.k4);
        nonlinear(&mut self.k4, &self.tmp);
        for (i, ci) in c.iter().enumerate() {
            x[i] = ci.e * x[i]
                + ci.w1 * self.k1[i]
                + 2.0 * ci.w23 * (self.k2[i] + self.k3[i])
                + ci.w4 * self.k4[i];
        }
    }
}

/// RK4, or ETDRK4 when the equations name a stiff diagonal.
impl Propagator for Rk4 {
    fn propagate(&mut self, equations: &dyn Equations, x: &mut [f64], dt_s: f64) {
        let f = |x: &[f64], dx: &mut [f64]| equations.derivative(x, dx);
        match equations.stiff_diagonal() {
            Some(diag) => self.step_exponential(f, diag, x, dt_s),
            None => self.step_with(f, x, dt_s),
        }
    }
}

/// out = x + h·k.
fn axpy(out: &mut [f64], x: &[f64], h: f64, k: &[f64]) {
    for ((o, xi), ki) in out.iter_mut().zip(x).zip(k) {
        *o = xi + h * ki;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi_functions_meet_their_series_and_limits() {
        assert_eq!(phi123(0.0), (1.0, 0.5, 1.0 / 6.0));
        // The closed forms and the series agree where they meet.
        let (a, b) = (phi123(-0.5), phi123(-0.5 + 1e-12));
        assert!(
            (a.0 - b.0).abs() < 1e-11 && (a.1 - b.1).abs() < 1e-11 && (a.2 - b.2).abs() < 1e-11
        );
        let z: f64 = -0.3;
        let p1 = z.exp_m1() / z;
        assert!((phi123(z).0 - p1).abs() < 1e-15);
    }

    /// ẋ0 = −x0 + 20 x1 + sin 3t (slow), ẋ1 = −400 x1 + 10 x0 (fast): t is state 2.
    fn two_rates(x: &[f64], dx: &mut [f64]) {
        dx[0] = -x[0] + 20.0 * x[1] + (3.0 * x[2]).sin();
        dx[1] = -400.0 * x[1] + 10.0 * x[0];
        dx[2] = 1.0;
    }

    #[test]
    fn without_a_diagonal_the_exponential_step_is_rk4() {
        let f = |x: &[f64], dx: &mut [f64]| {
            dx[0] = x[1];
            dx[1] = -x[0].sin() - 0.1 * x[1];
        };
        let (mut a, mut b) = ([1.0, 0.0], [1.0, 0.0]);
        let mut rk = Rk4::new(2);
        for _ in 0..100 {
            rk.step_with(f, &mut a, 0.05);
            rk.step_exponential(f, &[0.0, 0.0], &mut b, 0.05);
        }
        assert!(
            (a[0] - b[0]).abs() < 1e-13 && (a[1] - b[1]).abs() < 1e-13,
            "{a:?} {b:?}"
        );
    }

    #[test]
    fn a_stiff_diagonal_is_integrated_exactly_and_stays_stable() {
        // ẋ = d (x − 1) with h d = −4, outside RK4's stability: each step is the exact decay.
        let d = -400.0;
        let f = |x: &[f64], dx: &mut [f64]| dx[0] = d * (x[0] - 1.0);
        let mut rk = Rk4::new(1);
        let mut x = [3.0];
        rk.step_exponential(f, &[d], &mut x, 0.01);
        assert!(
            (x[0] - (1.0 + 2.0 * (-4.0f64).exp())).abs() < 1e-14,
            "{}",
            x[0]
        );
        let mut y = [3.0];
        for _ in 0..50 {
            rk.step_with(f, &mut y, 0.01);
        }
        assert!(y[0].abs() > 1e6, "RK4 at h d = −4 should diverge: {}", y[0]);
        // A coupled fast state at 10 ms: the reference is RK4 at 0.1 ms.
        let mut rk = Rk4::new(3);
        let mut fine = [1.0, 0.0, 0.0];
        for _ in 0..20_000 {
            rk.step_with(two_rates, &mut fine, 1e-4);
        }
        let mut coarse = [1.0, 0.0, 0.0];
        for _ in 0..200 {
            rk.step_exponential(two_rates, &[0.0, -400.0, 0.0], &mut coarse, 0.01);
        }
        // Measured 4e-4 (the explicit coupling of the fast state costs accuracy, not stability).
        for i in 0..2 {
            assert!(
                (coarse[i] - fine[i]).abs() < 1e-3 * fine[i].abs(),
                "{coarse:?} {fine:?}"
            );
        }
    }
}
