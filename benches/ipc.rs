//! `ipc/round_trip`: one StateMsg out and one CommandMsg back across two processes over
//! iceoryx2, with busy-spin, event and hybrid wake-ups (SPEC §7). The bench re-executes itself
//! with `STEWART_IPC_ECHO=<instance>,<spin|event|hybrid>[,<period µs>]` to become the echo peer.
//!
//! After the criterion group, `ipc/periodic` runs 2000 round trips at 1 kHz per wait mode, as
//! a realtime deployment does, and prints the median and p99 round trip and the CPU time each
//! process burned (from /proc/<pid>/stat utime + stime), as a share of one core.

use criterion::{Criterion, criterion_group};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use stewart_ipc::deadline::{Phase, WakeMargin, sleep_until};
use stewart_ipc::transport::{IpcNode, ServiceNames, create_node};
use stewart_ipc::{Link, WaitMode};
use stewart_sim::messages::{CommandMsg, StateMsg};

const ECHO_ENV: &str = "STEWART_IPC_ECHO";

fn mode_name(wait: WaitMode) -> &'static str {
    match wait {
        WaitMode::Spin => "spin",
        WaitMode::Event => "event",
        WaitMode::Hybrid => "hybrid",
    }
}

/// CPU time (user + system) of process `pid` so far, from /proc/<pid>/stat.
fn cpu_time(pid: u32) -> Duration {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).expect("/proc/<pid>/stat");
    // The command name may hold spaces; the fields after its closing parenthesis do not.
    let rest = &stat[stat.rfind(')').expect("stat format") + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of stat, 12 and 13 after the name and state.
    let ticks: u64 =
        fields[11].parse::<u64>().expect("utime") + fields[12].parse::<u64>().expect("stime");
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) }.max(1) as u64;
    Duration::from_nanos(ticks * 1_000_000_000 / hz)
}

/// The echo peer: answers every state with a command of the same seq until the bench leaves.
fn run_echo(spec: &str) {
    let mut parts = spec.split(',');
    let (Some(instance), Some(mode)) = (parts.next(), parts.next()) else {
        panic!("STEWART_IPC_ECHO=<instance>,<mode>[,<period us>]");
    };
    let wait = match mode {
        "spin" => WaitMode::Spin,
        "hybrid" => WaitMode::Hybrid,
        _ => WaitMode::Event,
    };
    // A periodic bench sends state k at start + k·period: the echo learns that phase.
    let mut phase = parts
        .next()
        .map(|us| Phase::new(Duration::from_micros(us.parse().expect("period µs"))));
    let names = ServiceNames::new(instance).expect("instance");
    let node = create_node("stewart-bench-echo").expect("node");
    let mut link: Link<CommandMsg, StateMsg> = Link::open(
        &node,
        &names.command,
        &names.command_event,
        &names.state,
        &names.state_event,
        wait,
    )
    .expect("echo link");
    let mut seen_peer = false;
    let mut last_check = Instant::now();
    loop {
        while let Some(state) = link.try_recv().expect("receive") {
            let arrived = Instant::now();
            let cmd = CommandMsg {
                seq: state.seq,
                t: state.t,
                ..CommandMsg::default()
            };
            link.send(&cmd).expect("send");
            if let Some(p) = phase.as_mut() {
                p.arrived(state.seq, arrived);
                if let Some(next) = p.due(state.seq + 1) {
                    link.expect_at(next);
                }
            }
        }
        link.wait_until(Instant::now() + Duration::from_millis(50))
            .expect("wait");
        if last_check.elapsed() > Duration::from_millis(100) {
            last_check = Instant::now();
            let peers = link.peer_publishers();
            seen_peer |= peers > 0;
            if seen_peer && peers == 0 {
                return;
            }
        }
    }
}

struct Peer {
    child: Child,
    link: Link<StateMsg, CommandMsg>,
    _node: IpcNode,
    seq: u64,
}

