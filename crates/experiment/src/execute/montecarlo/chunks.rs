//! A Monte Carlo in chunks, for a scheduler in other processes or on other machines (Ray,
//! through the Python package; SPEC §15): the (run, draw) items of [`MonteCarloPlan::items`]
//! are cut into contiguous ranges, each range is run anywhere by [`run_chunk`] into text
//! (the JSON lines of a shard's `shard-draws.jsonl`, numbers as round-trip text), and the
//! chunks are handed back, in item order, to a [`ChunkWriter`], which checks that each holds
//! exactly the items of its range and gives them to the [`MonteCarloWriter`] of the whole
//! run. A draw's row depends only on its run and draw, so the files are those of
//! `stewart experiment`, byte for byte, whatever the chunks and wherever they ran; a chunk
//! run twice (a retried task) gives the same text, and one whose items do not match is
//! refused, so no draw is lost or counted twice.

use super::shard::StoredRow;
use super::{
    DrawRow, MonteCarloPlan, MonteCarloReport, MonteCarloWriter, montecarlo_spec, remove_kept_logs,
    run_draws,
};
use crate::RuntimeError;
use crate::experiment::Experiment;
use rayon::prelude::*;
use std::ops::Range;
use std::path::Path;
use stewart_sim::signals;

/// The plan of an experiment with a `[montecarlo]` table (an error if it has none).
pub fn plan(exp: &Experiment) -> Result<MonteCarloPlan, RuntimeError> {
    Ok(MonteCarloPlan::new(exp, montecarlo_spec(exp)?))
}

/// Makes `out` ready for the chunks of a Monte Carlo, as the whole run does before its first
/// draw: creates it and removes the kept logs of an earlier Monte Carlo there (the chunks
/// write theirs with `keep_logs`).
pub fn prepare_output(out: &Path) -> Result<(), RuntimeError> {
    std::fs::create_dir_all(out).map_err(|e| RuntimeError::io(out, e))?;
    remove_kept_logs(out)
}

