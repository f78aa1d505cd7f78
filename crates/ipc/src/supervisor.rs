//! `stewart deploy`: starts plant and controller (the controller from the same binary or an
//! outside command), supervises them (reaps, forwards Ctrl-C / SIGTERM, restarts a failed
//! controller) and summarises (SPEC §7, §12).

use super::errors::IpcError;
use super::settings::Settings;
use super::signals;
use super::stats::RealtimeStats;
use super::transport::{cleanup_dead_nodes, create_node, has_live_publisher};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};
use stewart_config::config::{Mode, Restart};
use stewart_sim::messages::{CommandMsg, StateMsg};
use stewart_sim::run_dir::RunDir;

/// How often the supervisor looks at its children.
const POLL: Duration = Duration::from_millis(10);
/// How long a child gets to stop after SIGTERM before SIGKILL.
const GRACE: Duration = Duration::from_secs(5);
/// How long a controller that exited while the plant runs is given before its exit counts
/// as early (the plant's log shows within its flush interval whether a step was answered).
const EARLY_EXIT_WAIT: Duration = Duration::from_millis(650);

/// Whether the plant's log holds a row yet (`None` without a log); reads its start only.
fn log_has_rows(out: &Path) -> Option<bool> {
    use std::io::Read;
    let file = std::fs::File::open(out.join(stewart_sim::run_dir::LOG)).ok()?;
    let mut start = Vec::new();
    file.take(1 << 16).read_to_end(&mut start).ok()?;
    Some(start.iter().filter(|&&b| b == b'\n').count() > 1)
}

/// How long the controller may outlive a finished plant before it is told to stop.
const LINGER: Duration = Duration::from_secs(2);

/// Environment variable holding the instance name, for an outside controller.
pub const ENV_INSTANCE: &str = "STEWART_INSTANCE";
/// Environment variable holding the absolute path of the config file, for an outside controller.
pub const ENV_CONFIG: &str = "STEWART_CONFIG";
/// Environment variable holding the mode (`lockstep` or `realtime`), for an outside controller.
pub const ENV_MODE: &str = "STEWART_MODE";
/// Environment variable holding the wait mode (`event` or `spin`; a hybrid deploy offers
/// `event`), for an outside controller.
pub const ENV_WAIT: &str = "STEWART_WAIT";
/// Environment variable holding `--timeout` in seconds, for an outside controller.
pub const ENV_TIMEOUT: &str = "STEWART_TIMEOUT";

/// The controller process deploy starts.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum ControllerProgram {
    /// `<exe> controller --config … --mode … --wait … --instance … --timeout …`.
    #[default]
    Builtin,
    /// An outside program (any language): the program and its arguments, run without a shell,
    /// with [`ENV_INSTANCE`], [`ENV_CONFIG`], [`ENV_MODE`], [`ENV_WAIT`] and [`ENV_TIMEOUT`]
    /// in its environment. It must speak the services and payloads of the README.
    Command(Vec<String>),
}

impl ControllerProgram {
    /// How the program reads in status lines: `stewart controller` or the command line.
    pub fn describe(&self, exe: &Path) -> String {
        match self {
            ControllerProgram::Builtin => format!("{} controller", exe.display()),
            ControllerProgram::Command(argv) => argv.join(" "),
        }
    }
}

/// What deploy starts: the binary, the config, where the plant writes, and the flags to pass.
#[derive(Clone, Debug)]
pub struct DeployPlan {
    /// The `stewart` executable to run as plant and controller (normally the current one).
    pub exe: PathBuf,
    /// The config file, passed to both.
    pub config: PathBuf,
    /// The plant's output folder.
    pub out: PathBuf,
    /// Seconds either side waits for the other.
    pub timeout: Duration,
    /// The controller to start (and restart).
    pub controller: ControllerProgram,
}

/// How a supervised run ended.
#[derive(Clone, Debug, PartialEq)]
pub struct DeployReport {
    /// The plant's exit status.
    pub plant: ExitStatus,
    /// The last controller's exit status.
    pub controller: ExitStatus,
    /// Controller restarts made.
    pub restarts: u32,
    /// A controller failed mid-run and was not restarted.
    pub controller_failed: bool,
    /// The termination signal that was forwarded, if any.
    pub interrupted: Option<i32>,
    /// Dead nodes whose stale resources were removed before start.
    pub cleaned: u64,
    /// The reason in the output folder's `PARTIAL` marker, if the run stopped early.
    pub partial: Option<String>,
    /// What the realtime plant measured (`latency.csv` and `latency_histogram.csv`, read
    /// once); `None` in lockstep or when the plant wrote none.
    pub realtime: Option<RealtimeStats>,
}

