"""controller=: a Python controller in the Rust loop (the built-in SMC in numpy, errors)."""

import os
import threading
import time
import traceback

import numpy as np
import pytest

import stewart
from conftest import CONFIGS

FIXED = """
[controller]
type = "sliding_mode"
reaching_law = { type = "linear" }
[controller.scheduler]
type = "fixed"
alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]
"""


def with_controller(path, controller_text):
    """The config file at `path` with its [controller] tables replaced."""
    lines = path.read_text().splitlines()
    start = next(i for i, l in enumerate(lines) if l.strip() == "[controller]")
    end = next(
        (i for i in range(start + 1, len(lines)) if lines[i].startswith("[") and not lines[i].startswith("[controller")),
        len(lines),
    )
    text = "\n".join(lines[:start] + controller_text.strip().splitlines() + lines[end:]) + "\n"
    return stewart.Config.from_toml(text, base_dir=path.parent)


class NumpySMC:
    """The built-in sliding mode controller (SPEC §3, linear reaching law) in numpy.

    sigma = alpha*e + ed, Q = M(qdd_ref + alpha*ed + gamma*sigma) + C qd + G, tau = J^-T Q.
    Gains are fixed, or scheduled per channel by the fuzzy systems on the clamped, scaled
    errors (SPEC §3).
    """

    diagnostics = [f"{g}_{c}" for g in ("sigma", "alpha", "gamma") for c in ("x", "y", "z", "phi", "theta", "psi")]

    def __init__(
        self, model, alpha=5.0, gamma=50.0, alpha_fis=None, gamma_fis=None, e_scale=None, edot_scale=None, solve=True
    ):
        self.model = model
        self.solve = solve
        self.alpha = np.full(6, alpha)
        self.gamma = np.full(6, gamma)
        self.alpha_fis, self.gamma_fis = alpha_fis, gamma_fis
        self.e_scale = np.asarray(e_scale) if e_scale is not None else None
        self.edot_scale = np.asarray(edot_scale) if edot_scale is not None else None
        self.resets = 0

    def reset(self):
        self.resets += 1

    def gains(self, e, ed):
        alpha, gamma = self.alpha.copy(), self.gamma.copy()
        if self.alpha_fis or self.gamma_fis:
            x = np.column_stack([np.clip(e / self.e_scale, -1, 1), np.clip(ed / self.edot_scale, -1, 1)])
            if self.alpha_fis:
                alpha = self.alpha_fis.evaluate(x)[:, 0]
            if self.gamma_fis:
                gamma = self.gamma_fis.evaluate(x)[:, 0]
        return alpha, gamma

    def compute(self, t, q, qd, q_ref, qd_ref, qdd_ref):
        e, ed = q_ref - q, qd_ref - qd
        alpha, gamma = self.gains(e, ed)
        sigma = alpha * e + ed
        qdd = qdd_ref + alpha * ed + gamma * sigma
        if self.solve:
            terms = self.model.terms(q, qd)
            force = terms["mass"] @ qdd + terms["coriolis"] + terms["gravity"]
            tau = np.linalg.solve(terms["jacobian"].T, force)
        else:
            # The model's own inverse dynamics: the same rounding as the built-in controller.
            tau = self.model.leg_forces(q, qd, qdd)
        return tau, np.concatenate([sigma, alpha, gamma])


def assert_logs_close(a, b, tol=1e-12):
    assert a.columns == b.columns
    x, y = a.log_array(), b.log_array()
    assert x.shape == y.shape
    worst = np.max(np.abs(x - y) / np.maximum(1.0, np.abs(y)))
    assert worst <= tol, f"largest difference {worst:.3e}"


def test_numpy_smc_reproduces_the_builtin_smc_on_the_ideal_plant():
    config = with_controller(CONFIGS / "paper.toml", FIXED)
    builtin = stewart.simulate(config)
    ours = NumpySMC(stewart.Model(config))
    run = stewart.simulate(config, controller=ours)
    assert run.complete and ours.resets == 1
    assert_logs_close(run, builtin)


