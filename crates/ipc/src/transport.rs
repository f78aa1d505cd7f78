//! The iceoryx2 side of a process: a quiet node, the per-instance services, and a [`Link`]
//! that publishes one payload type, subscribes to the other, and waits for it.

use super::deadline::{SPINS_PER_YIELD, WakeMargin, sleep_before};
use super::errors::IpcError;
use super::wire::Wire;
use iceoryx2::node::NodeState;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use std::cell::Cell;
use std::fmt::Debug;
use std::time::{Duration, Instant};

/// How a process waits for the next message (`[runtime] wait`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WaitMode {
    /// Block on an iceoryx2 event that the sender raises after each message.
    Event,
    /// Busy-poll the subscriber (lowest latency, burns a core).
    Spin,
    /// Sleep until shortly before the next message is expected (a margin learned from the
    /// measured wake-up latency, see [`super::deadline::WakeMargin`]), then poll for at most
    /// [`SPIN_BUDGET`] past the expected time, then block on the event until it comes. With
    /// no expected time (an idle side) it blocks on the event like [`WaitMode::Event`].
    Hybrid,
}

/// Hybrid wait: how long a side polls past the moment its message was expected before it
/// falls back to blocking on the event.
pub const SPIN_BUDGET: Duration = Duration::from_micros(200);

/// Event id raised after a new sample was published.
pub const EVENT_SAMPLE: usize = 1;
/// Event id the plant raises once it has finished its run (the controller may exit).
pub const EVENT_FINISHED: usize = 2;

/// Shortest wait for an event; a shorter one only collects the pending events.
const MIN_EVENT_WAIT: Duration = Duration::from_micros(2);

/// Names of the four iceoryx2 services of one deployment instance.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServiceNames {
    /// Instance the names belong to.
    pub instance: String,
    /// Publish-subscribe service of [`stewart_sim::messages::StateMsg`] (plant → controller).
    pub state: String,
    /// Event service raised by the plant after each state.
    pub state_event: String,
    /// Publish-subscribe service of [`stewart_sim::messages::CommandMsg`] (controller → plant).
    pub command: String,
    /// Event service raised by the controller after each command.
    pub command_event: String,
}

impl ServiceNames {
    /// The service names of `instance`: `stewart/<instance>/{state,state_event,command,command_event}`.
    pub fn new(instance: &str) -> Result<Self, IpcError> {
        if stewart_config::names::check_name(instance).is_err() {
            return Err(IpcError::BadInstance {
                instance: instance.to_string(),
            });
        }
        Ok(Self {
            instance: instance.to_string(),
            state: format!("stewart/{instance}/state"),
            state_event: format!("stewart/{instance}/state_event"),
            command: format!("stewart/{instance}/command"),
            command_event: format!("stewart/{instance}/command_event"),
        })
    }
}

/// This process's iceoryx2 node (inter-process service flavour).
pub type IpcNode = Node<ipc::Service>;

/// Silences iceoryx2 below fatal errors: it warns when it runs without a config file and
/// logs errors about the resources of dead peers that the processes handle themselves.
/// `IOX2_LOG_LEVEL` still overrides.
pub fn quiet_iceoryx() {
    set_log_level_from_env_or(LogLevel::Fatal);
}

/// Creates this process's iceoryx2 node; signals are left to [`super::signals`].
pub fn create_node(name: &str) -> Result<Node<ipc::Service>, IpcError> {
    quiet_iceoryx();
    let node_name = NodeName::new(name).map_err(|e| IpcError::iox("node name", e))?;
    NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| IpcError::iox("creating node", e))
}

/// Removes the stale resources of dead nodes (e.g. after `kill -9`); returns how many were removed.
pub fn cleanup_dead_nodes(node: &Node<ipc::Service>) -> u64 {
    node.try_cleanup_dead_nodes().cleanups
}

