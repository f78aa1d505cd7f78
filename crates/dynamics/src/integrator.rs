//! Fixed-step classical Runge–Kutta integration with optional substeps.

use crate::errors::DynamicsError;
use crate::plant::Plant;

/// Classical 4th-order Runge–Kutta; holds its scratch so a step does not allocate.
#[derive(Debug, Clone)]
pub struct Rk4 {
    substeps: usize,
    y: Vec<f64>,
    stage: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
}

impl Rk4 {
    /// An integrator for states of length `state_dim`, splitting each step into `substeps` (≥ 1).
    pub fn new(state_dim: usize, substeps: usize) -> Result<Self, DynamicsError> {
        if substeps == 0 {
            return Err(DynamicsError::InvalidSubsteps { substeps });
        }
        let zeros = vec![0.0; state_dim];
        Ok(Self {
            substeps,
            y: zeros.clone(),
            stage: zeros.clone(),
            k1: zeros.clone(),
            k2: zeros.clone(),
            k3: zeros.clone(),
            k4: zeros,
        })
    }

    /// Substeps per step.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// State length this integrator was built for.
    pub fn state_dim(&self) -> usize {
        self.y.len()
    }

    /// Advances `state` from t to t + dt with `input` held constant; the plant sees the stage times.
    ///
    /// On error `state` is left unchanged.
    pub fn step<P: Plant + ?Sized>(
        &mut self,
        plant: &P,
        t: f64,
        dt: f64,
        state: &mut [f64],
        input: &[f64],
    ) -> Result<(), DynamicsError> {
        let n = self.y.len();
        for (what, expected, actual) in [
            ("state", n, state.len()),
            ("plant state", n, plant.state_dim()),
        ] {
            if expected != actual {
                return Err(DynamicsError::DimensionMismatch {
                    what,
                    expected,
                    actual,
                });
            }
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DynamicsError::InvalidStep { dt });
        }
        if !t.is_finite() {
            return Err(DynamicsError::NonFiniteTime { t });
        }
        let h = dt / self.substeps as f64;
        self.y.copy_from_slice(state);
        for s in 0..self.substeps {
            let t0 = t + s as f64 * h;
            plant.derivative(t0, &self.y, input, &mut self.k1)?;
            for i in 0..n {
                self.stage[i] = self.y[i] + 0.5 * h * self.k1[i];
            }
            plant.derivative(t0 + 0.5 * h, &self.stage, input, &mut self.k2)?;
            for i in 0..n {
                self.stage[i] = self.y[i] + 0.5 * h * self.k2[i];
            }
            plant.derivative(t0 + 0.5 * h, &self.stage, input, &mut self.k3)?;
            for i in 0..n {
                self.stage[i] = self.y[i] + h * self.k3[i];
            }
            plant.derivative(t0 + h, &self.stage, input, &mut self.k4)?;
            for i in 0..n {
                self.y[i] +=
                    h / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
            }
        }
        if let Some(index) = self.y.iter().position(|v| !v.is_finite()) {
            return Err(DynamicsError::NonFiniteState {
                index,
                value: self.y[index],
            });
        }
        state.copy_from_slice(&self.y);
        Ok(())
    }
}
