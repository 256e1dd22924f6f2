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
        let n = x.len();
        let mask = |d: &mut [f64]| {
            if let Some(f) = frozen {
                for (di, &fi) in d.iter_mut().zip(f) {
                    if fi {
                        *di = 0.0;
                    }
                }
            }
        };
        plant.derivative(x, u, env, &mut self.k1);
        mask(&mut self.k1);
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * dt_s * self.k1[i];
        }
        plant.derivative(&self.tmp, u, env, &mut self.k2);
        mask(&mut self.k2);
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * dt_s * self.k2[i];
        }
        plant.derivative(&self.tmp, u, env, &mut self.k3);
        mask(&mut self.k3);
        for i in 0..n {
            self.tmp[i] = x[i] + dt_s * self.k3[i];
        }
        plant.derivative(&self.tmp, u, env, &mut self.k4);
        mask(&mut self.k4);
        for i in 0..n {
            x[i] += dt_s / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
    }
}
