//! What an optimiser reports: one record per iteration, the final result, and the history CSV.

use std::io::{self, Write};
use std::time::Duration;

/// The state of a search after one iteration (iteration 0 is the evaluated start point).
#[derive(Debug, Clone, PartialEq)]
pub struct IterationRecord {
    /// Iteration number; 0 is the start point.
    pub iteration: usize,
    /// Objective calls made so far (cache hits excluded).
    pub evaluations: usize,
    /// Best (sanitised) cost found so far.
    pub best_cost: f64,
    /// Pattern search: the mesh size for the next iteration, i.e. after this iteration's
    /// expansion or contraction. Simulated annealing: the temperature of the next sweep.
    pub mesh_size: f64,
    /// The best point found so far.
    pub best_x: Vec<i64>,
}

/// Why a search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StopReason {
    /// The mesh size fell below `mesh_tolerance` (pattern search converged).
    MeshBelowTolerance,
    /// The evaluation budget was used up.
    MaxEvaluations,
    /// The iteration budget was used up.
    MaxIterations,
    /// The wall-time budget was used up.
    MaxTime,
    /// The best cost did not improve for `max_stall_iterations` iterations (simulated
    /// annealing's sweeps).
    Stalled,
    /// An observer stopped the search on a termination signal (Ctrl-C).
    Interrupted,
}

impl StopReason {
    /// A short human-readable description.
    pub fn describe(self) -> &'static str {
        match self {
            Self::MeshBelowTolerance => "mesh size below tolerance",
            Self::MaxEvaluations => "evaluation budget reached",
            Self::MaxIterations => "iteration budget reached",
            Self::MaxTime => "time budget reached",
            Self::Stalled => "no improvement within the stall limit",
            Self::Interrupted => "interrupted",
        }
    }
}

/// The outcome of a search.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// The best point found.
    pub best_x: Vec<i64>,
    /// Its (sanitised) cost.
    pub best_cost: f64,
    /// Objective calls made (distinct points evaluated; cache hits excluded).
    pub evaluations: usize,
    /// Iterations performed (not counting iteration 0, the start).
    pub iterations: usize,
    /// Why the search stopped.
    pub stop_reason: StopReason,
    /// One record per iteration, starting with iteration 0.
    pub history: Vec<IterationRecord>,
    /// Wall time of the search (the only field that is not reproducible).
    pub elapsed: Duration,
}

/// Writes `records` as CSV with the header `iteration,evaluations,best_cost,mesh_size`;
/// reals are printed in Rust's shortest round-trip `Debug` form (`2.0`, `1e-20`, `inf`).
pub fn write_history_csv<W: Write>(records: &[IterationRecord], mut out: W) -> io::Result<()> {
    writeln!(out, "iteration,evaluations,best_cost,mesh_size")?;
    for r in records {
        writeln!(
            out,
            "{},{},{:?},{:?}",
            r.iteration, r.evaluations, r.best_cost, r.mesh_size
        )?;
    }
    out.flush()
}