impl DeployReport {
    /// True when the plant ran to the end, every controller failure was recovered by a
    /// restart, and nothing was interrupted.
    pub fn success(&self) -> bool {
        self.plant.success() && !self.controller_failed && self.interrupted.is_none()
    }
}

/// Describes an exit status for people: `exit code 0`, `killed by signal 9`.
pub fn describe(status: &ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exit code {code}"),
        (None, Some(sig)) => format!("killed by signal {sig}"),
        _ => status.to_string(),
    }
}

/// Starts the plant, `<exe> plant …`.
fn spawn_plant(plan: &DeployPlan, settings: &Settings) -> Result<Child, IpcError> {
    let mut cmd = stewart_command("plant", plan, settings);
    cmd.arg("--out").arg(&plan.out);
    cmd.args(["--clock", settings.clock_name()]);
    start(cmd, || format!("starting `{} plant`", plan.exe.display()))
}

/// Lines of a controller's stderr kept for the message of its early exit.
const TAIL_LINES: usize = 5;
/// Characters of one kept stderr line.
const TAIL_LINE_CHARS: usize = 300;

/// The last lines a child wrote to its stderr (which is passed on to deploy's own stderr).
type Tail = std::sync::Arc<std::sync::Mutex<std::collections::VecDeque<String>>>;

/// Starts the controller: `<exe> controller …` or the plan's outside command. Its stderr is
/// passed on line by line, and its last lines kept in the returned [`Tail`].
fn spawn_controller(plan: &DeployPlan, settings: &Settings) -> Result<(Child, Tail), IpcError> {
    let mut cmd = match &plan.controller {
        ControllerProgram::Builtin => stewart_command("controller", plan, settings),
        ControllerProgram::Command(argv) => outside_command(argv, plan, settings)?,
    };
    cmd.stderr(Stdio::piped());
    let mut child = start(cmd, || {
        format!(
            "starting the controller `{}`",
            plan.controller.describe(&plan.exe)
        )
    })?;
    let tail = Tail::default();
    if let Some(stderr) = child.stderr.take() {
        let kept = tail.clone();
        let _ = std::thread::Builder::new()
            .name("controller-stderr".into())
            .spawn(move || {
                use std::io::{BufRead, Read, Write};
                let mut reader = std::io::BufReader::new(stderr);
                let mut line = Vec::new();
                // Bounded lines: a child writing without newlines cannot fill memory.
                loop {
                    line.clear();
                    match (&mut reader).take(64 * 1024).read_until(b'\n', &mut line) {
                        Ok(0) | Err(_) => break,
                        Ok(_) => {}
                    }
                    let _ = std::io::stderr().lock().write_all(&line);
                    let text = String::from_utf8_lossy(&line);
                    let text: String = text.trim_end().chars().take(TAIL_LINE_CHARS).collect();
                    if text.is_empty() {
                        continue;
                    }
                    if let Ok(mut t) = kept.lock() {
                        if t.len() == TAIL_LINES {
                            t.pop_front();
                        }
                        t.push_back(text);
                    }
                }
            });
    }
    Ok((child, tail))
}

/// The kept stderr lines, as `; its last stderr lines: "…" | "…"`, or nothing.
fn tail_text(tail: &Tail) -> String {
    // The reader thread may still be passing on the last lines of an exited child.
    std::thread::sleep(Duration::from_millis(50));
    let lines: Vec<String> = tail
        .lock()
        .map(|t| t.iter().map(|l| format!("{l:?}")).collect())
        .unwrap_or_default();
    if lines.is_empty() {
        String::new()
    } else {
        format!("; its last stderr lines: {}", lines.join(" | "))
    }
}

