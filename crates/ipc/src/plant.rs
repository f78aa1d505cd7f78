//! `stewart plant`: the plant model as a process. It publishes the state of each step,
//! applies the controller's command and writes the authoritative trajectory log (SPEC §5, §7).
//!
//! The log is streamed through a [`RunDir`] (complete rows on disk within a second, memory
//! bounded whatever the duration); the realtime latency and jitter percentiles come from a
//! bounded sample (exact up to 2¹⁸ samples, estimated beyond: see `BoundedSample`).

use super::deadline::{PeriodicClock, WakeMargin, sleep_until, spin_until};
use super::errors::IpcError;
use super::priority::apply_scheduling;
use super::settings::Settings;
use super::signals;
use super::stats::{HISTOGRAM_CSV, Histogram, LATENCY_CSV, Percentiles, RealtimeStats};
use super::transport::{EVENT_FINISHED, Link, cleanup_dead_nodes, create_node, has_live_publisher};
use nalgebra::Vector6;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use stewart_config::config::{Clock, Fallback, Mode, RunConfig};
use stewart_sim::RuntimeError;
use stewart_sim::messages::{CommandMsg, StateMsg};
use stewart_sim::run_dir::{LogWriter, RunDir};
use stewart_sim::sim::{PlantSide, Run};
use stewart_smc::{Check, SafetyStop, SafetySupervisor};

/// How often a waiting plant publishes its state again (a restarted controller picks it up).
const RESEND: Duration = Duration::from_millis(20);

/// Extra columns of a realtime log, after the SPEC §5 columns.
pub const REALTIME_COLUMNS: [&str; 4] = ["cmd_seq", "cmd_age", "outage", "cmd_latency_us"];

/// How the plant process ended.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantReport {
    /// Rows written.
    pub rows: u64,
    /// Steps the config asked for.
    pub steps: u64,
    /// The signal that stopped the run early, if any.
    pub interrupted: Option<i32>,
    /// Dead nodes whose stale resources were removed at start-up.
    pub cleaned: u64,
    /// Realtime statistics (realtime mode only).
    pub realtime: Option<RealtimeStats>,
    /// The trajectory log.
    pub log: PathBuf,
}

/// Runs the plant of `cfg` until the end of the run (or a signal), writing `out/trajectory.csv`
/// (and `out/latency.csv` in realtime). `timeout` bounds every wait for a controller.
pub fn run_plant(
    cfg: &RunConfig,
    settings: &Settings,
    out: &Path,
    timeout: Duration,
) -> Result<PlantReport, IpcError> {
    signals::install();
    apply_scheduling(settings.priority, settings.cpu)?;
    let run = Run::build(cfg)?;
    let mut guard = run
        .controller
        .safety()
        .map(|s| PlantGuard::new(s, settings.mode));
    let mut plant = run.plant;
    let node = create_node("stewart-plant")?;
    let cleaned = cleanup_dead_nodes(&node);
    let names = &settings.names;
    if has_live_publisher::<StateMsg>(&node, &names.state)? {
        return Err(IpcError::InstanceBusy {
            instance: names.instance.clone(),
            role: "plant",
        });
    }
    // The folder is cleaned and the log opened before the state service exists: a log that
    // cannot be written (a full disk) fails before any controller connects.
    let run_dir = RunDir::create(out)?;
    let realtime_log = settings.mode == Mode::Realtime;
    let extra: &[&str] = if realtime_log { &REALTIME_COLUMNS } else { &[] };
    let mut log = run_dir
        .open_log(plant.columns(), extra)?
        .keep_every(cfg.log.every);
    let mut link: Link<StateMsg, CommandMsg> = Link::open(
        &node,
        &names.state,
        &names.state_event,
        &names.command,
        &names.command_event,
        settings.wait,
    )?;
    status!(
        "plant: instance {:?}, {} mode, {} wait, {} clock, {} steps of {} s; state on {:?}",
        names.instance,
        settings.mode_name(),
        settings.wait_name(),
        settings.clock_name(),
        plant.steps(),
        plant.dt(),
        names.state
    );
    let steps = plant.steps();
    let mut stats = None;
    let guard = guard.as_mut();
    let run = match settings.mode {
        Mode::Lockstep => lockstep(
            &names.instance,
            &mut plant,
            &mut link,
            timeout,
            &mut log,
            guard,
        ),
        Mode::Realtime => realtime(&mut plant, &mut link, settings, timeout, &mut log, guard)
            .and_then(|(sig, s, stop)| {
                stats = Some(s);
                match stop {
                    Some(stop) => Err(IpcError::from(RuntimeError::SafetyStop(stop))),
                    None => Ok(sig),
                }
            }),
    };
    // The controller may leave now; then close the log, also after a failure.
    let _ = link.notify(EVENT_FINISHED);
    drop(link);
    let closed = close_run(&run_dir, log, run, steps, stats.as_ref())?;
    Ok(PlantReport {
        cleaned,
        realtime: stats,
        ..closed
    })
}

