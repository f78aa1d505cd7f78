//! The closed loop: a plant side and a controller side, stepped in process or across processes.
//!
//! `stewart simulate` runs `observe → compute → advance` in one process; `stewart deploy`
//! runs the same two sides in two processes, so a lockstep deployment logs the same bytes.

use crate::component::{Components, ControllerConfig, PlantParts, ReferenceTrajectory};
use crate::config::RunConfig;
use crate::messages::{CommandMsg, StateMsg};
use crate::metrics::MetricsAccumulator;
use crate::trajectory::{LogColumns, Row};
use crate::{ConfigError, RuntimeError};
use nalgebra::Vector6;
use stewart_dynamics::{Plant, Rk4, StewartPlatform};
use stewart_smc::{ControlCommand, Controller, PlatformState};

/// A run ready to go: both sides of the loop and the metrics accumulator of its config.
pub struct Run {
    /// The plant side (integrates the model, writes the log rows).
    pub plant: PlantSide,
    /// The controller side (state in, command out).
    pub controller: ControllerSide,
    /// An empty accumulator for the run's metrics and cost J.
    pub metrics: MetricsAccumulator,
}

impl Run {
    /// Builds a run of `cfg`: the one construction path of `simulate`, `experiment`, `tune`
    /// and the plant and controller processes.
    pub fn build(cfg: &RunConfig) -> Result<Run, RuntimeError> {
        Self::from_components(cfg, cfg.components()?)
    }

    /// Builds a run of `cfg` with another controller table in place of `[controller]`.
    pub fn with_controller(
        cfg: &RunConfig,
        controller: &dyn ControllerConfig,
    ) -> Result<Run, RuntimeError> {
        Self::from_components(cfg, cfg.components_with(controller)?)
    }

    /// Builds a run of `cfg` (plant, reference, disturbance) whose controller is built on the
    /// model of `nominal`'s `[plant]` (a Monte Carlo draw against its unperturbed config);
    /// `controller` replaces `[controller]` as in [`Run::with_controller`].
    pub fn with_nominal(
        cfg: &RunConfig,
        nominal: &RunConfig,
        controller: Option<&dyn ControllerConfig>,
    ) -> Result<Run, RuntimeError> {
        let controller = controller.unwrap_or(cfg.controller.as_ref());
        Self::from_components(cfg, cfg.components_with_nominal(nominal, controller)?)
    }

    fn from_components(cfg: &RunConfig, parts: Components) -> Result<Run, RuntimeError> {
        let metrics = cfg.metrics_accumulator(parts.plant.model.force_limit())?;
        let columns = LogColumns::new(parts.controller.diagnostics())
            .map_err(|m| ConfigError::new("controller", m))?;
        let mut plant = PlantSide::from_parts(cfg, parts.plant, parts.reference)?;
        plant.columns = columns;
        let controller =
            ControllerSide::from_parts(cfg, parts.controller, parts.controller_reference);
        Ok(Run {
            plant,
            controller,
            metrics,
        })
    }
}

/// The plant side of the loop: integrates the model and writes the authoritative log rows.
pub struct PlantSide {
    plant: Box<dyn Plant>,
    model: StewartPlatform,
    reference: Box<dyn ReferenceTrajectory>,
    rk4: Rk4,
    state: [f64; 12],
    k: u64,
    steps: u64,
    dt: f64,
    config_hash: u64,
    columns: LogColumns,
}

impl PlantSide {
    /// The plant side of a config.
    pub fn new(cfg: &RunConfig) -> Result<PlantSide, RuntimeError> {
        Ok(Run::build(cfg)?.plant)
    }

    /// The plant side from already built parts.
    pub fn from_parts(
        cfg: &RunConfig,
        plant: PlantParts,
        reference: Box<dyn ReferenceTrajectory>,
    ) -> Result<PlantSide, RuntimeError> {
        let mut state = [0.0; 12];
        state[..6].copy_from_slice(&cfg.simulation.initial_pose);
        state[6..].copy_from_slice(&cfg.simulation.initial_velocity);
        let rk4 = Rk4::new(12, cfg.simulation.substeps as usize)
            .map_err(|e| ConfigError::new("simulation.substeps", e.to_string()))?;
        Ok(PlantSide {
            rk4,
            plant: plant.plant,
            model: plant.model,
            reference,
            state,
            k: 0,
            steps: cfg.simulation.steps(),
            dt: cfg.simulation.dt,
            config_hash: cfg.hash(),
            columns: LogColumns::default(),
        })
    }

    /// The columns of this run's log (the controller's diagnostics among them).
    pub fn columns(&self) -> &LogColumns {
        &self.columns
    }

    /// Time of control step k: k·dt (not accumulated, so it does not drift).
    #[inline]
    fn time(&self) -> f64 {
        self.k as f64 * self.dt
    }

    /// The measured state at the current step k.
    pub fn observe(&self) -> Result<StateMsg, RuntimeError> {
        let t = self.time();
        let mut legs = [0.0; 6];
        self.plant
            .measure(t, &self.state, &mut legs)
            .map_err(|source| RuntimeError::Plant { t, source })?;
        let mut q = [0.0; 6];
        let mut qd = [0.0; 6];
        q.copy_from_slice(&self.state[..6]);
        qd.copy_from_slice(&self.state[6..]);
        Ok(StateMsg {
            seq: self.k,
            config_hash: self.config_hash,
            t,
            q,
            qd,
            legs,
        })
    }

