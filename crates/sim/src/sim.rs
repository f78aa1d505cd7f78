//! The closed loop: a plant side and a controller side, stepped in process or across processes.
//!
//! `stewart simulate` runs `observe → compute → advance` in one process; `stewart deploy`
//! runs the same two sides in two processes, so a lockstep deployment logs the same bytes.

use crate::messages::{CommandMsg, StateMsg};
use crate::metrics::{MetricsAccumulator, RunMetrics};
use crate::observer::{Flow, RunObserver, Stop};
use crate::trajectory::Trajectory;
use crate::trajectory::{HardwareColumns, LogColumns, Row};
use crate::{ConfigError, RuntimeError};
use nalgebra::Vector6;
use std::path::PathBuf;
use stewart_config::component::{Components, ControllerConfig, PlantParts, ReferenceTrajectory};
use stewart_config::config::RunConfig;
use stewart_dynamics::{
    ActuatedPlatform, ActuatorError, DynamicsError, Plant, Rk4, Sensor, StewartPlatform,
    holding_forces,
};
use stewart_kinematics::{EstimatorConfig, Geometry, StateEstimator};
use stewart_smc::{Check, ControlCommand, Controller, PlatformState, SafetySupervisor};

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
        let metrics = MetricsAccumulator::for_run(cfg, parts.plant.model.force_limit())?;
        let columns = LogColumns::new(parts.controller.diagnostics())
            .map_err(|m| ConfigError::new("controller", m))?;
        let mut plant = PlantSide::from_parts(cfg, parts.plant, parts.reference, parts.sensor)?;
        plant.set_diagnostics(columns);
        let mut controller =
            ControllerSide::from_parts(cfg, parts.controller, parts.controller_reference);
        if cfg.sensor.kind() == "leg_encoders" {
            controller = controller.with_estimator(
                cfg,
                parts.estimator_geometry,
                parts.estimator_offsets,
            )?;
        }
        if let Some(supervisor) = parts.safety {
            controller = controller.with_safety(supervisor);
        }
        Ok(Run {
            plant,
            controller,
            metrics,
        })
    }
}

/// The plant side of the loop: integrates the model and writes the authoritative log rows.
///
/// It owns the hardware of SPEC §9: the actuators and friction are part of the plant model,
/// the transport delay is a ring of the last N commands, and the sensor reads the state once
/// per control step (the reading is cached, so the state message and the log row of a step
/// see the same draw).
pub struct PlantSide {
    plant: Box<dyn Plant>,
    actuated: Option<ActuatedPlatform>,
    model: StewartPlatform,
    reference: Box<dyn ReferenceTrajectory>,
    rk4: Rk4,
    state: Vec<f64>,
    delay: DelayLine,
    sensor: Sensor,
    /// The sensor's reading of step `sensed`, and the true leg lengths then.
    measured: StateMsg,
    true_legs: [f64; 6],
    sensed: Option<u64>,
    k: u64,
    steps: u64,
    dt: f64,
    config_hash: u64,
    columns: LogColumns,
}

/// The commands of the last N steps (SPEC §9 transport delay): the one computed N steps
/// earlier is applied; the static holding forces fill the first N periods.
struct DelayLine {
    ring: Vec<[f64; 6]>,
    head: usize,
}

impl DelayLine {
    fn new(steps: usize, hold: [f64; 6]) -> Self {
        Self {
            ring: vec![hold; steps],
            head: 0,
        }
    }

    /// The command the actuators receive now for the newest command `cmd`.
    #[inline]
    fn applied<'a>(&'a self, cmd: &'a [f64; 6]) -> &'a [f64; 6] {
        self.ring.get(self.head).unwrap_or(cmd)
    }

    /// Stores `cmd` and moves on one step.
    #[inline]
    fn push(&mut self, cmd: &[f64; 6]) {
        if let Some(slot) = self.ring.get_mut(self.head) {
            *slot = *cmd;
            self.head = (self.head + 1) % self.ring.len();
        }
    }
}