/// Closes the log, marks a partial run with its reason and writes the realtime statistics;
/// the run's own error comes first, a marker that cannot be written is reported otherwise.
fn close_run(
    run_dir: &RunDir,
    log: LogWriter,
    run: Result<Option<i32>, IpcError>,
    steps: u64,
    stats: Option<&RealtimeStats>,
) -> Result<PlantReport, IpcError> {
    let rows = log.steps();
    let log_path = log.path().to_path_buf();
    let closed = log.finish();
    let run = match (run, closed) {
        (Err(e), _) => Err(e),
        (Ok(_), Err(e)) => Err(IpcError::from(e)),
        (Ok(sig), Ok(_)) => Ok(sig),
    };
    let marked = match &run {
        Err(e) => {
            // A failed write may have kept fewer rows than were written: count the file's.
            let kept = run_dir.repair_log().ok().flatten().unwrap_or(0);
            run_dir.mark_partial(&format!(
                "partial run: {kept} of {steps} steps in the log; the plant stopped on an error: {e}"
            ))
        }
        Ok(Some(sig)) => run_dir.mark_partial(&format!(
            "partial run: {rows} of {steps} steps; the plant was stopped by signal {sig}"
        )),
        Ok(None) => Ok(()),
    };
    if let Some(s) = stats {
        let path = run_dir.file(LATENCY_CSV);
        let written = std::fs::File::create(&path)
            .map(BufWriter::new)
            .and_then(|mut f| s.write_csv(&mut f).and_then(|()| f.flush()))
            .map_err(|source| IpcError::Io { path, source });
        if run.is_ok() {
            written?;
        }
        let path = run_dir.file(HISTOGRAM_CSV);
        let written = std::fs::File::create(&path)
            .map(BufWriter::new)
            .and_then(|mut f| {
                s.latency_histogram
                    .write_csv(&mut f)
                    .and_then(|()| f.flush())
            })
            .map_err(|source| IpcError::Io { path, source });
        if run.is_ok() {
            written?;
        }
    }
    let interrupted = run?;
    marked?;
    Ok(PlantReport {
        rows,
        steps,
        interrupted,
        cleaned: 0,
        realtime: None,
        log: log_path,
    })
}

/// At most this many latency (and jitter) samples are kept; beyond, a uniform random subset.
const SAMPLE_CAP: usize = 1 << 18;

/// Commands answering a state published more than this many steps ago are not timed.
const PUBLISHED_RING: usize = 1 << 16;

/// A bounded sample of durations for percentiles: every value while fewer than its capacity
/// arrived, then a uniform random subset of all of them (reservoir sampling, Vitter's
/// algorithm R, with a fixed-seed splitmix64 generator). Percentiles of a run longer than the
/// capacity are therefore estimates from that subset (with 2¹⁸ samples the p99.9 rests on
/// about 260 samples above it); the count and the maximum are always exact.
struct BoundedSample {
    values: Vec<f64>,
    capacity: usize,
    seen: u64,
    max: f64,
    rng: u64,
}