/// Runs the items `range` of the plan (positions in [`MonteCarloPlan::items`]) through the
/// same [`run_draws`] as the whole run, with the draws' kept logs (with `keep_logs`) under
/// `out`, and returns their rows as text for [`ChunkWriter::push`]. An error if `range` is
/// not within the plan, or if a signal stopped the chunk (its rows would be incomplete).
pub fn run_chunk(
    exp: &Experiment,
    plan: &MonteCarloPlan,
    out: &Path,
    range: Range<usize>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<String, RuntimeError> {
    let items = plan_items(plan, &range)?;
    let mut text = String::new();
    let interrupted = run_draws(exp, out, &items, progress, |rows| {
        text.push_str(&encode_rows(&rows));
        Ok(())
    })?;
    if let Some(sig) = interrupted {
        return Err(RuntimeError::Other(format!(
            "items {}..{} of the Monte Carlo: interrupted by {}",
            range.start,
            range.end,
            signals::name(sig)
        )));
    }
    Ok(text)
}

/// The items `range` of the plan, or an error naming the range and the plan's size.
fn plan_items(
    plan: &MonteCarloPlan,
    range: &Range<usize>,
) -> Result<Vec<(usize, u64)>, RuntimeError> {
    let items = plan.items();
    if range.start > range.end || range.end > items.len() {
        return Err(RuntimeError::Other(format!(
            "items {}..{}: the Monte Carlo has items 0..{}",
            range.start,
            range.end,
            items.len()
        )));
    }
    Ok(items[range.clone()].to_vec())
}

/// The rows as JSON lines, one per row, in their order.
pub fn encode_rows(rows: &[DrawRow]) -> String {
    let mut text = String::new();
    for row in rows {
        // A StoredRow is strings, numbers and lists of them: it always serialises.
        if let Ok(line) = serde_json::to_string(&StoredRow::new(row)) {
            text.push_str(&line);
            text.push('\n');
        }
    }
    text
}

/// The rows of `text` ([`encode_rows`]), each checked against the plan and against the
/// item it must be, in order; an error names the line and what is wrong. The lines are
/// decoded in parallel (rayon) and kept in their order; an error is the first in line order.
pub fn decode_rows(
    text: &str,
    plan: &MonteCarloPlan,
    expected: &[(usize, u64)],
) -> Result<Vec<DrawRow>, String> {
    let lines: Vec<&str> = text.lines().collect();
    if lines.len() < expected.len() {
        return Err(format!(
            "{} rows where {} were expected",
            lines.len(),
            expected.len()
        ));
    }
    if lines.len() > expected.len() {
        return Err(format!("more than the {} rows expected", expected.len()));
    }
    lines
        .par_iter()
        .zip(expected.par_iter())
        .enumerate()
        .map(|(k, (line, &(run, draw)))| {
            let stored: StoredRow =
                serde_json::from_str(line).map_err(|e| format!("line {}: {e}", k + 1))?;
            let row = stored
                .into_row(plan)
                .map_err(|e| format!("line {}: {e}", k + 1))?;
            if (row.run, row.draw) != (run, draw) {
                return Err(format!(
                    "line {}: run {} draw {} where run {run} draw {draw} was expected",
                    k + 1,
                    row.run,
                    row.draw
                ));
            }
            Ok(row)
        })
        .collect::<Vec<Result<DrawRow, String>>>()
        // The first error in line order, whatever the thread count.
        .into_iter()
        .collect()
}

/// The output half of a Monte Carlo run in chunks: each chunk's rows, in item order, to the
/// [`MonteCarloWriter`] of the whole run.
pub struct ChunkWriter {
    items: Vec<(usize, u64)>,
    next: usize,
    writer: MonteCarloWriter,
}

impl ChunkWriter {
    /// Starts the files of `plan` in `out` (see [`MonteCarloWriter::create`]).
    pub fn create(plan: &MonteCarloPlan, out: &Path) -> Result<ChunkWriter, RuntimeError> {
        Ok(ChunkWriter {
            items: plan.items(),
            next: 0,
            writer: MonteCarloWriter::create(plan, out)?,
        })
    }

    /// The position of the next item the writer takes.
    pub fn next_item(&self) -> usize {
        self.next
    }

    /// Writes the rows of the chunk that starts at [`Self::next_item`] and holds `count`
    /// items, from its text ([`run_chunk`]). An error, and nothing written, if the chunk
    /// does not start there, overruns the plan, or does not hold exactly its items.
    pub fn push(
        &mut self,
        plan: &MonteCarloPlan,
        start: usize,
        count: usize,
        text: &str,
    ) -> Result<(), RuntimeError> {
        let end = start.saturating_add(count);
        if start != self.next || end > self.items.len() {
            return Err(RuntimeError::Other(format!(
                "chunk of items {start}..{end}: the writer is at item {} of 0..{}",
                self.next,
                self.items.len()
            )));
        }
        let rows = decode_rows(text, plan, &self.items[start..end])
            .map_err(|e| RuntimeError::Other(format!("chunk of items {start}..{end}: {e}")))?;
        for row in rows {
            self.writer.push(row)?;
        }
        self.next = end;
        self.writer.flush()
    }

    /// Closes the files: `montecarlo.md`, and `PARTIAL` unless every item was written. A
    /// run stopped before its end says why: the signal `interrupted`, or `reason` (a chunk
    /// that could not be run); without either it is marked as stopped after the items written.
    pub fn finish(
        self,
        interrupted: Option<i32>,
        reason: Option<String>,
    ) -> Result<MonteCarloReport, RuntimeError> {
        let (written, total) = (self.next, self.items.len());
        let reason = match (interrupted, reason) {
            (_, Some(r)) => Some(r),
            (Some(sig), None) => Some(format!("interrupted by {}", signals::name(sig))),
            (None, None) if written < total => {
                Some(format!("stopped after item {written} of {total}"))
            }
            (None, None) => None,
        };
        self.writer.finish_stopped(interrupted, reason)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Experiment;

    fn experiment() -> Experiment {
        let text = r#"
[simulation]
duration = 0.2
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"
base_radius = 0.20
platform_radius = 0.10
base_joint_spacing_deg = 20.0
platform_joint_spacing_deg = 100.0
mass = 1.1324
inertia = [0.003, 0.003, 0.005]
com_offset = [0.0, 0.0, 0.0]
gravity = 9.81
force_limit = 100.0

[reference]
type = "paper"

[[scenario]]
name = "rotational"
disturbance = [{ component = "mx", start = 0.05, end = 0.15, amplitude = 0.05 }]

[[controllers]]
name = "SMC"
[controllers.controller]
type = "sliding_mode"
scheduler = { type = "fixed", alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0], gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0] }

[montecarlo]
runs = 5
seed = 3
[[montecarlo.vary]]
key = "plant.mass"
distribution = "uniform"
low = 0.9
high = 1.1
relative = true
"#;
        Experiment::from_toml_str(text, Path::new(".")).unwrap()
    }

    #[test]
    fn chunks_in_any_cut_write_the_whole_runs_files() {
        let exp = experiment();
        let plan = plan(&exp).unwrap();
        let whole = tempfile::tempdir().unwrap();
        super::super::run_montecarlo(&exp, whole.path(), &|_| {}).unwrap();
        for cut in [1usize, 2, 5] {
            let out = tempfile::tempdir().unwrap();
            prepare_output(out.path()).unwrap();
            let mut w = ChunkWriter::create(&plan, out.path()).unwrap();
            let n = plan.items().len();
            let mut start = 0;
            while start < n {
                let end = (start + cut).min(n);
                let text = run_chunk(&exp, &plan, out.path(), start..end, &|_| {}).unwrap();
                w.push(&plan, start, end - start, &text).unwrap();
                start = end;
            }
            w.finish(None, None).unwrap();
            for f in ["montecarlo.csv", "montecarlo.md"] {
                let a = std::fs::read(whole.path().join(f)).unwrap();
                let b = std::fs::read(out.path().join(f)).unwrap();
                assert_eq!(a, b, "{f} with chunks of {cut}");
            }
            assert!(!out.path().join("PARTIAL").exists());
        }
    }

    #[test]
    fn a_chunk_out_of_place_or_of_other_items_is_refused() {
        let exp = experiment();
        let plan = plan(&exp).unwrap();
        let out = tempfile::tempdir().unwrap();
        let text = run_chunk(&exp, &plan, out.path(), 1..3, &|_| {}).unwrap();
        let mut w = ChunkWriter::create(&plan, out.path()).unwrap();
        let e = w.push(&plan, 1, 2, &text).unwrap_err().to_string();
        assert!(e.contains("the writer is at item 0"), "{e}");
        let e = w.push(&plan, 0, 2, &text).unwrap_err().to_string();
        assert!(
            e.contains("run 0 draw 1 where run 0 draw 0 was expected"),
            "{e}"
        );
        let e = w.push(&plan, 0, 1, "").unwrap_err().to_string();
        assert!(e.contains("0 rows where 1 were expected"), "{e}");
        let first = run_chunk(&exp, &plan, out.path(), 0..1, &|_| {}).unwrap();
        let e = w
            .push(&plan, 0, 1, &format!("{first}{first}"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("more than the 1 rows expected"), "{e}");
        assert!(run_chunk(&exp, &plan, out.path(), 4..9, &|_| {}).is_err());
        // Nothing written went missing: the right chunks still make the whole run.
        w.push(&plan, 0, 1, &first).unwrap();
        w.push(&plan, 1, 2, &text).unwrap();
        assert_eq!(w.next_item(), 3);
        w.finish(None, None).unwrap();
        let partial = std::fs::read_to_string(out.path().join("PARTIAL")).unwrap();
        assert!(
            partial.starts_with("stopped after item 3 of 5: 3 of 5 draws ran"),
            "{partial}"
        );
    }
}