def fuzzy_smc(model, fis_dir, alpha, gamma, solve=True):
    return NumpySMC(
        model,
        alpha_fis=stewart.Fis.read(fis_dir / alpha),
        gamma_fis=stewart.Fis.read(fis_dir / gamma),
        e_scale=[0.06, 0.06, 0.06, 0.1, 0.1, 0.1],
        edot_scale=[0.1, 0.1, 0.1, 0.4, 0.4, 0.4],
        solve=solve,
    )


def test_numpy_fuzzy_smc_reproduces_the_builtin_alpha_gamma_controller():
    config = stewart.Config.load(CONFIGS / "paper.toml")
    builtin = stewart.simulate(config)
    model = stewart.Model(config)
    ours = fuzzy_smc(model, CONFIGS / "fis", "paper_alpha.fis", "paper_gamma.fis")
    # numpy's and nalgebra's rounding differ in the last bits (matrix products, LU); the
    # scheduled gains' slopes amplify that a little more than fixed gains do.
    assert_logs_close(stewart.simulate(config, controller=ours), builtin, tol=1e-11)
    exact = fuzzy_smc(model, CONFIGS / "fis", "paper_alpha.fis", "paper_gamma.fis", solve=False)
    assert_logs_close(stewart.simulate(config, controller=exact), builtin)


def test_numpy_smc_reproduces_the_builtin_smc_on_the_hardware_like_plant():
    # Actuator lag, friction, a one-step delay and quantised, noisy leg encoders with the
    # estimator: the Python controller sees the estimate, as the built-in one does, and its
    # model is the controller's nominal one (configs/hardware.toml's own run stops at
    # t = 2.289 s, with the command line as here; its tuned twin completes).
    config = stewart.Config.load(CONFIGS / "hardware-tuned.toml")
    builtin = stewart.simulate(config)
    assert builtin.complete
    assert "qhat_x" in builtin.columns and "lmeas_1" in builtin.columns and "force_1" in builtin.columns
    nominal = stewart.Model(config.with_values({"plant.mass": 1.1324, "plant.com_offset[2]": 0.0}))
    # The encoders' quantisation turns a last-bit difference into a step of one count, so the
    # law runs in numpy on the model's own inverse dynamics (the same rounding).
    ours = fuzzy_smc(nominal, CONFIGS / "fis", "tuned_alphaGamma_alpha.fis", "tuned_alphaGamma_gamma.fis", solve=False)
    run = stewart.simulate(config, controller=ours)
    assert run.complete
    assert_logs_close(run, builtin)
    # Without quantisation, numpy's own solve stays within 1e-9 through the estimator.
    smooth = config.with_values({"sensor.resolution": 0.0})
    numpy_solve = fuzzy_smc(nominal, CONFIGS / "fis", "tuned_alphaGamma_alpha.fis", "tuned_alphaGamma_gamma.fis")
    assert_logs_close(stewart.simulate(smooth, controller=numpy_solve), stewart.simulate(smooth), tol=1e-9)


class PD:
    def __init__(self, kp=400.0, kd=40.0):
        self.kp, self.kd = kp, kd

    def compute(self, t, q, qd, q_ref, qd_ref, qdd_ref):
        return np.full(6, 9.0) + self.kp * (q_ref[2] - q[2]) + self.kd * (qd_ref[2] - qd[2])


def test_forces_are_clamped_to_the_force_limit():
    class Huge:
        def compute(self, t, q, qd, q_ref, qd_ref, qdd_ref):
            return [1e4, -1e4, 5.0, 5.0, 5.0, 5.0]

    run = stewart.simulate(CONFIGS / "paper.toml", duration=0.01, controller=Huge())
    assert np.all(run.log["tau_cmd_1"] == 1e4) and np.all(run.log["tau_1"] == 100.0)
    assert np.all(run.log["tau_2"] == -100.0) and np.all(run.log["tau_3"] == 5.0)
    assert "sigma_x" not in run.columns


def test_declared_diagnostics_go_into_the_log():
    class WithDiag:
        diagnostics = ["kp_z"]

        def compute(self, t, q, qd, q_ref, qd_ref, qdd_ref):
            return np.full(6, 9.0), [t * 2]

    run = stewart.simulate(CONFIGS / "paper.toml", duration=0.01, controller=WithDiag())
    i = run.columns.index("kp_z")
    assert run.columns[i - 1] == "ed_psi" and run.columns[i + 1] == "tau_cmd_1"
    assert np.array_equal(run.log["kp_z"], run.log["t"] * 2)