impl BoundedSample {
    /// An empty sample keeping at most `capacity` values, of which `expected` are reserved now.
    fn new(capacity: usize, expected: u64) -> Self {
        Self {
            values: Vec::with_capacity(capacity.min(expected as usize)),
            capacity,
            seen: 0,
            max: f64::NEG_INFINITY,
            rng: 0x0005_EED0_F57E_7A27,
        }
    }

    #[inline]
    fn push(&mut self, v: f64) {
        self.seen += 1;
        self.max = self.max.max(v);
        if self.values.len() < self.capacity {
            self.values.push(v);
            return;
        }
        // Keep the seen-th value with probability capacity / seen, in place of a random one.
        let j = self.next_random() % self.seen;
        if let Some(slot) = self.values.get_mut(j as usize) {
            *slot = v;
        }
    }

    /// splitmix64.
    fn next_random(&mut self) -> u64 {
        self.rng = self.rng.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.rng;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Nearest-rank percentiles of the kept values, with the exact count and maximum.
    fn percentiles(mut self) -> Percentiles {
        let mut p = Percentiles::of(&mut self.values);
        if self.seen > 0 {
            p.count = self.seen as usize;
            p.max = self.max;
        }
        p
    }
}

/// Receives every pending command and returns the one answering `seq`, if there.
#[inline]
fn take_command(
    link: &Link<StateMsg, CommandMsg>,
    seq: u64,
) -> Result<Option<CommandMsg>, IpcError> {
    let mut found = None;
    while let Some(c) = link.try_recv()? {
        if c.seq == seq {
            found = Some(c);
        }
    }
    Ok(found)
}

/// Refuses a command from a controller that runs another config.
fn check_hash(instance: &str, plant: &PlantSide, cmd: &CommandMsg) -> Result<(), IpcError> {
    if cmd.config_hash != plant.config_hash() {
        return Err(IpcError::ConfigMismatch {
            instance: instance.to_string(),
            plant: plant.config_hash(),
            controller: cmd.config_hash,
        });
    }
    Ok(())
}

/// Publishes `state` and waits (resending it every [`RESEND`]) for the command of its step;
/// the log is flushed on time while it waits.
fn exchange(
    link: &mut Link<StateMsg, CommandMsg>,
    state: &StateMsg,
    timeout: Duration,
    log: &mut LogWriter,
) -> Result<Result<CommandMsg, i32>, IpcError> {
    let started = Instant::now();
    link.send(state)?;
    let mut next_send = started + RESEND;
    loop {
        if let Some(c) = take_command(link, state.seq)? {
            return Ok(Ok(c));
        }
        if let Some(sig) = signals::received() {
            return Ok(Err(sig));
        }
        let now = Instant::now();
        if now - started > timeout {
            return Err(IpcError::NoController {
                service: link.rx_name().to_string(),
                seq: state.seq,
                timeout_s: timeout.as_secs_f64(),
            });
        }
        if now >= next_send {
            link.send(state)?;
            next_send = now + RESEND;
            log.flush_if_due()?;
        }
        link.wait_until(next_send)?;
    }
}

/// Lockstep: step k waits for the command of step k (deterministic; the log is that of
/// `stewart simulate`). Returns the interrupting signal, if any.
fn lockstep(
    instance: &str,
    plant: &mut PlantSide,
    link: &mut Link<StateMsg, CommandMsg>,
    timeout: Duration,
    log: &mut LogWriter,
    mut guard: Option<&mut PlantGuard>,
) -> Result<Option<i32>, IpcError> {
    while !plant.done() {
        let state = plant.observe()?;
        let cmd = match exchange(link, &state, timeout, log)? {
            Ok(c) => c,
            Err(sig) => return Ok(Some(sig)),
        };
        check_hash(instance, plant, &cmd)?;
        let stop = guard.as_mut().and_then(|g| g.controller_trip(&state, &cmd));
        log.write_row(&plant.advance(&cmd)?)?;
        if let Some(stop) = stop {
            return Err(RuntimeError::SafetyStop(stop).into());
        }
    }
    Ok(None)
}

/// The plant process's copy of the workspace supervisor of `[controller.safety]` (SPEC §13).
///
/// It follows the state the controller acts on (the estimate its command carries, else the
/// state published), so it trips at the step the controller does and the run ends after that
/// step's row, the holding command, as the in-process run does. In realtime it also watches
/// the true state: outside the workspace, the plant applies the holding forces of the last
/// safe true pose itself, whatever the controller sends, and ends the run.
struct PlantGuard {
    controller: SafetySupervisor,
    truth: Option<SafetySupervisor>,
}

impl PlantGuard {
    fn new(supervisor: &SafetySupervisor, mode: Mode) -> Self {
        Self {
            controller: supervisor.clone(),
            truth: (mode == Mode::Realtime).then(|| supervisor.clone()),
        }
    }

