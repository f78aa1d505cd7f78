//! Observers of a run: what sees each row of the closed loop and says whether it goes on.
//!
//! `sim::run_observed` hands every row to one [`RunObserver`], which answers
//! [`Flow::Continue`] or [`Flow::Stop`] with a typed [`Stop`] reason (a signal, a cost
//! bound), or fails with an error of its own (a log that cannot be written). A stop is not an
//! error: the run ends as a partial run whose outcome names why. Observers compose as tuples,
//! `(first, second)`, the second seeing a row only if the first let the run go on; a closure
//! returning `Result<(), RuntimeError>` is an observer that never stops the run. The log
//! writer ([`crate::run_dir::LogWriter`]) and the metrics accumulator
//! ([`crate::metrics::MetricsAccumulator`]) observe runs too.

use crate::RuntimeError;
use crate::metrics::MetricsAccumulator;
use crate::run_dir::LogWriter;
use crate::signals;
use crate::trajectory::Row;

/// Why an observer ended a run before its last step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// A termination signal arrived (SIGINT, SIGTERM): its number.
    Signal(i32),
    /// The partial cost J exceeded the bound it was held to (tuning's early abort).
    CostAbove {
        /// J of the rows so far.
        cost: f64,
        /// The bound.
        bound: f64,
    },
    /// The observer's caller asked for the run to end (a tuning that halts).
    Halted,
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::Signal(sig) => write!(f, "interrupted by {}", signals::name(*sig)),
            Stop::CostAbove { cost, bound } => {
                let (cost, bound) = (
                    stewart_config::fmt::num(*cost),
                    stewart_config::fmt::num(*bound),
                );
                write!(f, "the partial cost J = {cost} exceeded its bound {bound}")
            }
            Stop::Halted => f.write_str("halted by its caller"),
        }
    }
}

/// What an observer says after a row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Flow {
    /// The run goes on.
    Continue,
    /// The run ends here; the row was seen.
    Stop(Stop),
}

/// Sees every row of a run, in order.
pub trait RunObserver {
    /// Sees `row`; an error is the observer's own failure and ends the run with it.
    fn observe(&mut self, row: &Row) -> Result<Flow, RuntimeError>;
}

impl<F: FnMut(&Row) -> Result<(), RuntimeError>> RunObserver for F {
    fn observe(&mut self, row: &Row) -> Result<Flow, RuntimeError> {
        self(row).map(|()| Flow::Continue)
    }
}

impl<A: RunObserver, B: RunObserver> RunObserver for (A, B) {
    fn observe(&mut self, row: &Row) -> Result<Flow, RuntimeError> {
        match self.0.observe(row)? {
            Flow::Continue => self.1.observe(row),
            stop => Ok(stop),
        }
    }
}

/// An observer from a closure that decides: `Watch(|row| … Ok(Flow::Stop(…)))`.
pub struct Watch<F>(pub F);

impl<F: FnMut(&Row) -> Result<Flow, RuntimeError>> RunObserver for Watch<F> {
    fn observe(&mut self, row: &Row) -> Result<Flow, RuntimeError> {
        (self.0)(row)
    }
}

/// Ends a run at the first row after a termination signal arrived (see [`crate::signals`]),
/// before the observers after it see that row: a log then holds exactly the steps taken.
#[derive(Clone, Copy, Debug, Default)]
pub struct SignalStop;

impl RunObserver for SignalStop {
    fn observe(&mut self, _row: &Row) -> Result<Flow, RuntimeError> {
        Ok(match signals::received() {
            Some(sig) => Flow::Stop(Stop::Signal(sig)),
            None => Flow::Continue,
        })
    }
}

impl RunObserver for LogWriter {
    fn observe(&mut self, row: &Row) -> Result<Flow, RuntimeError> {
        self.write_row(row).map(|()| Flow::Continue)
    }
}

impl RunObserver for MetricsAccumulator {
    fn observe(&mut self, row: &Row) -> Result<Flow, RuntimeError> {
        self.push(row);
        Ok(Flow::Continue)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Counts rows and stops after `after` of them.
    struct StopAfter {
        seen: u64,
        after: u64,
    }

    impl RunObserver for StopAfter {
        fn observe(&mut self, _row: &Row) -> Result<Flow, RuntimeError> {
            self.seen += 1;
            Ok(if self.seen >= self.after {
                Flow::Stop(Stop::Halted)
            } else {
                Flow::Continue
            })
        }
    }

    #[test]
    fn a_pair_shows_the_second_only_what_the_first_lets_through() {
        let mut second = 0u64;
        let mut pair = (
            StopAfter { seen: 0, after: 3 },
            |_: &Row| -> Result<(), RuntimeError> {
                second += 1;
                Ok(())
            },
        );
        let row = Row::default();
        let flows: Vec<Flow> = (0..4).map(|_| pair.observe(&row).unwrap()).collect();
        assert_eq!(flows[..2], [Flow::Continue, Flow::Continue]);
        assert_eq!(flows[2], Flow::Stop(Stop::Halted));
        assert_eq!(second, 2);
    }

    #[test]
    fn an_observer_failure_is_an_error_not_a_stop() {
        let mut failing = |_: &Row| -> Result<(), RuntimeError> {
            Err(RuntimeError::io(
                "log",
                std::io::ErrorKind::StorageFull.into(),
            ))
        };
        assert!(failing.observe(&Row::default()).is_err());
    }
}