/// `<exe> <role>` with the flags both sides share.
fn stewart_command(role: &str, plan: &DeployPlan, settings: &Settings) -> Command {
    let mut cmd = Command::new(&plan.exe);
    cmd.arg(role)
        .arg("--config")
        .arg(&plan.config)
        .args(["--mode", settings.mode_name()])
        .args(["--wait", settings.wait_name()])
        .args(["--instance", &settings.names.instance])
        .arg("--timeout")
        .arg(plan.timeout.as_secs_f64().to_string());
    if let Some(p) = settings.priority {
        cmd.args(["--priority", &p.to_string()]);
    }
    let cpu = if role == "plant" {
        settings.cpu
    } else {
        settings.controller_cpu
    };
    if let Some(c) = cpu {
        cmd.args(["--cpu", &c.to_string()]);
    }
    if let Some(d) = settings.duration {
        cmd.arg("--duration").arg(d.to_string());
    }
    cmd
}

/// The wait mode offered to an outside controller: `event` or `spin`. A hybrid plant raises
/// the event after every state as in event mode, so an outside program told `event` works
/// with it (it simply does not poll ahead of the next state).
fn outside_wait_name(settings: &Settings) -> &'static str {
    match settings.wait {
        super::WaitMode::Spin => "spin",
        super::WaitMode::Event | super::WaitMode::Hybrid => "event",
    }
}

/// An outside controller program with the deployment in its environment.
fn outside_command(
    argv: &[String],
    plan: &DeployPlan,
    settings: &Settings,
) -> Result<Command, IpcError> {
    let Some((program, args)) = argv.split_first() else {
        return Err(IpcError::Process {
            what: "starting the controller".to_string(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidInput, "empty command"),
        });
    };
    let config = std::path::absolute(&plan.config).map_err(|source| IpcError::Io {
        path: plan.config.clone(),
        source,
    })?;
    let mut cmd = Command::new(program);
    cmd.args(args)
        .env(ENV_INSTANCE, &settings.names.instance)
        .env(ENV_CONFIG, config)
        .env(ENV_MODE, settings.mode_name())
        .env(ENV_WAIT, outside_wait_name(settings))
        .env(ENV_TIMEOUT, plan.timeout.as_secs_f64().to_string());
    Ok(cmd)
}

/// Spawns `cmd` as a supervised child: no stdin, and SIGTERM when deploy dies.
fn start(mut cmd: Command, what: impl FnOnce() -> String) -> Result<Child, IpcError> {
    cmd.stdin(Stdio::null());
    // SAFETY: prctl is async-signal-safe; the child gets SIGTERM if deploy dies, so that a
    // killed supervisor leaves no orphans holding shared memory.
    unsafe {
        cmd.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            Ok(())
        });
    }
    cmd.spawn().map_err(|source| IpcError::Process {
        what: what(),
        source,
    })
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: kill(2) on the pid of a child we have not reaped yet (it cannot be recycled).
    unsafe {
        libc::kill(child.id() as libc::pid_t, sig);
    }
}

/// A child and its status once reaped.
struct Supervised {
    child: Child,
    status: Option<ExitStatus>,
    stop_sent: Option<Instant>,
    handled: bool,
    tail: Option<Tail>,
}

impl Supervised {
    fn new(child: Child) -> Self {
        Self {
            child,
            status: None,
            stop_sent: None,
            handled: false,
            tail: None,
        }
    }

    fn with_tail(mut self, tail: Tail) -> Self {
        self.tail = Some(tail);
        self
    }

    /// Reaps the child if it exited; returns its status once known.
    fn poll(&mut self) -> Result<Option<ExitStatus>, IpcError> {
        if self.status.is_none() {
            self.status = self.child.try_wait().map_err(|source| IpcError::Process {
                what: format!("waiting for pid {}", self.child.id()),
                source,
            })?;
        }
        Ok(self.status)
    }

    /// Asks the child to stop with `sig` once, then kills it after [`GRACE`].
    fn stop(&mut self, sig: i32) {
        if self.status.is_some() {
            return;
        }
        match self.stop_sent {
            None => {
                signal(&self.child, sig);
                self.stop_sent = Some(Instant::now());
            }
            Some(at) if at.elapsed() > GRACE => {
                let _ = self.child.kill();
            }
            Some(_) => {}
        }
    }
}