def test_a_raising_controller_propagates_with_its_traceback_and_fails_the_run(tmp_path):
    class Raises:
        def compute(self, t, q, qd, q_ref, qd_ref, qdd_ref):
            if t >= 0.005:
                raise ZeroDivisionError("boom at the sixth step")
            return np.full(6, 9.0)

    with pytest.raises(ZeroDivisionError, match="boom") as info:
        stewart.simulate(CONFIGS / "paper.toml", duration=0.1, controller=Raises())
    text = "".join(traceback.format_exception(info.type, info.value, info.tb))
    assert "in compute" in text and "raise ZeroDivisionError" in text
    run = info.value.run
    assert not run.complete and run.steps_taken == 5 and len(run.log["t"]) == 5
    assert "t = 0.005 s" in run.reason and "ZeroDivisionError" in run.reason
    run.save(tmp_path)
    assert "partial run: 5 of 100 steps" in (tmp_path / "PARTIAL").read_text()


@pytest.mark.parametrize(
    "result,error,match",
    [
        ([1.0, 2.0], ValueError, "returned 2 forces"),
        ("abc", TypeError, "forces must be"),
        ([float("nan")] * 6, ValueError, "non-finite"),
        (None, TypeError, "forces must be"),
    ],
)
def test_bad_forces_are_clear_exceptions(result, error, match):
    class Bad:
        def compute(self, *args):
            return result

    with pytest.raises(error, match=match):
        stewart.simulate(CONFIGS / "paper.toml", duration=0.01, controller=Bad())


def test_objects_without_compute_or_with_bad_diagnostics_are_refused():
    with pytest.raises(TypeError, match="compute"):
        stewart.simulate(CONFIGS / "paper.toml", duration=0.01, controller=object())

    class TooMany(PD):
        diagnostics = [f"d{i}" for i in range(19)]

    with pytest.raises(ValueError, match="at most 18"):
        stewart.simulate(CONFIGS / "paper.toml", duration=0.01, controller=TooMany())

    class Clash(PD):
        diagnostics = ["q_x"]

    with pytest.raises(stewart.ConfigError, match="repeats a column"):
        stewart.simulate(CONFIGS / "paper.toml", duration=0.01, controller=Clash())


def test_two_threads_simulate_at_once():
    config = stewart.Config.load(CONFIGS / "paper.toml")
    stewart.simulate(config, duration=1.0)
    spans = {}

    def one(key):
        start = time.perf_counter()
        stewart.simulate(config, duration=40.0)
        spans[key] = (start, time.perf_counter())

    quiet = os.getloadavg()[0] < 1.5
    ratios = []
    for attempt in range(5):
        one("single")
        single = spans["single"][1] - spans["single"][0]
        threads = [threading.Thread(target=one, args=(k,)) for k in ("a", "b")]
        start = time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        ratios.append((time.perf_counter() - start) / single)
        # With the GIL held the two calls could not overlap at all.
        (a0, a1), (b0, b1) = spans["a"], spans["b"]
        overlap = min(a1, b1) - max(a0, b0)
        assert overlap > 0.5 * min(a1 - a0, b1 - b0), spans
        if ratios[-1] < 1.7:
            break
    # On a machine busy with other work (a load above 1.5 on 2 cores) the wall-clock
    # ratio says nothing about the GIL; the overlap above still does.
    if quiet:
        assert min(ratios) < 1.7, f"two runs at once took {min(ratios):.2f}x one run"


def test_python_runs_while_a_simulation_runs():
    # With the GIL held, the counting thread could not advance during the run.
    config = stewart.Config.load(CONFIGS / "paper.toml")
    counts = []
    done = threading.Event()

    def count():
        n = 0
        while not done.is_set():
            n += 1
        counts.append(n)

    worker = threading.Thread(target=count)
    worker.start()
    stewart.simulate(config, duration=30.0)
    done.set()
    worker.join()
    assert counts[0] > 10_000
