//! Config, closed-loop simulation, experiments, plots and iceoryx2 processes.