    /// Logs row k with `cmd` and integrates over [t_k, t_k + dt) with `cmd.tau` held.
    pub fn advance(&mut self, cmd: &CommandMsg) -> Result<Row, RuntimeError> {
        let row = self.row(cmd)?;
        self.integrate(cmd)?;
        Ok(row)
    }

    /// Row k of the log: the state at t_k with the command `cmd` that answers it.
    pub fn row(&self, cmd: &CommandMsg) -> Result<Row, RuntimeError> {
        let obs = self.observe()?;
        let t = obs.t;
        let mut tau = [0.0; 6];
        self.plant.saturate(&cmd.tau, &mut tau);
        let r = self.reference.sample(t);
        let q = Vector6::from(obs.q);
        let qd = Vector6::from(obs.qd);
        Ok(Row {
            t,
            q: obs.q,
            qd: obs.qd,
            reference: r.q.into(),
            reference_d: r.qd.into(),
            reference_dd: r.qdd.into(),
            e: (r.q - q).into(),
            ed: (r.qd - qd).into(),
            diagnostics: cmd.diagnostics,
            tau_cmd: cmd.tau_cmd,
            tau,
            legs: obs.legs,
            disturbance: self.model.disturbance().wrench(t).into(),
        })
    }

    /// Integrates from t_k to t_{k+1} with `cmd.tau` held; on error the state stays at t_k.
    pub fn integrate(&mut self, cmd: &CommandMsg) -> Result<(), RuntimeError> {
        let t = self.time();
        self.rk4
            .step(self.plant.as_ref(), t, self.dt, &mut self.state, &cmd.tau)
            .map_err(|source| RuntimeError::Plant { t, source })?;
        self.k += 1;
        Ok(())
    }

    /// True once all steps of the run have been taken.
    pub fn done(&self) -> bool {
        self.k >= self.steps
    }

    /// Number of control steps of the run.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Steps taken so far.
    pub fn step_index(&self) -> u64 {
        self.k
    }

    /// Control period, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The plant's force limit, N.
    pub fn force_limit(&self) -> f64 {
        self.model.force_limit()
    }

    /// The hash of the config this side was built from.
    pub fn config_hash(&self) -> u64 {
        self.config_hash
    }
}

/// The controller side of the loop: state in, command with diagnostics out.
pub struct ControllerSide {
    controller: Box<dyn Controller>,
    reference: Box<dyn ReferenceTrajectory>,
    config_hash: u64,
    command: ControlCommand,
}

impl ControllerSide {
    /// The controller side of a config.
    pub fn new(cfg: &RunConfig) -> Result<ControllerSide, RuntimeError> {
        Ok(Run::build(cfg)?.controller)
    }

    /// The controller side from an already built controller (e.g. one being tuned).
    pub fn from_parts(
        cfg: &RunConfig,
        controller: Box<dyn Controller>,
        reference: Box<dyn ReferenceTrajectory>,
    ) -> ControllerSide {
        ControllerSide {
            controller,
            reference,
            config_hash: cfg.hash(),
            command: ControlCommand::default(),
        }
    }

    /// The command for a state; refuses a state from a plant with another config.
    pub fn compute(&mut self, state: &StateMsg) -> Result<CommandMsg, RuntimeError> {
        if state.config_hash != self.config_hash {
            return Err(RuntimeError::ConfigMismatch {
                plant: state.config_hash,
                controller: self.config_hash,
            });
        }
        let t = state.t;
        let reference = self.reference.sample(t);
        let ps = PlatformState {
            q: Vector6::from(state.q),
            qd: Vector6::from(state.qd),
        };
        self.controller
            .step(t, &ps, &reference, &mut self.command)
            .map_err(|source| RuntimeError::Controller { t, source })?;
        let c = &self.command;
        Ok(CommandMsg {
            seq: state.seq,
            config_hash: self.config_hash,
            t,
            tau: c.tau.into(),
            tau_cmd: c.tau_cmd.into(),
            diagnostics: c.diagnostics,
        })
    }
}

/// How a run ended.
#[derive(Debug)]
pub struct RunOutcome {
    /// Rows produced (= steps taken).
    pub rows: u64,
    /// Steps the config asked for.
    pub steps: u64,
    /// The error that stopped the run early, if any.
    pub error: Option<RuntimeError>,
}

impl RunOutcome {
    /// True when every step ran.
    pub fn complete(&self) -> bool {
        self.error.is_none() && self.rows == self.steps
    }
}

/// Runs the closed loop in process, handing each row to `sink` as it is produced.
///
/// A failure mid-run stops the loop; the rows already handed out stay valid and the
/// outcome carries the error (so logs can be flushed and marked partial).
pub fn run_loop(
    plant: &mut PlantSide,
    controller: &mut ControllerSide,
    mut sink: impl FnMut(&Row) -> Result<(), RuntimeError>,
) -> RunOutcome {
    let mut rows = 0;
    let steps = plant.steps();
    while !plant.done() {
        // The row goes to the sink before integrating, so a plant failure keeps it.
        let step = plant
            .observe()
            .and_then(|s| controller.compute(&s))
            .and_then(|c| {
                sink(&plant.row(&c)?)?;
                plant.integrate(&c)
            });
        if let Err(e) = step {
            return RunOutcome {
                rows,
                steps,
                error: Some(e),
            };
        }
        rows += 1;
    }
    RunOutcome {
        rows,
        steps,
        error: None,
    }
}
