//! `stewart controller`: the controller as a process. It answers each state from the plant
//! with a command and its diagnostics, until the plant finishes or goes away (SPEC §7).

use super::deadline::Phase;
use super::errors::IpcError;
use super::priority::apply_scheduling;
use super::settings::Settings;
use super::signals;
use super::transport::{Link, cleanup_dead_nodes, create_node, has_live_publisher};
use std::time::{Duration, Instant};
use stewart_config::config::{Mode, RunConfig};
use stewart_sim::RuntimeError;
use stewart_sim::messages::{CommandMsg, StateMsg};
use stewart_sim::sim::ControllerSide;

/// How often a controller that hears nothing checks whether its plant is still there.
const LIVENESS_CHECK: Duration = Duration::from_millis(100);

/// Test hook: a controller started with this environment variable set to a number of
/// microseconds sleeps that long before it sends each command, to play a controller that
/// answers late. Not meant for a deployment.
pub const ENV_TEST_DELAY: &str = "STEWART_TEST_CONTROLLER_DELAY_US";

/// The delay of [`ENV_TEST_DELAY`], if set to a whole number of microseconds.
fn test_delay() -> Result<Option<Duration>, IpcError> {
    let Ok(v) = std::env::var(ENV_TEST_DELAY) else {
        return Ok(None);
    };
    v.trim()
        .parse::<u64>()
        .map(|us| Some(Duration::from_micros(us)))
        .map_err(|_| IpcError::Process {
            what: format!("reading {ENV_TEST_DELAY}"),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("`{v}` is not a whole number of microseconds"),
            ),
        })
}

/// How the controller process ended.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerReport {
    /// Commands sent (a repeated state is answered with the same command, counted once).
    pub commands: u64,
    /// The signal that stopped it, if any.
    pub interrupted: Option<i32>,
}

/// Cleans up after dead nodes, refuses a busy instance and opens the controller's side of
/// the services.
fn open_link(
    node: &iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service>,
    settings: &Settings,
    timeout: Duration,
) -> Result<Link<CommandMsg, StateMsg>, IpcError> {
    cleanup_dead_nodes(node);
    let names = &settings.names;
    if has_live_publisher::<CommandMsg>(node, &names.command)? {
        return Err(IpcError::InstanceBusy {
            instance: names.instance.clone(),
            role: "controller",
        });
    }
    let link = Link::open(
        node,
        &names.command,
        &names.command_event,
        &names.state,
        &names.state_event,
        settings.wait,
    )?;
    status!(
        "controller: instance {:?}, {} wait; waiting for a plant on {:?} (timeout {} s)",
        names.instance,
        settings.wait_name(),
        names.state,
        timeout.as_secs_f64()
    );
    Ok(link)
}

/// Runs the controller of `cfg` until the plant finishes or a signal arrives. Without a plant
/// it waits with a status line and gives up after `timeout`.
pub fn run_controller(
    cfg: &RunConfig,
    settings: &Settings,
    timeout: Duration,
) -> Result<ControllerReport, IpcError> {
    signals::install();
    apply_scheduling(settings.priority, settings.cpu)?;
    let delay = test_delay()?;
    let mut controller = ControllerSide::new(cfg)?;
    // Realtime states come every dt: the hybrid wait polls only shortly before the next.
    let mut phase = (settings.mode == Mode::Realtime)
        .then(|| Phase::new(Duration::from_secs_f64(cfg.simulation.dt)));
    let hash = cfg.handshake_hash();
    let node = create_node("stewart-controller")?;
    let names = &settings.names;
    let mut link = open_link(&node, settings, timeout)?;
    let started = Instant::now();
    let mut connected = false;
    let mut last: Option<CommandMsg> = None;
    let mut commands = 0;
    let mut heard = Instant::now();
    let mut checked = Instant::now();
    let mut holding = false;
    loop {
        if let Some(sig) = signals::received() {
            return Ok(ControllerReport {
                commands,
                interrupted: Some(sig),
            });
        }
        let mut newest = None;
        while let Some(s) = link.try_recv()? {
            newest = Some(s);
        }
        if let Some(state) = newest {
            let arrived = Instant::now();
            if state.config_hash != hash {
                return Err(IpcError::ConfigMismatch {
                    instance: names.instance.clone(),
                    plant: state.config_hash,
                    controller: hash,
                });
            }
            if !connected {
                status!("controller: connected to the plant at step {}", state.seq);
                connected = true;
            }
            let cmd = match last {
                Some(c) if c.seq == state.seq => c,
                _ => {
                    let c = match (controller.compute(&state), last) {
                        (Ok(c), _) => c,
                        // A stopped supervisor holds the platform with the command of its
                        // trip until the plant ends the run.
                        (Err(RuntimeError::SafetyStop(stop)), Some(hold)) => {
                            if !holding {
                                status!("controller: {stop}; holding the platform");
                                holding = true;
                            }
                            CommandMsg {
                                seq: state.seq,
                                t: state.t,
                                ..hold
                            }
                        }
                        (Err(e), _) => return Err(e.into()),
                    };
                    commands += 1;
                    last = Some(c);
                    c
                }
            };
            if let Some(d) = delay {
                std::thread::sleep(d);
            }
            link.send(&cmd)?;
            // Step 0 is the handshake, before the plant's clock starts.
            if let Some(p) = phase.as_mut().filter(|_| state.seq > 0) {
                p.arrived(state.seq, arrived);
                if let Some(next) = p.due(state.seq + 1) {
                    link.expect_at(next);
                }
            }
            heard = Instant::now();
            continue;
        }
        if link.peer_finished() {
            status!("controller: the plant finished; {commands} commands sent");
            return Ok(ControllerReport {
                commands,
                interrupted: None,
            });
        }
        let now = Instant::now();
        if now - heard >= LIVENESS_CHECK && now - checked >= LIVENESS_CHECK {
            checked = now;
            // A plant killed with SIGKILL leaves its publisher behind until someone cleans up.
            cleanup_dead_nodes(&node);
            if link.peer_publishers() == 0 {
                link.drain_events()?;
                if link.peer_finished() {
                    continue;
                }
                if connected {
                    return Err(IpcError::PlantLost {
                        service: names.state.clone(),
                        last_seq: last.map_or(0, |c| c.seq),
                    });
                }
            }
            if !connected && now - started > timeout {
                return Err(IpcError::NoPlant {
                    service: names.state.clone(),
                    timeout_s: timeout.as_secs_f64(),
                });
            }
        }
        link.wait_until(now + LIVENESS_CHECK)?;
    }
}