    /// The stop, if the state the controller acted on for `cmd` (answering `state`) is the
    /// first outside the workspace.
    fn controller_trip(&mut self, state: &StateMsg, cmd: &CommandMsg) -> Option<SafetyStop> {
        let q = if cmd.qhat.iter().all(|v| v.is_finite()) {
            cmd.qhat
        } else {
            state.q
        };
        match self.controller.check(cmd.t, &Vector6::from(q)) {
            Ok(Check::Safe) => None,
            Ok(Check::Tripped(_)) => self.controller.tripped().copied(),
            Err(stop) => Some(stop),
        }
    }

    /// Realtime: the command to apply at step k (true pose `q`, time t) and the stop, if the
    /// true state has left the workspace (then the command is the holding forces of the last
    /// safe true pose) or, for a `fresh` command carrying an estimate, the controller's has.
    fn realtime(
        &mut self,
        t: f64,
        q: &Vector6<f64>,
        cmd: CommandMsg,
        fresh: bool,
    ) -> (CommandMsg, Option<SafetyStop>) {
        if let Some(truth) = self.truth.as_mut() {
            if let Ok(Check::Tripped(hold)) = truth.check(t, q) {
                let stop = truth.tripped().copied();
                let limit = truth.force_limit();
                let cmd = match hold {
                    Some(h) => CommandMsg {
                        tau_cmd: h.into(),
                        tau: h.map(|f| f.clamp(-limit, limit)).into(),
                        ..cmd
                    },
                    None => cmd,
                };
                return (cmd, stop);
            }
        }
        let estimated = cmd.qhat.iter().all(|v| v.is_finite());
        let stop = if fresh && estimated {
            match self.controller.check(cmd.t, &Vector6::from(cmd.qhat)) {
                Ok(Check::Safe) => None,
                Ok(Check::Tripped(_)) => self.controller.tripped().copied(),
                Err(stop) => Some(stop),
            }
        } else {
            None
        };
        (cmd, stop)
    }
}

/// Realtime: tick k is due at start + k·dt on the wall clock; the state is published then,
/// the newest command is applied half a period later at the latest.
fn realtime(
    plant: &mut PlantSide,
    link: &mut Link<StateMsg, CommandMsg>,
    settings: &Settings,
    timeout: Duration,
    log: &mut LogWriter,
    mut guard: Option<&mut PlantGuard>,
) -> Result<(Option<i32>, RealtimeStats, Option<SafetyStop>), IpcError> {
    let instance = settings.names.instance.as_str();
    let steps = plant.steps();
    let dt = plant.dt();
    let period = Duration::from_secs_f64(dt);
    let budget = period / 2;
    let timeout_steps = (settings.command_timeout.as_secs_f64() / dt).round() as u64;
    let mut latency = BoundedSample::new(SAMPLE_CAP, steps);
    let mut jitter = BoundedSample::new(SAMPLE_CAP, steps);
    // When the state of step seq was published, for the last PUBLISHED_RING steps.
    let mut published: Vec<(u64, Instant)> =
        vec![(u64::MAX, Instant::now()); PUBLISHED_RING.min(steps.max(1) as usize)];
    let mut stats = RealtimeStats {
        steps: 0,
        ..RealtimeStats::default()
    };
    // Handshake: the clock starts once a controller answered step 0.
    let first = plant.observe()?;
    let mut newest = match exchange(link, &first, timeout, log)? {
        Ok(c) => c,
        Err(sig) => return Ok((Some(sig), stats, None)),
    };
    let mut stopped = None;
    let mut checked_seq = None;
    // The latency of the newest command, µs (the handshake's is not measured).
    let mut newest_latency = f64::NAN;
    check_hash(instance, plant, &newest)?;
    let clock = PeriodicClock::new(Instant::now(), period);
    let mut interrupted = None;
    let mut last_outage = false;
    let mut margin = WakeMargin::new();
    let mut missed_run = 0u64;
    while !plant.done() {
        if let Some(sig) = signals::received() {
            interrupted = Some(sig);
            break;
        }
        let k = plant.step_index();
        let due = clock.deadline(k);
        // A spinning clock never sleeps between ticks (its vCPU never idles); the others sleep
        // until a learned margin before the tick and spin the rest.
        let woke = match settings.clock {
            Clock::Spin => spin_until(due),
            Clock::Sleep => sleep_until(due, &mut margin),
        };
        jitter.push((woke - due).as_secs_f64() * 1e6);
        let state = plant.observe()?;
        // Timed from before the send: the send raises the event, and a peer woken on this
        // core may answer before the send returns.
        let ring = published.len() as u64;
        published[(k % ring) as usize] = (k, Instant::now());
        link.send(&state)?;
        let apply_by = due + budget;
        let mut arrivals = Arrivals {
            newest: &mut newest,
            newest_latency: &mut newest_latency,
            published: &published,
            latency: &mut latency,
            stats: &mut stats,
        };
        let spin = settings.clock == Clock::Spin;
        let have_k = arrivals.wait_for(link, instance, plant, k, apply_by, spin)?;
        if spin {
            // A spinning plant never blocks on the controller's events; collect them once a
            // tick (iceoryx2 sends one datagram per pending cycle, so they could not pile up,
            // but the finished event is seen here too).
            link.drain_events()?;
        }
        if have_k {
            stats.on_time += 1;
        }
        let age_steps = k.saturating_sub(newest.seq);
        let outage = age_steps > timeout_steps;
        let mut cmd = applied_command(&newest, outage, settings.fallback);
        if outage != last_outage {
            report_outage(settings, outage, state.t);
            last_outage = outage;
        }
        stats.fallback_steps += u64::from(outage);
        if let Some(g) = guard.as_mut() {
            // The controller's state is checked once per command it sent.
            let fresh = checked_seq != Some(newest.seq);
            checked_seq = Some(newest.seq);
            let (held, stop) = g.realtime(state.t, &plant.true_pose(), cmd, fresh);
            cmd = held;
            stopped = stop;
        }
        let row = plant.advance(&cmd)?;
        let cmd_age = age_steps as f64 * dt;
        log.write_row_with(&row, |l| {
            write!(
                l,
                ",{},{cmd_age},{},{newest_latency}",
                newest.seq,
                u8::from(outage)
            )
        })?;
        if Instant::now() > clock.deadline(k + 1) {
            stats.missed_deadlines += 1;
            missed_run += 1;
            stats.longest_missed_run = stats.longest_missed_run.max(missed_run);
        } else {
            missed_run = 0;
        }
        if stopped.is_some() {
            break;
        }
    }
    stats.steps = log.steps();
    stats.missing = stats.steps.saturating_sub(stats.on_time + stats.late);
    stats.latency_histogram = Histogram::of(&latency.values);
    stats.latency = latency.percentiles();
    stats.jitter = jitter.percentiles();
    Ok((interrupted, stats, stopped))
}

/// What the realtime loop keeps about the commands that arrive.
struct Arrivals<'a> {
    newest: &'a mut CommandMsg,
    /// The latency of [`Self::newest`], µs: from the publication of its state to its arrival
    /// (NaN when its state's publication time has left the ring).
    newest_latency: &'a mut f64,
    published: &'a [(u64, Instant)],
    latency: &'a mut BoundedSample,
    stats: &'a mut RealtimeStats,
}

