"""The Python package's benchmarks of BENCHMARKS.md, side by side in one run.

    pip install ./crates/python pyfuzzylite==8.0.6 scikit-fuzzy==0.5.0 scipy networkx packaging
    python crates/python/benches/bench.py

Peers that are not installed are reported as such.
"""

import os
import pathlib
import time

import numpy as np

import stewart

CONFIGS = pathlib.Path(__file__).resolve().parents[3] / "configs"
TERMS_IN = ["NB", "NS", "Z", "PS", "PB"]
TERMS_OUT = ["VS", "S", "M", "B", "VB"]


def best(n, f):
    times = []
    for _ in range(n):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return min(times)


def gamma_rules():
    """(e term, e_dot term, output term) of the paper's Γ table, from its .fis file."""
    text = (CONFIGS / "fis" / "paper_gamma.fis").read_text().split("[Rules]")[1]
    rules = []
    for line in text.strip().splitlines():
        ants, cons = line.split(",")
        a, b = (int(v) for v in ants.split())
        c = int(cons.split()[0])
        rules.append((TERMS_IN[a - 1], TERMS_IN[b - 1], TERMS_OUT[c - 1]))
    return rules


def fuzzylite_engine():
    import fuzzylite as fl

    def inputs(name):
        return fl.InputVariable(
            name=name,
            minimum=-1.0,
            maximum=1.0,
            lock_range=True,
            terms=[fl.Triangle(t, c - 0.5, c, c + 0.5) for t, c in zip(TERMS_IN, [-1, -0.5, 0, 0.5, 1])],
        )

    out = fl.OutputVariable(
        name="gamma",
        minimum=10.0,
        maximum=90.0,
        lock_range=False,
        aggregation=fl.Maximum(),
        defuzzifier=fl.Centroid(101),
        terms=[fl.Triangle(t, c - 20, c, c + 20) for t, c in zip(TERMS_OUT, [10, 30, 50, 70, 90])],
    )
    rules = [fl.Rule.create(f"if e is {a} and e_dot is {b} then gamma is {c}") for a, b, c in gamma_rules()]
    engine = fl.Engine(
        name="gamma",
        input_variables=[inputs("e"), inputs("e_dot")],
        output_variables=[out],
        rule_blocks=[
            fl.RuleBlock(
                conjunction=fl.Minimum(),
                disjunction=fl.Maximum(),
                implication=fl.Minimum(),
                activation=fl.General(),
                rules=rules,
            )
        ],
    )
    return engine


def skfuzzy_simulation():
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    universe = np.linspace(-1, 1, 201)
    e = ctrl.Antecedent(universe, "e")
    ed = ctrl.Antecedent(universe, "e_dot")
    g = ctrl.Consequent(np.linspace(10, 90, 101), "gamma")
    for var in (e, ed):
        for t, c in zip(TERMS_IN, [-1, -0.5, 0, 0.5, 1]):
            var[t] = fuzz.trimf(var.universe, [c - 0.5, c, c + 0.5])
    for t, c in zip(TERMS_OUT, [10, 30, 50, 70, 90]):
        g[t] = fuzz.trimf(g.universe, [c - 20, c, c + 20])
    rules = [ctrl.Rule(e[a] & ed[b], g[c]) for a, b, c in gamma_rules()]
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))