/// Runs plant and controller under supervision until the plant is done (or a signal).
pub fn deploy(plan: &DeployPlan, settings: &Settings) -> Result<DeployReport, IpcError> {
    signals::install();
    let names = &settings.names;
    let cleaned = prepare_instance(settings)?;
    let mut plant = Supervised::new(spawn_plant(plan, settings)?);
    let mut controller = match spawn_controller(plan, settings) {
        Ok((c, tail)) => Supervised::new(c).with_tail(tail),
        Err(e) => {
            plant.stop(libc::SIGTERM);
            let _ = plant.child.wait();
            return Err(e);
        }
    };
    status!(
        "deploy: instance {:?}, {} mode, {} wait, {} clock; plant pid {}, controller pid {} ({})",
        names.instance,
        settings.mode_name(),
        settings.wait_name(),
        settings.clock_name(),
        plant.child.id(),
        controller.child.id(),
        plan.controller.describe(&plan.exe)
    );
    let mut restarts = 0;
    let mut controller_failed = false;
    let mut interrupted = None;
    let mut plant_done_at: Option<Instant> = None;
    // When the controller exited while the plant still ran (for a controller that exits 0
    // before it answered step 0).
    let mut controller_gone_at: Option<Instant> = None;
    let mut early_exit: Option<String> = None;
    loop {
        if let Some(sig) = signals::received() {
            if interrupted.is_none() {
                status!("deploy: signal {sig} received; stopping plant and controller");
                interrupted = Some(sig);
            }
            plant.stop(sig);
            controller.stop(sig);
        }
        let plant_status = plant.poll()?;
        if plant_status.is_some() && plant_done_at.is_none() {
            plant_done_at = Some(Instant::now());
        }
        let exited = controller.poll()?;
        if let (Some(status), false, None) = (exited, controller.handled, plant_status) {
            let at = *controller_gone_at.get_or_insert_with(Instant::now);
            // A controller that ended before the plant has answered no step if the plant's
            // log (flushed every 0.5 s while it waits) still holds no row.
            if interrupted.is_none()
                && at.elapsed() > EARLY_EXIT_WAIT
                && log_has_rows(&plan.out) != Some(true)
            {
                controller.handled = true;
                let mut tail = controller.tail.as_ref().map(tail_text).unwrap_or_default();
                if tail.is_empty() {
                    tail = "; nothing on its stderr".to_string();
                }
                let why = format!(
                    "the controller `{}` {} before it answered step 0{tail}",
                    plan.controller.describe(&plan.exe),
                    ended(&status)
                );
                status!("deploy: {why}; stopping the plant");
                early_exit = Some(why);
                controller_failed = true;
                plant.stop(libc::SIGTERM);
            } else if !status.success() || interrupted.is_some() {
                controller_gone_at = None;
            } else {
                // Exit 0 while the plant runs: wait for the plant to finish or to show that
                // no step was answered.
                std::thread::sleep(POLL);
                continue;
            }
        }
        if let (Some(status), false) = (exited, controller.handled) {
            controller.handled = true;
            let failed = !status.success() && interrupted.is_none();
            if failed && plant_status.is_none() {
                if settings.restart == Restart::OnFailure && restarts < settings.max_restarts {
                    restarts += 1;
                    if let Some(child) = restart_controller(plan, settings, &status, restarts) {
                        controller = child;
                        continue;
                    }
                }
                controller_failed = true;
                give_up_on_controller(settings, &status, &mut plant);
            }
        }
        match (plant_status, controller.status) {
            (Some(p), Some(c)) => {
                let tail = controller.tail.as_ref().map(tail_text).unwrap_or_default();
                let partial = match &early_exit {
                    Some(why) => {
                        let dir = RunDir::existing(&plan.out);
                        dir.mark_partial(&format!("partial run: {why}; no step was run"))?;
                        dir.partial_reason()
                    }
                    None => mark_outcome(&plan.out, p, c, controller_failed, restarts, &tail)?,
                };
                let realtime = match settings.mode {
                    Mode::Realtime => RealtimeStats::read_dir(&plan.out)?,
                    Mode::Lockstep => None,
                };
                return Ok(DeployReport {
                    plant: p,
                    controller: c,
                    restarts,
                    controller_failed,
                    interrupted,
                    cleaned,
                    partial,
                    realtime,
                });
            }
            (Some(_), None) if plant_done_at.is_some_and(|at| at.elapsed() > LINGER) => {
                controller.stop(libc::SIGTERM);
            }
            _ => {}
        }
        std::thread::sleep(POLL);
    }
}

