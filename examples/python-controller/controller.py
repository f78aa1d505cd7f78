#!/usr/bin/env python3
"""The fixed-gain sliding mode controller of the SPEC (§2 model, §3 law) as an outside process.

`stewart deploy --controller-command "python3 examples/python-controller/controller.py"`
starts it in place of `stewart controller`. It uses only what the guide's "Processes over
iceoryx2" page (docs/processes.md) documents: the four services of the instance, the event ids, and the
byte layout of `stewart::StateMsg` and `stewart::CommandMsg`. Everything else comes from the
environment deploy sets and from the run's config file:

  STEWART_INSTANCE  the instance name (services `stewart/<instance>/...`)
  STEWART_CONFIG    the run config (TOML), for geometry, mass, inertia, gravity, gains, ...
  STEWART_MODE      lockstep or realtime (the answer is the same in both)
  STEWART_WAIT      event (default) or spin
  STEWART_TIMEOUT   seconds to wait for a plant before giving up (default 10)

It answers each state with the command for that step and exits 0 when the plant signals
that it finished, 1 with a message on stderr on any error (a bad config, no plant, a lost
plant, a singular Jacobian), and 130 on SIGINT or SIGTERM.
"""

import ctypes
import math
import os
import signal
import sys
import time
import tomllib

import iceoryx2 as iox2
import numpy as np

# ---------------------------------------------------------------------------------------
# Payloads: the table of docs/processes.md (repr(C), host byte order, alignment 8, no padding).

F64x6 = ctypes.c_double * 6


class StateMsg(ctypes.Structure):
    """Plant -> controller: the state at control step `seq` (168 bytes)."""

    _fields_ = [
        ("seq", ctypes.c_uint64),
        ("config_hash", ctypes.c_uint64),
        ("t", ctypes.c_double),
        ("q", F64x6),
        ("qd", F64x6),
        ("legs", F64x6),
    ]

    @staticmethod
    def type_name():
        """The iceoryx2 type name the Rust side registers."""
        return "stewart::StateMsg"


class CommandMsg(ctypes.Structure):
    """Controller -> plant: the command for step `seq`, its diagnostics and the state
    estimate it used (360 bytes; this controller reads the true state, so no estimate: NaN)."""

    _fields_ = [
        ("seq", ctypes.c_uint64),
        ("config_hash", ctypes.c_uint64),
        ("t", ctypes.c_double),
        ("tau", F64x6),
        ("tau_cmd", F64x6),
        ("sigma", F64x6),
        ("alpha", F64x6),
        ("gamma", F64x6),
        ("qhat", F64x6),
        ("qdhat", F64x6),
    ]

    @staticmethod
    def type_name():
        """The iceoryx2 type name the Rust side registers."""
        return "stewart::CommandMsg"


assert ctypes.sizeof(StateMsg) == 168 and ctypes.alignment(StateMsg) == 8
assert ctypes.sizeof(CommandMsg) == 360 and ctypes.alignment(CommandMsg) == 8
assert CommandMsg.sigma.offset == 120 and CommandMsg.gamma.offset == 216
assert CommandMsg.qhat.offset == 264 and CommandMsg.qdhat.offset == 312

EVENT_SAMPLE = 1  # raised after each published sample (event wait mode)
EVENT_FINISHED = 2  # raised by the plant once its run is over
LIVENESS_CHECK = 0.1  # s between checks that the plant is still there
SINGULAR_RATIO = 1e-9  # smallest/largest singular value of J^T below which J is singular


class Fatal(Exception):
    """An error that ends the controller with exit code 1 and this message."""


# ---------------------------------------------------------------------------------------
# Config: the keys of SPEC §8 that the controller needs, with the same defaults.

PLANT_DEFAULTS = {
    "base_radius": 0.20,
    "platform_radius": 0.10,
    "base_joint_spacing_deg": 20.0,
    "platform_joint_spacing_deg": 100.0,
    "mass": 1.1324,
    "inertia": [0.0025, 0.0025, 0.005],
    "gravity": 9.81,
    "force_limit": 100.0,
}
# Keys that change the controller's model and that this controller does not implement.
PLANT_UNSUPPORTED = ("base_anchors", "platform_anchors", "com_offset")


