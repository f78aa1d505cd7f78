//! The deployment settings a process runs with: the config's `[runtime]` table with the
//! command-line overrides applied (a flag wins over the config).

use super::errors::IpcError;
use super::transport::{ServiceNames, WaitMode};
use std::time::Duration;
use stewart_config::config::{Clock, Fallback, Mode, Restart, RunConfig, Wait};

/// Command-line overrides of `[runtime]`; `None` keeps the config's value.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// `--mode`.
    pub mode: Option<Mode>,
    /// `--wait`.
    pub wait: Option<Wait>,
    /// `--clock` (plant and deploy).
    pub clock: Option<Clock>,
    /// `--instance`.
    pub instance: Option<String>,
    /// `--priority`: SCHED_FIFO priority of plant and controller (not a config key).
    pub priority: Option<i32>,
    /// `--cpu`: the CPU of this process (plant or controller), or for deploy the plant's and
    /// the controller's (not a config key).
    pub cpu: Option<usize>,
    /// deploy's `--cpu P,C`: the controller's CPU.
    pub controller_cpu: Option<usize>,
    /// `--duration` (or `deploy --soak`): `[simulation] duration` replaced, s; deploy hands it
    /// to the plant and the built-in controller (the caller loads the config with it).
    pub duration: Option<f64>,
}

/// Everything a plant, controller or deploy process needs to know about the deployment.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Lockstep or realtime.
    pub mode: Mode,
    /// Event, spin or hybrid wake-ups.
    pub wait: WaitMode,
    /// The realtime plant's clock between ticks.
    pub clock: Clock,
    /// Service names of the instance.
    pub names: ServiceNames,
    /// Realtime: age after which the fallback applies.
    pub command_timeout: Duration,
    /// Realtime: what applies after the timeout.
    pub fallback: Fallback,
    /// Controller restart policy of deploy.
    pub restart: Restart,
    /// Most controller restarts deploy makes.
    pub max_restarts: u32,
    /// SCHED_FIFO priority of plant and controller, if asked for.
    pub priority: Option<i32>,
    /// The CPU this process (or, for deploy, the plant) is pinned to, if asked for.
    pub cpu: Option<usize>,
    /// deploy: the CPU the controller is pinned to, if asked for.
    pub controller_cpu: Option<usize>,
    /// The duration override the config was loaded with, if any.
    pub duration: Option<f64>,
}

impl Settings {
    /// The settings of `cfg` with `overrides` applied.
    pub fn resolve(cfg: &RunConfig, overrides: &Overrides) -> Result<Self, IpcError> {
        let rt = &cfg.runtime;
        let instance = overrides.instance.as_deref().unwrap_or(&rt.instance);
        let wait = match overrides.wait.unwrap_or(rt.wait) {
            Wait::Event => WaitMode::Event,
            Wait::Spin => WaitMode::Spin,
            Wait::Hybrid => WaitMode::Hybrid,
        };
        Ok(Self {
            mode: overrides.mode.unwrap_or(rt.mode),
            wait,
            clock: overrides.clock.unwrap_or(rt.clock),
            names: ServiceNames::new(instance)?,
            command_timeout: stewart_config::input::seconds(
                rt.command_timeout,
                "runtime.command_timeout",
            )
            .map_err(stewart_sim::RuntimeError::from)?,
            fallback: rt.fallback,
            restart: rt.restart,
            max_restarts: rt.max_restarts,
            priority: overrides.priority,
            cpu: overrides.cpu,
            controller_cpu: overrides.controller_cpu,
            duration: overrides.duration,
        })
    }

    /// The `--mode` word of the mode.
    pub fn mode_name(&self) -> &'static str {
        match self.mode {
            Mode::Lockstep => "lockstep",
            Mode::Realtime => "realtime",
        }
    }

    /// The `--clock` word of the plant's clock.
    pub fn clock_name(&self) -> &'static str {
        match self.clock {
            Clock::Sleep => "sleep",
            Clock::Spin => "spin",
        }
    }

    /// The `--wait` word of the wait mode.
    pub fn wait_name(&self) -> &'static str {
        match self.wait {
            WaitMode::Event => "event",
            WaitMode::Spin => "spin",
            WaitMode::Hybrid => "hybrid",
        }
    }
}
