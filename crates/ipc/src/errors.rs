//! Errors of the plant, controller and deploy processes.

use std::path::PathBuf;

/// What can go wrong while running plant and controller as processes (SPEC §7).
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    /// An iceoryx2 call failed.
    #[error("iceoryx2: {context}: {message}")]
    Iceoryx {
        /// What was being done.
        context: String,
        /// The iceoryx2 error, as iceoryx2 describes it.
        message: String,
    },
    /// The instance name cannot be part of an iceoryx2 service name.
    #[error("instance name {instance:?} is invalid: use 1-64 characters of [A-Za-z0-9_-]")]
    BadInstance {
        /// The rejected instance name.
        instance: String,
    },
    /// Plant and controller were started from different configs.
    #[error(
        "config mismatch on instance {instance:?}: the plant runs config hash {plant:#018x}, \
         the controller {controller:#018x}; start both from the same config file"
    )]
    ConfigMismatch {
        /// Instance name.
        instance: String,
        /// Hash carried by the plant's state.
        plant: u64,
        /// Hash of the controller's config.
        controller: u64,
    },
    /// No plant published state within the start-up timeout.
    #[error(
        "no plant on service {service:?} after {timeout_s} s (start `stewart plant` with the same config and instance)"
    )]
    NoPlant {
        /// The state service waited on.
        service: String,
        /// Seconds waited.
        timeout_s: f64,
    },
    /// The plant went away before finishing the run.
    #[error("the plant on service {service:?} disappeared at step {last_seq} (killed or crashed)")]
    PlantLost {
        /// The state service.
        service: String,
        /// Last step received from it.
        last_seq: u64,
    },
    /// No controller answered within the timeout.
    #[error(
        "no command for step {seq} on service {service:?} within {timeout_s} s (is `stewart controller` running with the same instance?)"
    )]
    NoController {
        /// The command service waited on.
        service: String,
        /// Step waiting for a command.
        seq: u64,
        /// Seconds waited.
        timeout_s: f64,
    },
    /// Another live deployment already uses the instance.
    #[error("instance {instance:?} is in use by a running {role} (pick another with --instance)")]
    InstanceBusy {
        /// Instance name.
        instance: String,
        /// Which side is already there.
        role: &'static str,
    },
    /// A child process could not be started or waited on.
    #[error("process {what}: {source}")]
    Process {
        /// What was being done.
        what: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// SCHED_FIFO could not be set.
    #[error(
        "cannot run at SCHED_FIFO priority {priority} (needs root or CAP_SYS_NICE; drop --priority): {source}"
    )]
    Priority {
        /// The priority asked for.
        priority: i32,
        /// The OS error.
        source: std::io::Error,
    },
    /// `--cpu` names a CPU this process may not run on, or pinning failed.
    #[error(
        "cannot pin to CPU {cpu} (--cpu {cpu}; allowed: {}){}",
        list(allowed),
        cause(source)
    )]
    Cpu {
        /// The CPU asked for.
        cpu: usize,
        /// The CPUs of the process's affinity mask.
        allowed: Vec<usize>,
        /// The OS error, if the kernel refused.
        source: Option<std::io::Error>,
    },
    /// A log file could not be written.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The realtime plant's statistics beside its log do not read back.
    #[error(transparent)]
    Stats(#[from] crate::stats::StatsFileError),
    /// The simulation side failed (config, model, controller).
    #[error(transparent)]
    Runtime(#[from] stewart_sim::RuntimeError),
}

impl IpcError {
    /// Wraps an iceoryx2 error with what was being done.
    pub(crate) fn iox(context: impl Into<String>, err: impl std::fmt::Debug) -> Self {
        IpcError::Iceoryx {
            context: context.into(),
            message: format!("{err:?}"),
        }
    }
}

/// `0, 1, 2` (or `none`).
fn list(cpus: &[usize]) -> String {
    if cpus.is_empty() {
        return "none".to_string();
    }
    cpus.iter()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// `: <error>` or nothing.
fn cause(source: &Option<std::io::Error>) -> String {
    source
        .as_ref()
        .map(|e| format!(": {e}"))
        .unwrap_or_default()
}