/// Refuses a run that starts with a leg outside its stroke (`simulation.initial_pose`).
fn check_initial_stroke(plant: &ActuatedPlatform, q0: &Vector6<f64>) -> Result<(), ConfigError> {
    let Some(stroke) = plant.stroke() else {
        return Ok(());
    };
    let lengths =
        plant.body().geometry().leg_lengths(q0).map_err(|e| {
            ConfigError::new("simulation.initial_pose", format!("no legs there: {e}"))
        })?;
    let (window, offsets) = (stroke.window(), stroke.leg_offsets());
    match (0..6).find(|&i| !window.contains(lengths[i] + offsets[i])) {
        None => Ok(()),
        Some(i) => Err(ConfigError::new(
            "simulation.initial_pose",
            format!(
                "leg {} is {} m long there, outside plant.stroke [{}, {}] m",
                i + 1,
                lengths[i] + offsets[i],
                window.min,
                window.max
            ),
        )),
    }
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
        sensor: Sensor,
    ) -> Result<PlantSide, RuntimeError> {
        let n = plant.plant.state_dim();
        let q0 = Vector6::from(cfg.simulation.initial_pose);
        let qd0 = Vector6::from(cfg.simulation.initial_velocity);
        let mut state = vec![0.0; n];
        let hw = &plant.hardware;
        let hold_error = |e: ActuatorError| {
            ConfigError::new(
                "simulation.initial_pose",
                format!("the actuators cannot start from it: {e}"),
            )
        };
        match &hw.actuated {
            Some(a) => a.initial_state(&q0, &qd0, &mut state).map_err(hold_error)?,
            None => {
                state[..6].copy_from_slice(q0.as_slice());
                state[6..12].copy_from_slice(qd0.as_slice());
            }
        }
        let hold = if hw.delay_steps > 0 {
            holding_forces(&plant.model, &q0)
                .map_err(hold_error)?
                .into()
        } else {
            [0.0; 6]
        };
        if let Some(a) = &hw.actuated {
            check_initial_stroke(a, &q0)?;
        }
        let rk4 = Rk4::new(n, cfg.simulation.substeps as usize)
            .map_err(|e| ConfigError::new("simulation.substeps", e.to_string()))?;
        let hardware_columns = HardwareColumns {
            force: hw.actuator_model,
            estimate: !sensor.is_ideal(),
            encoders: sensor.measures_legs(),
            stop: hw
                .actuated
                .as_ref()
                .and_then(ActuatedPlatform::stroke)
                .is_some_and(|s| s.is_spring()),
        };
        Ok(PlantSide {
            rk4,
            plant: plant.plant,
            actuated: plant.hardware.actuated.clone(),
            model: plant.model,
            reference,
            state,
            delay: DelayLine::new(plant.hardware.delay_steps, hold),
            sensor,
            measured: StateMsg::default(),
            true_legs: [0.0; 6],
            sensed: None,
            k: 0,
            steps: cfg.simulation.steps(),
            dt: cfg.simulation.dt,
            config_hash: cfg.handshake_hash(),
            columns: LogColumns::default().with_hardware(hardware_columns),
        })
    }

    /// The columns of this run's log (the controller's diagnostics among them).
    pub fn columns(&self) -> &LogColumns {
        &self.columns
    }

    /// Sets the controller's diagnostic columns, keeping the SPEC §9 column groups.
    fn set_diagnostics(&mut self, columns: LogColumns) {
        self.columns = columns.with_hardware(self.columns.hardware());
    }

    /// Time of control step k: k·dt (not accumulated, so it does not drift).
    #[inline]
    fn time(&self) -> f64 {
        self.k as f64 * self.dt
    }

    /// Reads the sensor at step k, once: later calls of the same step return the same reading.
    ///
    /// With a failing end stop, a state with a leg outside its stroke ends the run here, at
    /// the first step it is outside ([`RuntimeError::EndStop`]).
    fn sense(&mut self) -> Result<(), RuntimeError> {
        if self.sensed == Some(self.k) {
            return Ok(());
        }
        let t = self.time();
        if let Some(a) = &self.actuated {
            a.check_end_stops(t, &self.state)
                .map_err(|source| match source {
                    DynamicsError::EndStop { .. } => RuntimeError::EndStop { t, source },
                    source => RuntimeError::Plant { t, source },
                })?;
        }
        let mut legs = [0.0; 6];
        self.plant
            .measure(t, &self.state, &mut legs)
            .map_err(|source| RuntimeError::Plant { t, source })?;
        let mut q = [0.0; 6];
        let mut qd = [0.0; 6];
        q.copy_from_slice(&self.state[..6]);
        qd.copy_from_slice(&self.state[6..12]);
        let mut msg = StateMsg {
            seq: self.k,
            config_hash: self.config_hash,
            t,
            q,
            qd,
            legs,
        };
        match &mut self.sensor {
            Sensor::Ideal => {}
            Sensor::NoisyState(s) => {
                s.read(&q, &qd, &mut msg.q, &mut msg.qd);
                msg.legs = [f64::NAN; 6];
            }
            Sensor::LegEncoders(s) => {
                s.read(&legs, &mut msg.legs);
                msg.q = [f64::NAN; 6];
                msg.qd = [f64::NAN; 6];
            }
        }
        self.measured = msg;
        self.true_legs = legs;
        self.sensed = Some(self.k);
        Ok(())
    }

    /// What the sensor gives at the current step k (read once per step).
    pub fn observe(&mut self) -> Result<StateMsg, RuntimeError> {
        self.sense()?;
        Ok(self.measured)
    }

    /// Logs row k with `cmd` and integrates over [t_k, t_k + dt) with `cmd.tau` held.
    pub fn advance(&mut self, cmd: &CommandMsg) -> Result<Row, RuntimeError> {
        let row = self.row(cmd)?;
        self.integrate(cmd)?;
        Ok(row)
    }

    /// Row k of the log: the true state at t_k with the command `cmd` that answers it.
    pub fn row(&mut self, cmd: &CommandMsg) -> Result<Row, RuntimeError> {
        self.sense()?;
        let t = self.time();
        let mut q = [0.0; 6];
        let mut qd = [0.0; 6];
        q.copy_from_slice(&self.state[..6]);
        qd.copy_from_slice(&self.state[6..12]);
        let applied = self.delay.applied(&cmd.tau);
        let mut tau = [0.0; 6];
        self.plant.saturate(applied, &mut tau);
        let mut force = [0.0; 6];
        let mut stop = [0.0; 6];
        let hw = self.columns.hardware();
        if let Some(a) = &self.actuated {
            a.actuator_forces(&self.state, applied, &mut force)
                .map_err(|source| RuntimeError::Plant { t, source })?;
            if hw.stop {
                a.stop_forces(&self.state, &mut stop)
                    .map_err(|source| RuntimeError::Plant { t, source })?;
            }
        }
        let r = self.reference.sample(t);
        let (qv, qdv) = (Vector6::from(q), Vector6::from(qd));
        // Groups the log does not have stay zero (a row compares equal to itself).
        let pick = |on: bool, v: &[f64; 6]| if on { *v } else { [0.0; 6] };
        Ok(Row {
            t,
            q,
            qd,
            reference: r.q.into(),
            reference_d: r.qd.into(),
            reference_dd: r.qdd.into(),
            e: (r.q - qv).into(),
            ed: (r.qd - qdv).into(),
            diagnostics: cmd.diagnostics,
            tau_cmd: cmd.tau_cmd,
            tau,
            legs: self.true_legs,
            disturbance: self.model.disturbance().wrench(t).into(),
            force: pick(hw.force, &force),
            qhat: pick(hw.estimate, &cmd.qhat),
            qdhat: pick(hw.estimate, &cmd.qdhat),
            lmeas: pick(hw.encoders, &self.measured.legs),
            stop,
        })
    }

    /// Integrates from t_k to t_{k+1} with the applied command held (`cmd.tau`, or with a
    /// delay the one of N steps earlier); on error the state stays at t_k.
    pub fn integrate(&mut self, cmd: &CommandMsg) -> Result<(), RuntimeError> {
        let t = self.time();
        let applied = *self.delay.applied(&cmd.tau);
        self.rk4
            .step(self.plant.as_ref(), t, self.dt, &mut self.state, &applied)
            .map_err(|source| RuntimeError::Plant { t, source })?;
        self.delay.push(&cmd.tau);
        self.k += 1;
        Ok(())
    }

    /// The true pose q at the current step, m and rad (what the plant process's safety
    /// supervisor watches in realtime).
    pub fn true_pose(&self) -> Vector6<f64> {
        Vector6::from_column_slice(&self.state[..6])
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

/// How the controller side turns a state message into the state its law uses.
enum Sensing {
    /// The message's q, q̇ are the true state.
    Truth,
    /// The message's q, q̇ are noisy measurements, used as they are (and logged as q̂).
    Noisy,
    /// The message carries leg readings; the estimator gives q̂, q̂̇ (with the seq of the
    /// last state it took, so that a skipped state lengthens the difference's interval).
    Encoders(Box<StateEstimator>, Option<u64>),
}

/// The controller side of the loop: state in, command with diagnostics out.
///
/// With `[controller.safety]` a supervisor checks the state the controller acts on before
/// the law runs: at the first step outside the workspace the command is the holding forces
/// of the last safe pose, and the next call ends the run ([`RuntimeError::SafetyStop`]).
pub struct ControllerSide {
    controller: Box<dyn Controller>,
    reference: Box<dyn ReferenceTrajectory>,
    config_hash: u64,
    command: ControlCommand,
    sensing: Sensing,
    safety: Option<SafetySupervisor>,
}

impl ControllerSide {
    /// The controller side of a config.
    pub fn new(cfg: &RunConfig) -> Result<ControllerSide, RuntimeError> {
        Ok(Run::build(cfg)?.controller)
    }

    /// The controller side from an already built controller (e.g. one being tuned); with
    /// the ideal sensor (see [`ControllerSide::with_estimator`] for encoders).
    pub fn from_parts(
        cfg: &RunConfig,
        controller: Box<dyn Controller>,
        reference: Box<dyn ReferenceTrajectory>,
    ) -> ControllerSide {
        let sensing = match cfg.sensor.kind() {
            "noisy_state" => Sensing::Noisy,
            _ => Sensing::Truth,
        };
        ControllerSide {
            controller,
            reference,
            config_hash: cfg.handshake_hash(),
            command: ControlCommand::default(),
            sensing,
            safety: None,
        }
    }

    /// The same side with a workspace supervisor (SPEC §13 `[controller.safety]`).
    pub fn with_safety(mut self, supervisor: SafetySupervisor) -> ControllerSide {
        self.safety = Some(supervisor);
        self
    }

    /// The workspace supervisor, if any.
    pub fn safety(&self) -> Option<&SafetySupervisor> {
        self.safety.as_ref()
    }

    /// The same side estimating the state from leg readings: warm-started FK of the
    /// readings less `offsets` on `geometry` (the controller's model), and the filtered
    /// backward difference of `[sensor] velocity_filter_hz`, from the run's initial state.
    pub fn with_estimator(
        mut self,
        cfg: &RunConfig,
        geometry: Geometry,
        offsets: [f64; 6],
    ) -> Result<ControllerSide, ConfigError> {
        let sim = &cfg.simulation;
        let mut config = EstimatorConfig::new(sim.dt, Vector6::from(sim.initial_pose));
        config.leg_offsets = offsets;
        config.initial_velocity = Vector6::from(sim.initial_velocity);
        config.velocity_filter_hz = cfg.sensor.velocity_filter_hz();
        config.accept_residual = cfg.sensor.accept_residual()?;
        let estimator = StateEstimator::new(geometry, config)
            .map_err(|e| ConfigError::new(e.key().unwrap_or("sensor"), e.to_string()))?;
        self.sensing = Sensing::Encoders(Box::new(estimator), None);
        Ok(self)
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
        let (ps, estimate) = match &mut self.sensing {
            Sensing::Truth => (
                PlatformState {
                    q: Vector6::from(state.q),
                    qd: Vector6::from(state.qd),
                },
                false,
            ),
            Sensing::Noisy => (
                PlatformState {
                    q: Vector6::from(state.q),
                    qd: Vector6::from(state.qd),
                },
                true,
            ),
            Sensing::Encoders(est, last) => {
                let (q, qd) = match *last {
                    // A controller that joins a run under way (a restarted process) has no
                    // estimate to warm-start from: it seeds one from the first state it gets.
                    None if state.seq > 0 => {
                        let guess = est.config().initial_pose;
                        est.restart(&state.legs, &guess, &Vector6::zeros())
                    }
                    // In lockstep and in-process every state follows the previous one; a
                    // realtime controller may skip some.
                    _ => {
                        let periods = last.map_or(1, |l| state.seq.saturating_sub(l).max(1));
                        est.step_after(&state.legs, periods)
                    }
                }
                .map_err(|source| RuntimeError::Estimator { t, source })?;
                *last = Some(state.seq);
                (PlatformState { q, qd }, true)
            }
        };
        let held = match &mut self.safety {
            None => false,
            Some(supervisor) => match supervisor.check(t, &ps.q) {
                Ok(Check::Safe) => false,
                Ok(Check::Tripped(hold)) => {
                    // Without holding forces (a singular last safe pose) the last command holds.
                    let tau_cmd = hold.unwrap_or(self.command.tau_cmd);
                    let limit = supervisor.force_limit();
                    self.command.tau_cmd = tau_cmd;
                    self.command.tau = tau_cmd.map(|f| f.clamp(-limit, limit));
                    true
                }
                Err(stop) => return Err(RuntimeError::SafetyStop(stop)),
            },
        };
        if !held {
            self.controller
                .step(t, &ps, &reference, &mut self.command)
                .map_err(|source| RuntimeError::Controller { t, source })?;
        }
        let c = &self.command;
        let (qhat, qdhat) = if estimate {
            (ps.q.into(), ps.qd.into())
        } else {
            ([f64::NAN; 6], [f64::NAN; 6])
        };
        Ok(CommandMsg {
            seq: state.seq,
            config_hash: self.config_hash,
            t,
            tau: c.tau.into(),
            tau_cmd: c.tau_cmd.into(),
            diagnostics: c.diagnostics,
            qhat,
            qdhat,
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
    /// The error that stopped the run early, if any (a component's or an observer's).
    pub error: Option<RuntimeError>,
    /// The observer that ended the run early, and why, if one did.
    pub stopped: Option<Stop>,
}

impl RunOutcome {
    /// True when every step ran.
    pub fn complete(&self) -> bool {
        self.error.is_none() && self.stopped.is_none() && self.rows == self.steps
    }
}

/// Runs the closed loop in process, handing each row to `sink`, which never stops the run
/// (see [`run_observed`] for observers that may).
pub fn run_loop(
    plant: &mut PlantSide,
    controller: &mut ControllerSide,
    sink: impl FnMut(&Row) -> Result<(), RuntimeError>,
) -> RunOutcome {
    run_observed(plant, controller, sink)
}

/// Runs the closed loop in process, handing each row to `observer` as it is produced.
///
/// A failure mid-run stops the loop; the rows already handed out stay valid and the
/// outcome carries the error (so logs can be flushed and marked partial). An observer that
/// answers [`Flow::Stop`] ends the run at that row, which counts as not taken (it is not
/// integrated): the outcome's `rows` are the rows the observer let through.
pub fn run_observed(
    plant: &mut PlantSide,
    controller: &mut ControllerSide,
    mut observer: impl RunObserver,
) -> RunOutcome {
    let mut rows = 0;
    let steps = plant.steps();
    let end = |rows, error, stopped| RunOutcome {
        rows,
        steps,
        error,
        stopped,
    };
    while !plant.done() {
        // The row goes to the observer before integrating, so a plant failure keeps it.
        let step = plant
            .observe()
            .and_then(|s| controller.compute(&s))
            .and_then(|c| {
                let flow = observer.observe(&plant.row(&c)?)?;
                if flow == Flow::Continue {
                    plant.integrate(&c)?;
                }
                Ok(flow)
            });
        match step {
            Err(e) => return end(rows, Some(e), None),
            Ok(Flow::Stop(why)) => return end(rows, None, Some(why)),
            Ok(Flow::Continue) => rows += 1,
        }
    }
    end(rows, None, None)
}

/// The result of one run.
#[derive(Debug)]
pub struct RunResult {
    /// The rows of the run (all of them, also of a partial run).
    pub trajectory: Trajectory,
    /// Its metrics (`complete` is false for a partial run).
    pub metrics: RunMetrics,
    /// Why the run stopped early, if it did.
    pub error: Option<String>,
    /// The log file.
    pub log: PathBuf,
    /// The signal that stopped the run (or kept it from starting), if one did.
    pub interrupted: Option<i32>,
    /// False for a run of an interrupted experiment that never started (no rows).
    pub started: bool,
}

impl Run {
    /// Builds a run of `cfg` whose controller is `make`'s, built on the plant's rigid-body
    /// model, in place of `[controller]` (a controller written elsewhere, e.g. in Python);
    /// the sensor and its estimator are the config's, as for any controller.
    pub fn with_built_controller(
        cfg: &RunConfig,
        make: impl FnOnce(&StewartPlatform) -> Box<dyn Controller>,
    ) -> Result<Run, RuntimeError> {
        let mut parts = cfg.components()?;
        parts.controller = make(&parts.plant.model);
        Self::from_components(cfg, parts)
    }
}

/// A run done in memory: the rows the log keeps, the metrics and how it ended.
#[derive(Debug)]
pub struct MemoryRun {
    /// The rows `trajectory.csv` would hold (every `[log] every`-th), with their columns.
    pub trajectory: Trajectory,
    /// The metrics of every row (`complete` false for a run that stopped early).
    pub metrics: RunMetrics,
    /// Why the run stopped early, if it did (the message `PARTIAL` gives).
    pub error: Option<String>,
    /// Steps taken.
    pub rows: u64,
    /// Steps the config asked for.
    pub steps: u64,
}

/// Runs a built run to its end in memory: every row goes to the metrics, every
/// `keep_every`-th is kept (as the log of `stewart simulate` keeps them); `None` keeps none.
///
/// `watch` sees each row first; a [`Flow::Stop`] it gives ends the run there, as a run that
/// stopped early (e.g. an interrupt from the caller), whose `error` is the stop's reason.
pub fn run_in_memory(run: Run, keep_every: Option<u64>, watch: impl RunObserver) -> MemoryRun {
    let Run {
        mut plant,
        mut controller,
        metrics: mut acc,
    } = run;
    let every = keep_every.map(|n| n.max(1));
    let mut trajectory = Trajectory {
        columns: plant.columns().clone(),
        rows: Vec::with_capacity(every.map_or(0, |n| plant.steps().div_ceil(n)) as usize),
    };
    let mut k = 0u64;
    let keep = |row: &Row| -> Result<(), RuntimeError> {
        acc.push(row);
        if every.is_some_and(|n| k % n == 0) {
            trajectory.rows.push(*row);
        }
        k += 1;
        Ok(())
    };
    let outcome = run_observed(&mut plant, &mut controller, (watch, keep));
    let error = match (outcome.error, outcome.stopped) {
        (Some(e), _) => Some(e.to_string()),
        (None, Some(stop)) => Some(stop.to_string()),
        (None, None) => None,
    };
    if error.is_some() {
        acc.mark_incomplete();
    }
    MemoryRun {
        trajectory,
        metrics: acc.finish(),
        error,
        rows: outcome.rows,
        steps: outcome.steps,
    }
}