/// Cleans up after dead nodes and refuses an instance whose plant or controller is alive;
/// returns the number of dead nodes cleaned.
fn prepare_instance(settings: &Settings) -> Result<u64, IpcError> {
    let names = &settings.names;
    let node = create_node("stewart-deploy")?;
    let cleaned = cleanup_dead_nodes(&node);
    if cleaned > 0 {
        status!("deploy: removed the stale resources of {cleaned} dead iceoryx2 node(s)");
    }
    if has_live_publisher::<StateMsg>(&node, &names.state)? {
        return Err(IpcError::InstanceBusy {
            instance: names.instance.clone(),
            role: "plant",
        });
    }
    if has_live_publisher::<CommandMsg>(&node, &names.command)? {
        return Err(IpcError::InstanceBusy {
            instance: names.instance.clone(),
            role: "controller",
        });
    }
    Ok(cleaned)
}

/// Starts controller number `restarts` after one that ended with `status`; None if it could
/// not be started (the failed child's status then stays the controller's).
fn restart_controller(
    plan: &DeployPlan,
    settings: &Settings,
    status: &ExitStatus,
    restarts: u32,
) -> Option<Supervised> {
    match spawn_controller(plan, settings) {
        Ok((child, tail)) => {
            let controller = Supervised::new(child).with_tail(tail);
            status!(
                "deploy: controller {}; restarted ({restarts}/{}) as pid {}",
                describe(status),
                settings.max_restarts,
                controller.child.id()
            );
            Some(controller)
        }
        Err(e) => {
            status!("deploy: restarting the controller failed: {e}");
            None
        }
    }
}

/// A controller failed for good: in realtime the plant runs on with its fallback, in
/// lockstep it is stopped.
fn give_up_on_controller(settings: &Settings, status: &ExitStatus, plant: &mut Supervised) {
    if settings.mode == Mode::Realtime {
        status!(
            "deploy: controller {}; not restarted, the plant runs on with its fallback",
            describe(status)
        );
    } else {
        status!(
            "deploy: controller {}; not restarted, stopping the plant",
            describe(status)
        );
        plant.stop(libc::SIGTERM);
    }
}

/// How a child ended, as a phrase: `exited with code 1`, `was killed by signal 9`.
fn ended(status: &ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exited with code {code}"),
        (None, Some(sig)) => format!("was killed by signal {sig}"),
        _ => format!("ended ({status})"),
    }
}

/// Marks the plant's folder with what really stopped the run, where the plant could not say
/// it itself, and returns the folder's `PARTIAL` reason (if any).
///
/// - A plant killed by a signal (e.g. `kill -9`) closed nothing: its log is cut back to the
///   last complete row, and `PARTIAL` names the signal and the rows kept.
/// - A lockstep plant that deploy stopped because the controller failed wrote "stopped by
///   signal 15"; `PARTIAL` then names the controller's exit instead.
fn mark_outcome(
    out: &Path,
    plant: ExitStatus,
    controller: ExitStatus,
    controller_failed: bool,
    restarts: u32,
    tail: &str,
) -> Result<Option<String>, IpcError> {
    let dir = RunDir::existing(out);
    // A failed controller is the cause even when deploy's SIGTERM reached the plant before
    // it could handle it.
    let reason = if controller_failed && !plant.success() {
        let rows = dir.repair_log()?.unwrap_or(0);
        let restarted = match restarts {
            0 => "not restarted".to_string(),
            n => format!("not restarted again after {n} restart(s)"),
        };
        Some(format!(
            "partial run: the controller {}; {restarted}; deploy stopped the plant at step {rows}{tail}",
            ended(&controller)
        ))
    } else if let Some(sig) = plant.signal() {
        Some(match dir.repair_log()? {
            Some(rows) => format!(
                "partial run: the plant was killed by signal {sig} at about step {rows}; \
                 the log holds the {rows} rows it had flushed"
            ),
            None => format!("the plant was killed by signal {sig} before it opened its log"),
        })
    } else {
        None
    };
    if let Some(r) = &reason {
        dir.mark_partial(r)?;
    }
    Ok(dir.partial_reason())
}