def bench_fis(n=1_000_000):
    fis = stewart.Fis.paper("gamma")
    x = np.random.default_rng(1).uniform(-1, 1, size=(n, 2))
    fis.evaluate(x[:1000])
    ours = best(5, lambda: fis.evaluate(x))
    print(f"Fis.evaluate, paper Γ, {n} points: {ours * 1e3:.1f} ms = {ours / n * 1e9:.0f} ns/point")
    try:
        engine = fuzzylite_engine()
    except ImportError:
        print("  pyfuzzylite: not installed")
    else:
        m = 100_000
        e_in, ed_in = engine.input_variables
        xs = x[:m]

        def run():
            e_in.value = xs[:, 0]
            ed_in.value = xs[:, 1]
            engine.process()
            return engine.output_variables[0].value

        fl_time = best(3, run) * n / m
        ours_m = fis.evaluate(xs)[:, 0]
        diff = np.max(np.abs(np.asarray(run(), dtype=float) - ours_m))
        print(
            f"  pyfuzzylite 8 vectorised (Centroid 101, {m} points, ×{n // m}): {fl_time * 1e3:.0f} ms "
            f"= {fl_time / n * 1e9:.0f} ns/point; stewart is {fl_time / ours:.0f}× faster (max |Δ| {diff:.2e})"
        )
    try:
        sim = skfuzzy_simulation()
    except ImportError:
        print("  scikit-fuzzy: not installed")
    else:
        m = 1000

        def run():
            for row in x[:m]:
                sim.input["e"] = row[0]
                sim.input["e_dot"] = row[1]
                sim.compute()

        sk_time = best(1, run) * n / m
        print(
            f"  scikit-fuzzy ControlSystemSimulation ({m} points, ×{n // m}): {sk_time:.0f} s "
            f"= {sk_time / n * 1e6:.0f} µs/point; stewart is {sk_time / ours:.0f}× faster"
        )


def bench_simulate():
    config = stewart.Config.load(CONFIGS / "paper.toml")
    stewart.simulate(config)
    bare = best(20, lambda: stewart.simulate(config, log=False))
    full = best(20, lambda: stewart.simulate(config))
    print(f"stewart.simulate, paper 10 s: log=False {bare * 1e3:.2f} ms, rows kept {full * 1e3:.2f} ms (best of 20)")


FIXED = """
[controller]
type = "sliding_mode"
reaching_law = { type = "linear" }
[controller.scheduler]
type = "fixed"
alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]
"""

# controller/fixed_step of BENCHMARKS.md: the built-in fixed SMC's Rust step, s.
FIXED_STEP = 438e-9


class ComputedTorque:
    """The fixed SMC's law in numpy on the model's own inverse dynamics."""

    def __init__(self, model):
        self.model = model

    def compute(self, t, q, qd, q_ref, qd_ref, qdd_ref):
        e, ed = q_ref - q, qd_ref - qd
        sigma = 5.0 * e + ed
        return self.model.leg_forces(q, qd, qdd_ref + 5.0 * ed + 50.0 * sigma)


def bench_controller():
    text = (CONFIGS / "paper.toml").read_text()
    config = stewart.Config.from_toml(text.split("[controller]")[0] + FIXED, base_dir=CONFIGS)
    steps = config.steps
    builtin = best(10, lambda: stewart.simulate(config, log=False))
    c = ComputedTorque(stewart.Model(config))
    run = stewart.simulate(config, controller=c, log=False)
    assert run.complete, run.reason
    py = best(10, lambda: stewart.simulate(config, controller=c, log=False))
    rng = np.random.default_rng(0)
    states = [tuple([0.001 * k] + [rng.normal(size=6) * 0.01 + [0, 0, 0.25, 0, 0, 0] for _ in range(5)]) for k in range(steps)]

    def calls():
        for a in states:
            # The five argument arrays the loop makes, and the call itself.
            args = (a[0], a[1].copy(), a[2].copy(), a[3].copy(), a[4].copy(), a[5].copy())
            c.compute(*args)

    own = best(10, calls)
    plant = builtin - steps * FIXED_STEP
    overhead = (py - own - plant) / steps
    print(
        f"Python controller (the fixed SMC in numpy), paper 10 s: {py * 1e3:.1f} ms; built-in fixed SMC "
        f"{builtin * 1e3:.1f} ms; the Python function alone {own / steps * 1e6:.2f} µs/step; "
        f"overhead {overhead * 1e6:.2f} µs/step beyond it (plant side = built-in run − {FIXED_STEP * 1e9:.0f} ns/step)"
    )


if __name__ == "__main__":
    print(f"stewart {stewart.__version__}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    bench_fis()
    bench_simulate()
    bench_controller()
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