impl Arrivals<'_> {
    /// Takes every command that arrived until the one answering step `k` is there or
    /// `apply_by` passed; the newest becomes [`Self::newest`], late ones are counted, and the
    /// latency of each is measured from the publication of its own state. True if command k
    /// arrived. With `spin` (a spinning clock) the wait polls instead of blocking.
    fn wait_for(
        &mut self,
        link: &mut Link<StateMsg, CommandMsg>,
        instance: &str,
        plant: &PlantSide,
        k: u64,
        apply_by: Instant,
        spin: bool,
    ) -> Result<bool, IpcError> {
        let mut have_k = self.newest.seq == k;
        loop {
            while let Some(c) = link.try_recv()? {
                if c.seq <= self.newest.seq {
                    continue; // a repeat of a command already applied
                }
                check_hash(instance, plant, &c)?;
                let (seq, at) = self.published[(c.seq % self.published.len() as u64) as usize];
                *self.newest_latency = if seq == c.seq {
                    let us = at.elapsed().as_secs_f64() * 1e6;
                    self.latency.push(us);
                    us
                } else {
                    f64::NAN
                };
                if c.seq == k {
                    have_k = true;
                } else if c.seq < k {
                    self.stats.late += 1;
                }
                *self.newest = c;
            }
            if have_k || Instant::now() >= apply_by {
                return Ok(have_k);
            }
            if spin {
                link.spin_once();
            } else {
                link.wait_until(apply_by)?;
            }
        }
    }
}