impl Peer {
    fn start(wait: WaitMode, period_us: Option<u64>) -> Peer {
        let instance = format!(
            "bench-{}-{}-{}",
            mode_name(wait),
            period_us.unwrap_or(0),
            std::process::id()
        );
        let names = ServiceNames::new(&instance).expect("instance");
        let node = create_node("stewart-bench").expect("node");
        let link = Link::open(
            &node,
            &names.state,
            &names.state_event,
            &names.command,
            &names.command_event,
            wait,
        )
        .expect("bench link");
        let child = Command::new(std::env::current_exe().expect("current exe"))
            .env(
                ECHO_ENV,
                match period_us {
                    Some(us) => format!("{instance},{},{us}", mode_name(wait)),
                    None => format!("{instance},{}", mode_name(wait)),
                },
            )
            .stdin(Stdio::null())
            .spawn()
            .expect("spawn echo peer");
        let mut peer = Peer {
            child,
            link,
            _node: node,
            seq: 0,
        };
        // Until the echo is connected, states go nowhere; resend until one comes back.
        let give_up = Instant::now() + Duration::from_secs(20);
        loop {
            peer.seq += 1;
            let s = StateMsg {
                seq: peer.seq,
                ..StateMsg::default()
            };
            peer.link.send(&s).expect("send");
            let retry = Instant::now() + Duration::from_millis(20);
            while Instant::now() < retry {
                if let Some(c) = peer.link.try_recv().expect("receive") {
                    if c.seq == peer.seq {
                        return peer;
                    }
                }
                peer.link.wait_until(retry).expect("wait");
            }
            assert!(Instant::now() < give_up, "echo peer did not answer");
        }
    }

    /// One round trip: publish a state, wait for the command that answers it.
    #[inline]
    fn round_trip(&mut self) {
        self.seq += 1;
        self.round_trip_of(self.seq);
    }

    /// A round trip of the state `seq`.
    #[inline]
    fn round_trip_of(&mut self, seq: u64) {
        self.seq = seq;
        let s = StateMsg {
            seq: self.seq,
            ..StateMsg::default()
        };
        self.link.send(&s).expect("send");
        let give_up = Instant::now() + Duration::from_secs(5);
        loop {
            if let Some(c) = self.link.try_recv().expect("receive") {
                if c.seq == self.seq {
                    return;
                }
            }
            self.link.wait_until(give_up).expect("wait");
            assert!(Instant::now() < give_up, "echo peer stopped answering");
        }
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn round_trip(c: &mut Criterion) {
    let mut group = c.benchmark_group("ipc/round_trip");
    for wait in [WaitMode::Spin, WaitMode::Event, WaitMode::Hybrid] {
        let mut peer = Peer::start(wait, None);
        group.bench_function(mode_name(wait), |b| b.iter(|| peer.round_trip()));
    }
    group.finish();
}

/// Round trips at 1 kHz for 2 s per wait mode: the round-trip percentiles and the CPU share
/// of one core each process burned (bench side: waking on the period and waiting for the
/// answer; echo side: waiting for the next state), printed one line per mode.
fn periodic() {
    const PERIOD_US: u64 = 1000;
    const TICKS: u64 = 2000;
    println!(
        "ipc/periodic: {TICKS} round trips at 1 kHz per wait mode (load {})",
        std::fs::read_to_string("/proc/loadavg")
            .unwrap_or_default()
            .trim()
    );
    for wait in [WaitMode::Spin, WaitMode::Event, WaitMode::Hybrid] {
        let mut peer = Peer::start(wait, Some(PERIOD_US));
        let period = Duration::from_micros(PERIOD_US);
        let mut margin = WakeMargin::new();
        let me = std::process::id();
        let echo = peer.child.id();
        let (cpu_me, cpu_echo) = (cpu_time(me), cpu_time(echo));
        let start = Instant::now() + period;
        let mut trips = Vec::with_capacity(TICKS as usize);
        // The echo's phase counts from seq 0 at `start`: shift past the warm-up sequence numbers.
        let first = peer.seq + 1;
        for k in 0..TICKS {
            sleep_until(start + period * k as u32, &mut margin);
            let t = Instant::now();
            peer.round_trip_of(first + k);
            trips.push(t.elapsed().as_secs_f64() * 1e6);
        }
        let wall = start.elapsed().as_secs_f64();
        let share = |d: Duration| 100.0 * d.as_secs_f64() / wall;
        let (me_cpu, echo_cpu) = (cpu_time(me) - cpu_me, cpu_time(echo) - cpu_echo);
        trips.sort_by(f64::total_cmp);
        let at = |q: f64| trips[((q * trips.len() as f64) as usize).min(trips.len() - 1)];
        println!(
            "ipc/periodic/{:<6} round trip p50 {:7.1} us  p99 {:7.1} us   CPU: bench side {:5.1} %, echo {:5.1} % of a core",
            mode_name(wait),
            at(0.5),
            at(0.99),
            share(me_cpu),
            share(echo_cpu)
        );
    }
}

criterion_group!(benches, round_trip);

fn main() {
    if let Ok(spec) = std::env::var(ECHO_ENV) {
        run_echo(&spec);
        return;
    }
    benches();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
    periodic();
}
