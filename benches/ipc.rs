//! `ipc/round_trip`: one StateMsg out and one CommandMsg back across two processes over
//! iceoryx2, with busy-spin and with event wake-ups (SPEC §7). The bench re-executes itself
//! with `STEWART_IPC_ECHO=<instance>,<spin|event>` to become the echo peer.

use criterion::{Criterion, criterion_group};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use stewart_runtime::ipc::transport::{IpcNode, ServiceNames, create_node};
use stewart_runtime::ipc::{Link, WaitMode};
use stewart_runtime::messages::{CommandMsg, StateMsg};

const ECHO_ENV: &str = "STEWART_IPC_ECHO";

fn mode_name(wait: WaitMode) -> &'static str {
    match wait {
        WaitMode::Spin => "spin",
        WaitMode::Event => "event",
    }
}

/// The echo peer: answers every state with a command of the same seq until the bench leaves.
fn run_echo(spec: &str) {
    let (instance, mode) = spec
        .split_once(',')
        .expect("STEWART_IPC_ECHO=<instance>,<mode>");
    let wait = if mode == "spin" {
        WaitMode::Spin
    } else {
        WaitMode::Event
    };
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
            let cmd = CommandMsg {
                seq: state.seq,
                t: state.t,
                ..CommandMsg::default()
            };
            link.send(&cmd).expect("send");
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
    fn start(wait: WaitMode) -> Peer {
        let instance = format!("bench-{}-{}", mode_name(wait), std::process::id());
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
            .env(ECHO_ENV, format!("{instance},{}", mode_name(wait)))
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
    for wait in [WaitMode::Spin, WaitMode::Event] {
        let mut peer = Peer::start(wait);
        group.bench_function(mode_name(wait), |b| b.iter(|| peer.round_trip()));
    }
    group.finish();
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
}
