//! Monte Carlo over the runs of an experiment (SPEC §10): the `[montecarlo]` table, its seeded
//! draws, how a draw perturbs a run table, and the statistics of the draws. The runner that
//! writes `montecarlo.csv` and `montecarlo.md` is `execute::montecarlo`.
//!
//! Draw i is a function of (seed, i, the vary list) only: its values come from a ChaCha8
//! stream of its own (seeded with `seed`, stream 2i), so every scenario × controller meets the
//! same draws (common random numbers) and draw i never depends on the draws before it. The
//! sensor seed of draw i comes from stream 2i + 1, so adding a vary entry does not change the
//! noise.

pub use stewart_config::key_path;
mod spec;
mod summary;

pub use spec::{Distribution, MAX_CHOICES, MAX_RUNS, MAX_VARY, MonteCarloSpec, Vary};
pub use summary::{
    FAILURES_NAMED, Failures, Paired, RUNAWAY_J, RUNAWAY_RMS_E_XYZ, Statistics, failure_kind,
    is_runaway, paired, quantile, statistics,
};