/// The command applied this step: the newest, or zero forces once the fallback `zero` applies.
fn applied_command(newest: &CommandMsg, outage: bool, fallback: Fallback) -> CommandMsg {
    if outage && fallback == Fallback::Zero {
        CommandMsg {
            tau: [0.0; 6],
            tau_cmd: [0.0; 6],
            ..*newest
        }
    } else {
        *newest
    }
}

/// One status line when the fallback starts or ends.
fn report_outage(settings: &Settings, outage: bool, t: f64) {
    if outage {
        status!(
            "plant: no command for {} s at t = {} s; applying fallback {}",
            settings.command_timeout.as_secs_f64(),
            stewart_config::step_time(t),
            match settings.fallback {
                Fallback::HoldLast => "hold_last",
                Fallback::Zero => "zero",
            }
        );
    } else {
        status!(
            "plant: controller back at t = {} s; resuming",
            stewart_config::step_time(t)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_sample_is_kept_whole_and_exact() {
        let mut s = BoundedSample::new(100, 10);
        let values = [5.0, 1.0, 9.0, 3.0, 7.0];
        for v in values {
            s.push(v);
        }
        assert_eq!(s.percentiles(), Percentiles::of(&mut values.clone()));
        assert_eq!(
            BoundedSample::new(100, 0).percentiles(),
            Percentiles::default()
        );
    }

    #[test]
    fn a_long_sample_stays_bounded_with_exact_count_and_max() {
        let n = 200_000u32;
        let mut s = BoundedSample::new(4096, u64::from(n));
        // Ascending values: a reservoir that favoured early or late values would show.
        for i in 1..=n {
            s.push(f64::from(i));
        }
        assert_eq!(s.values.len(), 4096);
        assert!(s.values.capacity() <= 4096);
        let p = s.percentiles();
        assert_eq!(p.count, n as usize);
        assert_eq!(p.max, f64::from(n));
        // A uniform subset of 4096: the rank error of a quantile is about
        // sqrt(q(1-q)/4096), 0.8 % at the median, 0.16 % at p99.
        let n = f64::from(n);
        assert!((p.p50 / n - 0.50).abs() < 0.03, "p50 {}", p.p50);
        assert!((p.p99 / n - 0.99).abs() < 0.006, "p99 {}", p.p99);
        assert!(p.p50 <= p.p99 && p.p99 <= p.p999 && p.p999 <= p.max);
    }
}
