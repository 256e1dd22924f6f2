//! Fixed-step classical Runge–Kutta (RK4) integration of any [`Plant`], with scratch buffers
//! allocated once so that a step allocates nothing.

use crate::controls::Controls;
use crate::plant::{Environment, Plant};

/// RK4 stepper for state vectors of one length.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    pub fn new(len: usize) -> Self {
        Self {
            k1: vec![0.0; len],
            k2: vec![0.0; len],
            k3: vec![0.0; len],
            k4: vec![0.0; len],
            tmp: vec![0.0; len],
        }
    }

    /// Advances `x` by `dt_s` with the commands `u` and environment `env` held over the step.
    pub fn step<P: Plant + ?Sized>(
        &mut self,
        plant: &P,
        x: &mut [f64],
        u: &Controls,
        env: &Environment,
        dt_s: f64,
    ) {
        self.step_masked(plant, x, u, env, dt_s, None);
    }

    /// As [`Rk4::step`]; states whose `frozen` entry is true are held constant.
    pub fn step_masked<P: Plant + ?Sized>(
        &mut self,
        plant: &P,
        x: &mut [f64],
        u: &Controls,
        env: &Environment,
        dt_s: f64,
        frozen: Option<&[bool]>,
    ) {
        self.step_with(
            |x, dx| {
                plant.derivative(x, u, env, dx);
                if let Some(f) = frozen {
                    for (di, &fi) in dx.iter_mut().zip(f) {
                        if fi {
                            *di = 0.0;
                        }
                    }
                }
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
}

/// out = x + h·k.
fn axpy(out: &mut [f64], x: &[f64], h: f64, k: &[f64]) {
    for ((o, xi), ki) in out.iter_mut().zip(x).zip(k) {
        *o = xi + h * ki;
    }
}
