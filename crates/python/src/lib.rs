//! The native module `stewart._stewart` of the Python package `stewart` (SPEC §14): a thin
//! binding over the crates. It converts types and maps errors to exception classes; the
//! runs, experiments, fuzzy systems and kinematics are the crates' own code, so its results
//! equal the command line's.

mod arrays;
mod config;
mod controller;
mod distributed;
mod errors;
mod experiment;
mod fis;
mod kinematics;
mod model;
mod record;
mod run;
mod tune;

use pyo3::prelude::*;

#[pymodule]
fn _stewart(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<config::Config>()?;
    m.add_class::<run::PyRun>()?;
    m.add_class::<fis::Fis>()?;
    m.add_class::<model::Model>()?;
    m.add_class::<distributed::MonteCarloJob>()?;
    m.add_class::<distributed::MonteCarloOutput>()?;
    m.add_class::<distributed::TuneJob>()?;
    m.add("ConfigError", py.get_type::<errors::ConfigError>())?;
    m.add("FisError", py.get_type::<errors::FisError>())?;
    m.add("SimulationError", py.get_type::<errors::SimulationError>())?;
    m.add_function(wrap_pyfunction!(run::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run::_run_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::_experiment, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::draw, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics::ik, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics::fk, m)?)?;
    m.add_function(wrap_pyfunction!(tune::tune, m)?)?;
    m.add_function(wrap_pyfunction!(record::_recording, m)?)?;
    m.add_function(wrap_pyfunction!(record::_record_mcap, m)?)?;
    m.add_function(wrap_pyfunction!(record::_record_check, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
