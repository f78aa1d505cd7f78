//! `stewart plant`: the plant model as a process. It publishes the state of each step,
//! applies the controller's command and writes the authoritative trajectory log (SPEC §5, §7).

use super::deadline::{PeriodicClock, sleep_until};
use super::errors::IpcError;
use super::priority::set_fifo_priority;
use super::settings::Settings;
use super::signals;
use super::stats::{Percentiles, RealtimeStats};
use super::transport::{EVENT_FINISHED, Link, cleanup_dead_nodes, create_node, has_live_publisher};
use crate::config::{Fallback, Mode, RunConfig};
use crate::messages::{CommandMsg, StateMsg};
use crate::sim::PlantSide;
use crate::trajectory::{LogColumns, Row};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How often a waiting plant publishes its state again (a restarted controller picks it up).
const RESEND: Duration = Duration::from_millis(20);

/// Extra columns of a realtime log, after the SPEC §5 columns.
pub const REALTIME_COLUMNS: [&str; 3] = ["cmd_seq", "cmd_age", "outage"];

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

/// Per-row realtime extras: which command was applied and whether the fallback was.
#[derive(Clone, Copy, Debug, Default)]
struct Applied {
    cmd_seq: u64,
    cmd_age: f64,
    outage: bool,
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
    if let Some(p) = settings.priority {
        set_fifo_priority(p)?;
    }
    let mut plant = PlantSide::new(cfg)?;
    std::fs::create_dir_all(out).map_err(|source| IpcError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let node = create_node("stewart-plant")?;
    let cleaned = cleanup_dead_nodes(&node);
    let names = &settings.names;
    if has_live_publisher::<StateMsg>(&node, &names.state)? {
        return Err(IpcError::InstanceBusy {
            instance: names.instance.clone(),
            role: "plant",
        });
    }
    let mut link: Link<StateMsg, CommandMsg> = Link::open(
        &node,
        &names.state,
        &names.state_event,
        &names.command,
        &names.command_event,
        settings.wait,
    )?;
    status!(
        "plant: instance {:?}, {} mode, {} wait, {} steps of {} s; state on {:?}",
        names.instance,
        settings.mode_name(),
        settings.wait_name(),
        plant.steps(),
        plant.dt(),
        names.state
    );
    let steps = plant.steps();
    let mut rows: Vec<Row> = Vec::with_capacity(steps as usize);
    let mut applied: Vec<Applied> = Vec::new();
    let mut stats = None;
    let run = match settings.mode {
        Mode::Lockstep => lockstep(&names.instance, &mut plant, &mut link, timeout, &mut rows),
        Mode::Realtime => {
            applied.reserve_exact(steps as usize);
            realtime(
                &mut plant,
                &mut link,
                settings,
                timeout,
                &mut rows,
                &mut applied,
            )
            .map(|(sig, s)| {
                stats = Some(s);
                sig
            })
        }
    };
    // The controller may leave now; then write whatever was run, also after a failure.
    let _ = link.notify(EVENT_FINISHED);
    drop(link);
    let log = out.join("trajectory.csv");
    write_log(
        &log,
        plant.columns(),
        &rows,
        settings.mode == Mode::Realtime,
        &applied,
    )?;
    let partial = out.join("PARTIAL");
    let reason = match &run {
        Err(e) => Some(e.to_string()),
        Ok(Some(sig)) => Some(format!("interrupted by signal {sig}")),
        Ok(None) => None,
    };
    match &reason {
        Some(r) => std::fs::write(&partial, format!("{r}\n")),
        None if partial.exists() => std::fs::remove_file(&partial),
        None => Ok(()),
    }
    .map_err(|source| IpcError::Io {
        path: partial.clone(),
        source,
    })?;
    if let Some(s) = &stats {
        let path = out.join("latency.csv");
        let mut f = std::fs::File::create(&path)
            .map(BufWriter::new)
            .map_err(|source| IpcError::Io {
                path: path.clone(),
                source,
            })?;
        s.write_csv(&mut f)
            .and_then(|()| f.flush())
            .map_err(|source| IpcError::Io { path, source })?;
    }
    let interrupted = run?;
    Ok(PlantReport {
        rows: rows.len() as u64,
        steps,
        interrupted,
        cleaned,
        realtime: stats,
        log,
    })
}

fn write_log(
    path: &Path,
    columns: &LogColumns,
    rows: &[Row],
    realtime: bool,
    applied: &[Applied],
) -> Result<(), IpcError> {
    let io = |source| IpcError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut out = BufWriter::with_capacity(1 << 20, std::fs::File::create(path).map_err(io)?);
    let mut header = columns.header();
    if realtime {
        header.extend(REALTIME_COLUMNS.iter().map(|c| c.to_string()));
    }
    writeln!(out, "{}", header.join(",")).map_err(io)?;
    for (k, row) in rows.iter().enumerate() {
        if realtime {
            let a = applied[k];
            columns.write_fields(row, &mut out).map_err(io)?;
            writeln!(out, ",{},{},{}", a.cmd_seq, a.cmd_age, u8::from(a.outage)).map_err(io)?;
        } else {
            columns.write_row(row, &mut out).map_err(io)?;
        }
    }
    out.flush().map_err(io)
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

/// Publishes `state` and waits (resending it every [`RESEND`]) for the command of its step.
fn exchange(
    link: &mut Link<StateMsg, CommandMsg>,
    state: &StateMsg,
    timeout: Duration,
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
    rows: &mut Vec<Row>,
) -> Result<Option<i32>, IpcError> {
    while !plant.done() {
        let state = plant.observe()?;
        let cmd = match exchange(link, &state, timeout)? {
            Ok(c) => c,
            Err(sig) => return Ok(Some(sig)),
        };
        check_hash(instance, plant, &cmd)?;
        rows.push(plant.advance(&cmd)?);
    }
    Ok(None)
}

/// Realtime: tick k is due at start + k·dt on the wall clock; the state is published then,
/// the newest command is applied half a period later at the latest.
fn realtime(
    plant: &mut PlantSide,
    link: &mut Link<StateMsg, CommandMsg>,
    settings: &Settings,
    timeout: Duration,
    rows: &mut Vec<Row>,
    applied: &mut Vec<Applied>,
) -> Result<(Option<i32>, RealtimeStats), IpcError> {
    let instance = settings.names.instance.as_str();
    let steps = plant.steps();
    let dt = plant.dt();
    let period = Duration::from_secs_f64(dt);
    let budget = period / 2;
    let timeout_steps = (settings.command_timeout.as_secs_f64() / dt).round() as u64;
    let mut latency: Vec<f64> = Vec::with_capacity(steps as usize);
    let mut jitter: Vec<f64> = Vec::with_capacity(steps as usize);
    let mut published: Vec<Instant> = Vec::with_capacity(steps as usize);
    let mut stats = RealtimeStats {
        steps: 0,
        ..RealtimeStats::default()
    };
    // Handshake: the clock starts once a controller answered step 0.
    let first = plant.observe()?;
    let mut newest = match exchange(link, &first, timeout)? {
        Ok(c) => c,
        Err(sig) => return Ok((Some(sig), stats)),
    };
    check_hash(instance, plant, &newest)?;
    let clock = PeriodicClock::new(Instant::now(), period);
    let mut interrupted = None;
    let mut last_outage = false;
    while !plant.done() {
        if let Some(sig) = signals::received() {
            interrupted = Some(sig);
            break;
        }
        let k = plant.step_index();
        let due = clock.deadline(k);
        let woke = sleep_until(due);
        jitter.push((woke - due).as_secs_f64() * 1e6);
        let state = plant.observe()?;
        link.send(&state)?;
        published.push(Instant::now());
        let apply_by = due + budget;
        let mut have_k = newest.seq == k;
        loop {
            while let Some(c) = link.try_recv()? {
                if c.seq <= newest.seq {
                    continue; // a repeat of a command already applied
                }
                check_hash(instance, plant, &c)?;
                // Latency counts late answers too, from the publication of their own state.
                if let Some(at) = published.get(c.seq as usize) {
                    latency.push(at.elapsed().as_secs_f64() * 1e6);
                }
                if c.seq == k {
                    have_k = true;
                } else if c.seq < k {
                    stats.late += 1;
                }
                newest = c;
            }
            if have_k || Instant::now() >= apply_by {
                break;
            }
            link.wait_until(apply_by)?;
        }
        if have_k {
            stats.on_time += 1;
        }
        let age_steps = k.saturating_sub(newest.seq);
        let outage = age_steps > timeout_steps;
        let cmd = if outage && settings.fallback == Fallback::Zero {
            CommandMsg {
                tau: [0.0; 6],
                tau_cmd: [0.0; 6],
                ..newest
            }
        } else {
            newest
        };
        if outage != last_outage {
            if outage {
                status!(
                    "plant: no command for {} s at t = {} s; applying fallback {}",
                    settings.command_timeout.as_secs_f64(),
                    state.t,
                    match settings.fallback {
                        Fallback::HoldLast => "hold_last",
                        Fallback::Zero => "zero",
                    }
                );
            } else {
                status!("plant: controller back at t = {} s; resuming", state.t);
            }
            last_outage = outage;
        }
        stats.fallback_steps += u64::from(outage);
        rows.push(plant.advance(&cmd)?);
        applied.push(Applied {
            cmd_seq: newest.seq,
            cmd_age: age_steps as f64 * dt,
            outage,
        });
        if Instant::now() > clock.deadline(k + 1) {
            stats.missed_deadlines += 1;
        }
    }
    stats.steps = rows.len() as u64;
    stats.missing = stats.steps.saturating_sub(stats.on_time + stats.late);
    stats.latency = Percentiles::of(&mut latency);
    stats.jitter = Percentiles::of(&mut jitter);
    Ok((interrupted, stats))
}
