//! The `Plant` trait: a continuous-time system ẋ = f(t, x, u) with measurements.

use crate::errors::DynamicsError;

/// A continuous-time plant. Step methods write into caller buffers and do not allocate.
pub trait Plant: Send {
    /// Length of the state vector.
    fn state_dim(&self) -> usize;

    /// Length of the (commanded) input vector.
    fn input_dim(&self) -> usize;

    /// Length of the measurement vector.
    fn output_dim(&self) -> usize;

    /// Writes ẋ = f(t, x, u) into `out`; `input` is the commanded input, saturated inside.
    fn derivative(
        &self,
        t: f64,
        state: &[f64],
        input: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynamicsError>;

    /// Writes the input actually applied for a commanded `input` (actuator saturation).
    fn saturate(&self, input: &[f64], applied: &mut [f64]);

    /// Writes the measurement y(t, x) into `out`.
    fn measure(&self, t: f64, state: &[f64], out: &mut [f64]) -> Result<(), DynamicsError>;
}