def number(table, key, path, default=None, positive=False):
    """table[key] as a finite float (or `default` when absent); errors name the key path."""
    value = table.get(key, default)
    if value is None:
        raise Fatal(f"{path}.{key}: missing")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise Fatal(f"{path}.{key}: expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or (positive and value <= 0.0):
        raise Fatal(f"{path}.{key}: must be finite{' and > 0' if positive else ''}, got {value}")
    return value


def vector(table, key, path, n, default, positive=False):
    """table[key] as n finite floats (or `default`); errors name the key path and index."""
    value = table.get(key, default)
    if not isinstance(value, list) or len(value) != n:
        raise Fatal(f"{path}.{key}: expected {n} numbers, got {value!r}")
    out = np.empty(n)
    for i, v in enumerate(value):
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        if not ok or (positive and v <= 0):
            raise Fatal(f"{path}.{key}[{i}]: must be finite{' and > 0' if positive else ''}, got {v!r}")
        out[i] = v
    return out


def table(cfg, key, path):
    """cfg[key] as a table ({} when absent)."""
    value = cfg.get(key, {})
    if not isinstance(value, dict):
        raise Fatal(f"{path}{key}: expected a table")
    return value


def expect_type(tab, path, allowed, default=None):
    """The `type` of a table, refused unless it is one this controller implements."""
    kind = tab.get("type", default)
    if kind not in allowed:
        raise Fatal(
            f"{path}.type: {kind!r} is not supported by the Python controller "
            f"(it implements {', '.join(repr(a) for a in allowed)})"
        )
    return kind


class Params:
    """Everything the controller takes from the run config."""

    def __init__(self, cfg):
        sim = table(cfg, "simulation", "")
        self.dt = number(sim, "dt", "simulation", positive=True)
        plant = table(cfg, "plant", "")
        expect_type(plant, "plant", ["stewart_platform"])
        for key in PLANT_UNSUPPORTED:
            if key in plant:
                raise Fatal(f"plant.{key}: not supported by the Python controller")
        p = lambda key, positive=True: number(plant, key, "plant", PLANT_DEFAULTS[key], positive)
        self.ra, self.rb = p("base_radius"), p("platform_radius")
        self.theta_a = math.radians(p("base_joint_spacing_deg", False))
        self.theta_b = math.radians(p("platform_joint_spacing_deg", False))
        self.mass = p("mass")
        self.inertia = vector(plant, "inertia", "plant", 3, PLANT_DEFAULTS["inertia"], True)
        self.gravity = p("gravity", False)
        self.force_limit = p("force_limit")
        sensor = table(cfg, "sensor", "")
        if sensor:
            expect_type(sensor, "sensor", ["ideal"])
        self.reference = Reference(table(cfg, "reference", ""))
        self._controller(table(cfg, "controller", ""))

    def _controller(self, ctl):
        expect_type(ctl, "controller", ["sliding_mode"])
        law = ctl.get("reaching_law", {"type": "linear"})
        if not isinstance(law, dict):
            raise Fatal("controller.reaching_law: expected a table")
        expect_type(law, "controller.reaching_law", ["linear"], "linear")
        if ctl.get("hold_compensation", False):
            raise Fatal("controller.hold_compensation: not supported by the Python controller")
        nominal = table(ctl, "nominal", "controller.")
        for key in nominal:
            if key not in ("mass_scale", "inertia_scale"):
                raise Fatal(f"controller.nominal.{key}: not supported by the Python controller")
        self.mass *= number(nominal, "mass_scale", "controller.nominal", 1.0, True)
        self.inertia *= number(nominal, "inertia_scale", "controller.nominal", 1.0, True)
        if "force_limit" in ctl:
            self.force_limit = number(ctl, "force_limit", "controller", positive=True)
        sched = table(ctl, "scheduler", "controller.")
        expect_type(sched, "controller.scheduler", ["fixed"])
        path = "controller.scheduler"
        self.alpha = vector(sched, "alpha", path, 6, [5.0] * 6, positive=True)
        self.gamma = vector(sched, "gamma", path, 6, [50.0] * 6, positive=True)


class Reference:
    """q_ref(t) with its analytic derivatives: SPEC §4's `paper` trajectory or `hold`."""

    def __init__(self, ref):
        self.kind = expect_type(ref, "reference", ["paper", "hold"])
        if self.kind == "paper":
            self.a = number(ref, "translation_amplitude", "reference", 0.06)
            self.b = number(ref, "rotation_amplitude", "reference", 0.5)
            self.z0 = number(ref, "center_z", "reference", 0.25)
        else:
            self.pose = vector(ref, "pose", "reference", 6, None)

    def sample(self, t):
        """(q_ref, q̇_ref, q̈_ref) at time t."""
        if self.kind == "hold":
            return self.pose, np.zeros(6), np.zeros(6)
        a, b, w, wr = self.a, self.b, 0.5 * math.pi, 0.25 * math.pi
        s, c = math.sin(w * t), math.cos(w * t)
        sr, cr = math.sin(wr * t), math.cos(wr * t)
        q = np.array([a * s, a * c, self.z0 + a * s, b * sr, b * sr, b * sr])
        qd = np.array([a * w * c, -a * w * s, a * w * c] + [b * wr * cr] * 3)
        qdd = np.array([-a * w * w * s, -a * w * w * c, -a * w * w * s] + [-b * wr * wr * sr] * 3)
        return q, qd, qdd


# ---------------------------------------------------------------------------------------
# Model (SPEC §2) and law (SPEC §3).


def anchors(radius, spacing):
    """Joint positions on a circle: λi = (2i−1)π/3 − θ/2 for i = 1, 3, 5, λi = λi−1 + θ."""
    lam = []
    for i in (1, 3, 5):
        first = (2 * i - 1) * math.pi / 3 - spacing / 2
        lam += [first, first + spacing]
    lam = np.array(lam)
    return np.stack([radius * np.cos(lam), radius * np.sin(lam), np.zeros(6)], axis=1)


class SlidingMode:
    """σ = α∘e + ė, Q = M(q̈_ref + α∘ė + Γ∘σ) + C q̇ + G, τ_cmd = J⁻ᵀQ, τ = clamp(τ_cmd)."""

    def __init__(self, p):
        self.p = p
        self.base = anchors(p.ra, p.theta_a)  # a_i, frame A
        self.platform = anchors(p.rb, p.theta_b)  # b_i^B, platform frame
        self.inertia_b = np.diag(p.inertia)

    def terms(self, q, qd):
        """M(q), C(q, q̇)q̇, G and J(q) of SPEC §2."""
        phi, theta, psi = q[3:]
        cf, sf = math.cos(phi), math.sin(phi)
        ct, st = math.cos(theta), math.sin(theta)
        cp, sp = math.cos(psi), math.sin(psi)
        rz = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
        ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
        rx = np.array([[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]])
        r = rz @ ry @ rx
        e = np.array([[cp * ct, -sp, 0.0], [sp * ct, cp, 0.0], [-st, 0.0, 1.0]])
        td, pd = qd[4], qd[5]  # Ė = ∂E/∂θ·θ̇ + ∂E/∂ψ·ψ̇
        e_dot = np.array(
            [
                [-sp * pd * ct - cp * st * td, -cp * pd, 0.0],
                [cp * pd * ct - sp * st * td, -sp * pd, 0.0],
                [-ct * td, 0.0, 0.0],
            ]
        )
        b = self.platform @ r.T  # b_i = R b_i^B, one per row
        legs = q[:3] + b - self.base  # L_i = p + R b_i^B − a_i
        lengths = np.linalg.norm(legs, axis=1)
        if not np.all(lengths > 1e-9):
            raise Fatal(f"a leg has zero length at q = {q.tolist()}")
        s = legs / lengths[:, None]
        j1 = np.hstack([s, np.cross(b, s)])  # rows [ŝ_iᵀ, (b_i × ŝ_i)ᵀ]
        t = np.eye(6)
        t[3:, 3:] = e
        jac = j1 @ t  # J = J1·blockdiag(I, E)
        inertia_a = r @ self.inertia_b @ r.T
        eta_d = qd[3:]
        omega = e @ eta_d
        mass = np.zeros((6, 6))
        mass[:3, :3] = self.p.mass * np.eye(3)
        mass[3:, 3:] = e.T @ inertia_a @ e
        coriolis = np.zeros(6)
        coriolis[3:] = e.T @ (inertia_a @ (e_dot @ eta_d) + np.cross(omega, inertia_a @ omega))
        gravity = np.array([0.0, 0.0, self.p.mass * self.p.gravity, 0.0, 0.0, 0.0])
        return mass, coriolis, gravity, jac

    def step(self, t, q, qd):
        """(τ, τ_cmd, σ) for the state (q, q̇) at time t."""
        p = self.p
        q_ref, qd_ref, qdd_ref = p.reference.sample(t)
        e, ed = q_ref - q, qd_ref - qd
        sigma = p.alpha * e + ed
        qdd = qdd_ref + p.alpha * ed + p.gamma * sigma  # linear reaching law r = Γ∘σ
        mass, coriolis, gravity, jac = self.terms(q, qd)
        force = mass @ qdd + coriolis + gravity
        jt = jac.T
        sv = np.linalg.svd(jt, compute_uv=False)
        if not (sv[-1] >= SINGULAR_RATIO * sv[0]):
            raise Fatal(f"singular Jacobian at t = {t} s (singular value ratio {sv[-1] / sv[0]})")
        tau_cmd = np.linalg.solve(jt, force)
        if not np.all(np.isfinite(tau_cmd)):
            raise Fatal(f"non-finite command at t = {t} s")
        tau = np.clip(tau_cmd, -p.force_limit, p.force_limit)
        return tau, tau_cmd, sigma


# ---------------------------------------------------------------------------------------
# iceoryx2: the services as the Rust side opens them.


def retry(what, make):
    """Opens or creates a service, retrying while the peer races to create the same one."""
    last = None
    for _ in range(50):
        try:
            return make()
        except Exception as err:  # the bindings raise one exception type per failure kind
            last = err
            time.sleep(0.01)
    raise Fatal(f"iceoryx2: {what}: {last!r}")


def pubsub(node, name, payload):
    """The publish-subscribe service `name` of `payload`, with the Rust side's settings."""
    return retry(
        f"opening service {name!r}",
        lambda: node.service_builder(iox2.ServiceName.new(name))
        .publish_subscribe(payload)
        .enable_safe_overflow(True)
        .subscriber_max_buffer_size(8)
        .subscriber_max_borrowed_samples(2)
        .history_size(1)
        .max_publishers(4)
        .max_subscribers(4)
        .max_nodes(8)
        .open_or_create(),
    )


def event(node, name):
    """The event service `name`, with the Rust side's settings."""
    return retry(
        f"opening event {name!r}",
        lambda: node.service_builder(iox2.ServiceName.new(name))
        .event()
        .max_notifiers(4)
        .max_listeners(4)
        .max_nodes(8)
        .open_or_create(),
    )


class Link:
    """Publishes commands, subscribes to states, and wakes on the plant's events."""

    def __init__(self, node, instance, spin):
        base = f"stewart/{instance}"
        self.node = node
        self.spin = spin
        self.finished = False
        self.state_name = f"{base}/state"
        command = pubsub(node, f"{base}/command", CommandMsg)
        if command.dynamic_config.number_of_publishers > 0:
            raise Fatal(f"instance {instance!r} is in use by a running controller")
        self.state = pubsub(node, self.state_name, StateMsg)
        self.publisher = command.publisher_builder().create()
        self.subscriber = self.state.subscriber_builder().create()
        self.notifier = event(node, f"{base}/command_event").notifier_builder().create()
        self.listener = event(node, f"{base}/state_event").listener_builder().create()
        self.sample_event = iox2.EventId.new(EVENT_SAMPLE)

    def newest_state(self):
        """The newest received state (a copy), or None."""
        newest = None
        while True:
            sample = self.subscriber.receive()
            if sample is None:
                return newest
            newest = StateMsg()
            ctypes.memmove(ctypes.byref(newest), sample.payload_ptr, ctypes.sizeof(StateMsg))
            sample.delete()

    def send(self, cmd):
        """Publishes a command and, in event mode, wakes the plant."""
        self.publisher.send_copy(cmd)
        if not self.spin:
            self.notifier.notify_with_custom_event_id(self.sample_event)

    def _note(self, activations):
        self.finished |= any(a.id.as_value == EVENT_FINISHED for a in activations)

    def wait(self, seconds):
        """Waits up to `seconds` for the plant's next event (spin: returns at once)."""
        if self.spin:
            self._note(self.listener.try_wait())
            return
        try:
            self._note(self.listener.timed_wait(iox2.Duration.from_secs_f64(max(seconds, 1e-3))))
        except iox2.ListenerWaitError:
            pass  # a signal cut the wait short; the loop looks at the flag

    def drain(self):
        """Collects pending events without waiting (records the plant's finished event)."""
        self._note(self.listener.try_wait())

    def plant_publishers(self):
        """Publishers on the state service (0: the plant is gone)."""
        return self.state.dynamic_config.number_of_publishers


# ---------------------------------------------------------------------------------------


def environment():
    """The deployment deploy describes in the environment."""
    missing = [v for v in ("STEWART_INSTANCE", "STEWART_CONFIG") if not os.environ.get(v)]
    if missing:
        raise Fatal(f"{' and '.join(missing)} not set (start this under `stewart deploy`)")
    wait = os.environ.get("STEWART_WAIT", "event")
    if wait not in ("event", "spin"):
        raise Fatal(f"STEWART_WAIT: {wait!r} is neither event nor spin")
    try:
        timeout = float(os.environ.get("STEWART_TIMEOUT", "10"))
    except ValueError:
        timeout = math.nan
    if not (math.isfinite(timeout) and timeout > 0):
        raise Fatal(f"STEWART_TIMEOUT: {os.environ['STEWART_TIMEOUT']!r} is not a positive number")
    return os.environ["STEWART_INSTANCE"], os.environ["STEWART_CONFIG"], wait == "spin", timeout


def load_config(path):
    """The run config as parsed TOML; errors name the file."""
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise Fatal(f"{path}: {err}") from err


def run():
    """Serves the plant until it finishes; returns the exit code."""
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda number, _frame: stop.append(number))
    instance, config_path, spin, timeout = environment()
    try:
        params = Params(load_config(config_path))
    except Fatal as err:
        raise Fatal(f"{config_path}: {err}") from err
    law = SlidingMode(params)
    iox2.set_log_level_from_env_or(iox2.LogLevel.Fatal)
    node = (
        iox2.NodeBuilder.new()
        .name(iox2.NodeName.new("stewart-controller-python"))
        .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
        .create(iox2.ServiceType.Ipc)
    )
    node.try_cleanup_dead_nodes()
    link = Link(node, instance, spin)
    status(
        f"instance {instance!r}, {'spin' if spin else 'event'} wait; waiting for a plant on "
        f"{link.state_name!r} (timeout {timeout} s)"
    )
    started = heard = checked = time.monotonic()
    connected = False
    last = None
    commands = 0
    while True:
        if stop:
            status(f"stopped by signal {stop[0]} after {commands} commands")
            return 130
        state = link.newest_state()
        if state is not None:
            if not connected:
                status(f"connected to the plant at step {state.seq}")
                connected = True
            if last is None or last.seq != state.seq:
                last = command(law, state)
                commands += 1
            link.send(last)
            heard = time.monotonic()
            continue
        if link.finished:
            status(f"the plant finished; {commands} commands sent")
            return 0
        now = time.monotonic()
        if now - heard >= LIVENESS_CHECK and now - checked >= LIVENESS_CHECK:
            checked = now
            node.try_cleanup_dead_nodes()  # a plant killed with SIGKILL leaves its publisher
            if link.plant_publishers() == 0:
                link.drain()
                if link.finished:
                    continue
                if connected:
                    raise Fatal(
                        f"the plant on service {link.state_name!r} disappeared at step "
                        f"{last.seq if last else 0} (killed or crashed)"
                    )
            if not connected and now - started > timeout:
                raise Fatal(f"no plant on service {link.state_name!r} within {timeout} s")
        link.wait(LIVENESS_CHECK)


def command(law, state):
    """The CommandMsg answering `state`."""
    tau, tau_cmd, sigma = law.step(state.t, np.array(state.q), np.array(state.qd))
    cmd = CommandMsg(seq=state.seq, config_hash=state.config_hash, t=state.t)
    cmd.tau[:] = tau.tolist()
    cmd.tau_cmd[:] = tau_cmd.tolist()
    cmd.sigma[:] = sigma.tolist()
    cmd.alpha[:] = law.p.alpha.tolist()
    cmd.gamma[:] = law.p.gamma.tolist()
    cmd.qhat[:] = [float("nan")] * 6
    cmd.qdhat[:] = [float("nan")] * 6
    return cmd


def status(line):
    """One status line on stderr."""
    sys.stderr.write(f"python controller: {line}\n")
    sys.stderr.flush()


if __name__ == "__main__":
    try:
        sys.exit(run())
    except Fatal as err:
        status(f"error: {err}")
        sys.exit(1)
