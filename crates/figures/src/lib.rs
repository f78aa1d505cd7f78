//! Figures of the application, drawn with plotters: closed-loop runs
//! ([`closed_loop`]), control surfaces of fuzzy systems ([`surface`]) and the convergence
//! of a tuning ([`convergence`]). They share one error type, [`FigureError`], and one
//! look, [`style`].
//!
//! The runtime only computes: `stewart simulate`, `experiment`, `paper` and `tune` draw
//! these figures from the results it returns.

pub mod animation;
pub mod closed_loop;
pub mod convergence;
mod cost_scale;
mod error;
pub mod latency;
pub mod montecarlo;
pub mod stop;
pub mod style;
pub mod surface;

pub use error::FigureError;