/// Number of iceoryx2 nodes whose process is gone but whose resources remain.
pub fn count_dead_nodes(node: &Node<ipc::Service>) -> Result<usize, IpcError> {
    let mut dead = 0;
    Node::<ipc::Service>::list(node.config(), |state| {
        if let NodeState::Dead(_) = state {
            dead += 1;
        }
        CallbackProgression::Continue
    })
    .map_err(|e| IpcError::iox("listing nodes", e))?;
    Ok(dead)
}

fn service_name(name: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(name).map_err(|e| IpcError::iox(format!("service name {name:?}"), e))
}

/// Retries an open-or-create that races with the peer creating the same service.
fn retry<T, E: Debug>(what: &str, mut f: impl FnMut() -> Result<T, E>) -> Result<T, IpcError> {
    let mut last = None;
    for _ in 0..50 {
        match f() {
            Ok(v) => return Ok(v),
            Err(e) => last = Some(e),
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    Err(IpcError::iox(what, last))
}

/// Opens (or creates) the publish-subscribe service `name` of payload `T`.
pub fn pubsub_service<T: Debug + Copy + 'static>(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<PubSubFactory<ipc::Service, Wire<T>, ()>, IpcError>
where
    Wire<T>: ZeroCopySend,
{
    let sn = service_name(name)?;
    retry(&format!("opening service {name:?}"), || {
        node.service_builder(&sn)
            .publish_subscribe::<Wire<T>>()
            .enable_safe_overflow(true)
            .subscriber_max_buffer_size(8)
            .subscriber_max_borrowed_samples(2)
            .history_size(1)
            .max_publishers(4)
            .max_subscribers(4)
            .max_nodes(8)
            .open_or_create()
    })
}

/// Whether a live process publishes on the publish-subscribe service `name` of `T`.
pub fn has_live_publisher<T: Debug + Copy + 'static>(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<bool, IpcError>
where
    Wire<T>: ZeroCopySend,
{
    let sn = service_name(name)?;
    let exists = ipc::Service::does_exist(&sn, node.config(), MessagingPattern::PublishSubscribe)
        .map_err(|e| IpcError::iox("looking up service", e))?;
    if !exists {
        return Ok(false);
    }
    Ok(pubsub_service::<T>(node, name)?
        .dynamic_config()
        .number_of_publishers()
        > 0)
}

/// One side of a connection: publishes `Tx`, receives `Rx`, and wakes on the peer's events.
pub struct Link<Tx: Debug + Copy + 'static, Rx: Debug + Copy + 'static>
where
    Wire<Tx>: ZeroCopySend,
    Wire<Rx>: ZeroCopySend,
{
    publisher: Publisher<ipc::Service, Wire<Tx>, ()>,
    subscriber: Subscriber<ipc::Service, Wire<Rx>, ()>,
    rx_service: PubSubFactory<ipc::Service, Wire<Rx>, ()>,
    notifier: Notifier<ipc::Service>,
    listener: Listener<ipc::Service>,
    wait: WaitMode,
    finished: bool,
    rx_name: String,
    spins: u32,
    /// Hybrid: when the next message is expected (set by [`Self::send`] and [`Self::expect_at`]).
    expected: Cell<Option<Instant>>,
    /// Hybrid: the learned lead of the poll over the expected arrival.
    margin: WakeMargin,
}

impl<Tx: Debug + Copy + 'static, Rx: Debug + Copy + 'static> Link<Tx, Rx>
where
    Wire<Tx>: ZeroCopySend,
    Wire<Rx>: ZeroCopySend,
{
    /// Connects to the services: publish on `tx`, raise `tx_event`, subscribe `rx`, listen `rx_event`.
    pub fn open(
        node: &Node<ipc::Service>,
        tx: &str,
        tx_event: &str,
        rx: &str,
        rx_event: &str,
        wait: WaitMode,
    ) -> Result<Self, IpcError> {
        let tx_service = pubsub_service::<Tx>(node, tx)?;
        let rx_service = pubsub_service::<Rx>(node, rx)?;
        let publisher = tx_service
            .publisher_builder()
            .create()
            .map_err(|e| IpcError::iox(format!("publisher on {tx:?}"), e))?;
        let subscriber = rx_service
            .subscriber_builder()
            .create()
            .map_err(|e| IpcError::iox(format!("subscriber on {rx:?}"), e))?;
        let event = |name: &str| {
            let sn = service_name(name)?;
            retry(&format!("opening event {name:?}"), || {
                node.service_builder(&sn)
                    .event()
                    .max_notifiers(4)
                    .max_listeners(4)
                    .max_nodes(8)
                    .open_or_create()
            })
        };
        let notifier = event(tx_event)?
            .notifier_builder()
            .create()
            .map_err(|e| IpcError::iox(format!("notifier on {tx_event:?}"), e))?;
        let listener = event(rx_event)?
            .listener_builder()
            .create()
            .map_err(|e| IpcError::iox(format!("listener on {rx_event:?}"), e))?;
        if wait == WaitMode::Hybrid {
            // The hybrid wait sleeps until a margin before the next message: the default timer
            // slack of 50 µs would widen every sleep's overshoot, and so the margin spun away.
            // SAFETY: PR_SET_TIMERSLACK only changes this thread's timer slack.
            unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong) };
        }
        Ok(Self {
            publisher,
            subscriber,
            rx_service,
            notifier,
            listener,
            wait,
            finished: false,
            rx_name: rx.to_string(),
            spins: 0,
            expected: Cell::new(None),
            margin: WakeMargin::new(),
        })
    }

    /// Publishes `msg` (zero-copy loan) and, in event and hybrid mode, wakes the peer. In
    /// hybrid mode the answer is expected at once: a wait right after polls first.
    #[inline]
    pub fn send(&self, msg: &Tx) -> Result<(), IpcError> {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| IpcError::iox("loan", e))?;
        sample
            .write_payload(Wire(*msg))
            .send()
            .map_err(|e| IpcError::iox("send", e))?;
        match self.wait {
            WaitMode::Event => self.notify(EVENT_SAMPLE)?,
            WaitMode::Hybrid => {
                self.notify(EVENT_SAMPLE)?;
                self.expected.set(Some(Instant::now()));
            }
            WaitMode::Spin => {}
        }
        Ok(())
    }

    /// Hybrid: the next message is due at `at` (e.g. the next period of a periodic sender);
    /// the wait blocks until the learned margin before it, then polls. Other modes ignore it.
    #[inline]
    pub fn expect_at(&self, at: Instant) {
        self.expected.set(Some(at));
    }

    /// The hybrid wait's current margin (how long before an expected message it polls).
    pub fn margin(&self) -> Duration {
        self.margin.margin()
    }

    /// Raises event `id` on this side's event service.
    pub fn notify(&self, id: usize) -> Result<(), IpcError> {
        self.notifier
            .notify_with_custom_event_id(EventId::new(id))
            .map(|_| ())
            .map_err(|e| IpcError::iox("notify", e))
    }

    /// Takes the next received message, if any, without waiting.
    #[inline]
    pub fn try_recv(&self) -> Result<Option<Rx>, IpcError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => Ok(Some(sample.0)),
            Ok(None) => Ok(None),
            Err(e) => Err(IpcError::iox("receive", e)),
        }
    }

    /// Waits until a message may be there or `deadline` passes (event: block on the
    /// listener; spin: return at once; hybrid: block until the margin before the expected
    /// message, poll until [`SPIN_BUDGET`] after it, then block). Returns early on the peer's
    /// finished event.
    #[inline]
    pub fn wait_until(&mut self, deadline: Instant) -> Result<(), IpcError> {
        match self.wait {
            WaitMode::Spin => {
                self.spin_once();
                Ok(())
            }
            WaitMode::Event => self.block_until(deadline).map(|_| ()),
            WaitMode::Hybrid => {
                let now = Instant::now();
                let Some(expected) = self.expected.get() else {
                    return self.block_until(deadline).map(|_| ());
                };
                let lead = self.margin.margin();
                if deadline + lead < expected {
                    // The caller gives up before the message is due: an event wait.
                    self.block_until(deadline)?;
                } else if now + lead < expected {
                    // Too early: sleep like the plant's clock until the margin before it. A
                    // timed event wait would do, but its timeout (SO_RCVTIMEO) is rounded up
                    // to the kernel tick, far coarser than the margin; nanosleep is not.
                    sleep_before(expected, &mut self.margin);
                } else if now < expected + SPIN_BUDGET {
                    self.spin_once();
                } else {
                    // Nothing came within the budget: fall back to blocking.
                    self.expected.set(None);
                    self.block_until(deadline)?;
                }
                Ok(())
            }
        }
    }

    /// One poll of the spin loop; on a machine with more runnable threads than cores a pure
    /// spin can hold the core the peer needs for a whole time slice, so yield now and then.
    #[inline]
    pub fn spin_once(&mut self) {
        self.spins = self.spins.wrapping_add(1);
        if self.spins % SPINS_PER_YIELD == 0 {
            std::thread::yield_now();
        } else {
            std::hint::spin_loop();
        }
    }

    /// Blocks on the listener until an event or `deadline`; true if no event was collected
    /// (a timeout, or a wake-up that found nothing).
    ///
    /// The wait is a `ppoll(2)` on the listener's socket, not the listener's own timed wait:
    /// iceoryx2 0.10 hands that timeout to `SO_RCVTIMEO`, which the kernel rounds up to whole
    /// ticks (a 100-µs timeout measured 8 ms on this VM, HZ = 250), so a plant waiting half a
    /// period for a command that never came slept through eight periods. `ppoll` times out on
    /// a high-resolution timer (to within the thread's timer slack). The events are then
    /// collected without blocking.
    #[inline]
    fn block_until(&mut self, deadline: Instant) -> Result<bool, IpcError> {
        let now = Instant::now();
        if deadline < now + MIN_EVENT_WAIT {
            self.drain_events()?;
            return Ok(false);
        }
        let wait = deadline - now;
        let timeout = libc::timespec {
            tv_sec: wait.as_secs().min(i32::MAX as u64) as libc::time_t,
            tv_nsec: wait.subsec_nanos() as libc::c_long,
        };
        // SAFETY: the descriptor is the listener's socket, open for the listener's lifetime
        // (which outlives this call); it is only polled here, never closed or read.
        let fd = unsafe { self.listener.file_descriptor().native_handle() };
        let mut poll = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd, a valid timespec, no signal mask change.
        let ready = unsafe { libc::ppoll(&mut poll, 1, &timeout, std::ptr::null()) };
        if ready < 0 {
            let err = std::io::Error::last_os_error();
            if err.kind() == std::io::ErrorKind::Interrupted {
                // A signal cut the wait short: the caller looks at `signals::received()`.
                return Ok(false);
            }
            return Err(IpcError::iox("listener poll", err));
        }
        if poll.revents & (libc::POLLERR | libc::POLLHUP | libc::POLLNVAL) != 0 {
            // A broken socket would make every poll return at once: a busy loop, not a wait.
            return Err(IpcError::iox(
                "listener poll",
                format!("the listener's socket reports {:#x}", poll.revents),
            ));
        }
        let mut finished = false;
        let mut any = false;
        let collected = self.listener.try_wait(|ev| {
            any = true;
            finished |= ev.id.as_value() == EVENT_FINISHED;
        });
        self.finished |= finished;
        match collected {
            Ok(_) => Ok(!any),
            Err(ListenerWaitError::InterruptSignal) => Ok(false),
            Err(e) => Err(IpcError::iox("listener try_wait", e)),
        }
    }

    /// Collects pending events without blocking (records the peer's finished event).
    pub fn drain_events(&mut self) -> Result<(), IpcError> {
        let mut finished = false;
        let collected = self
            .listener
            .try_wait(|ev| finished |= ev.id.as_value() == EVENT_FINISHED);
        self.finished |= finished;
        match collected {
            // A signal cut the read short: the caller looks at `signals::received()`.
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
            Err(e) => Err(IpcError::iox("listener try_wait", e)),
        }
    }

    /// Whether the peer announced that it finished its run.
    pub fn peer_finished(&self) -> bool {
        self.finished
    }

    /// Number of publishers on the receiving service (0: the peer is not there).
    pub fn peer_publishers(&self) -> usize {
        self.rx_service.dynamic_config().number_of_publishers()
    }

    /// Name of the service this side receives on.
    pub fn rx_name(&self) -> &str {
        &self.rx_name
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use stewart_sim::messages::{CommandMsg, StateMsg};

    fn pair(test: &str) -> (Node<ipc::Service>, ServiceNames) {
        let names = ServiceNames::new(&format!("unit-{}-{test}", std::process::id())).unwrap();
        (create_node("stewart-unit").unwrap(), names)
    }

    /// The plant's side of the instance `n`, event wait.
    fn plant_link(node: &Node<ipc::Service>, n: &ServiceNames) -> Link<StateMsg, CommandMsg> {
        Link::open(
            node,
            &n.state,
            &n.state_event,
            &n.command,
            &n.command_event,
            WaitMode::Event,
        )
        .unwrap()
    }

    #[test]
    fn an_event_wait_shorter_than_a_microsecond_returns() {
        // Regression: a sub-microsecond timeout became SO_RCVTIMEO = 0, which blocks forever.
        let (done_tx, done_rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let (node, n) = pair("short");
            let mut link: Link<StateMsg, CommandMsg> = plant_link(&node, &n);
            for ns in [0, 1, 300, 999, 1500] {
                link.wait_until(Instant::now() + Duration::from_nanos(ns))
                    .unwrap();
            }
            done_tx.send(()).unwrap();
        });
        assert!(
            done_rx.recv_timeout(Duration::from_secs(10)).is_ok(),
            "a short event wait blocked"
        );
    }

    /// A timed event wait ends near its deadline, not at the kernel tick: iceoryx2's own
    /// timed wait (SO_RCVTIMEO) turned every 300-µs wait into 8 ms on a HZ = 250 kernel. The
    /// fastest of 20 waits is taken, which load can only lengthen.
    #[test]
    fn a_timed_event_wait_ends_near_its_deadline() {
        let (node, n) = pair("timed");
        let mut link: Link<StateMsg, CommandMsg> = plant_link(&node, &n);
        let fastest = (0..20)
            .map(|_| {
                let start = Instant::now();
                link.wait_until(start + Duration::from_micros(300)).unwrap();
                start.elapsed()
            })
            .min()
            .unwrap();
        assert!(
            fastest >= Duration::from_micros(290),
            "returned early: {fastest:?}"
        );
        assert!(fastest < Duration::from_millis(2), "overslept: {fastest:?}");
    }

    #[test]
    fn a_message_goes_across_and_wakes_the_peer() {
        let (node, n) = pair("across");
        let mut plant: Link<StateMsg, CommandMsg> = plant_link(&node, &n);
        let mut ctrl: Link<CommandMsg, StateMsg> = Link::open(
            &node,
            &n.command,
            &n.command_event,
            &n.state,
            &n.state_event,
            WaitMode::Event,
        )
        .unwrap();
        let state = StateMsg {
            seq: 7,
            t: 0.007,
            q: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            ..StateMsg::default()
        };
        plant.send(&state).unwrap();
        ctrl.wait_until(Instant::now() + Duration::from_secs(5))
            .unwrap();
        assert_eq!(ctrl.try_recv().unwrap(), Some(state));
        assert_eq!(ctrl.try_recv().unwrap(), None);
        assert_eq!(ctrl.peer_publishers(), 1);
        plant.notify(EVENT_FINISHED).unwrap();
        ctrl.drain_events().unwrap();
        assert!(ctrl.peer_finished());
        let cmd = CommandMsg {
            seq: 7,
            tau: [0.5; 6],
            ..CommandMsg::default()
        };
        ctrl.send(&cmd).unwrap();
        plant
            .wait_until(Instant::now() + Duration::from_secs(5))
            .unwrap();
        assert_eq!(plant.try_recv().unwrap(), Some(cmd));
        drop(plant);
        assert_eq!(
            ctrl.peer_publishers(),
            0,
            "a dropped peer leaves the service"
        );
    }
}
