"""stewart.distributed on a real local Ray (ray.init(num_cpus=2)) against the command line:
a Monte Carlo written byte for byte as `stewart experiment` writes it, a robust tuning equal
to `stewart tune --montecarlo N`, and tasks whose worker is killed mid-chunk retried with the
files still exact."""

import filecmp
import json
import os
import pathlib
import sys

import pytest

import stewart
import stewart.distributed as distributed
from conftest import CONFIGS

# Ray is a requirement of these tests, not an option: CI installs it, and they must run.
import ray  # noqa: E402

# The task of items 9..18 (chunks of 9), and the first task of draws 2..4 of scenario 0 of the
# tuning's search (chunks of 2): each killed once, while running, when its marker file does not
# exist yet.
KILL_MONTECARLO = "9-18"
KILL_TUNE = "search-0-2-4"


def experiment_file(dir, runs=20, seed=7, duration=0.3, keep_logs=False):
    """The paper's platform, one scenario with a disturbance, SMC and the paper's αΓ, and a
    [montecarlo] of `runs` draws over the mass and I_z (below I_x + I_y: every draw is a body),
    one in four with a disturbance the controllers cannot hold (a failed draw)."""
    text = (CONFIGS / "paper-experiment.toml").read_text()
    text = text[: text.index("[[controllers]]")].replace("duration = 10.0", f"duration = {duration}")
    # The disturbances start within the run.
    text = text.replace("start = 2.0, end = 8.0", "start = 0.1, end = 0.25")
    text = text.replace("start = 3.0, end = 7.0", "start = 0.1, end = 0.25")
    text += f"""
[metrics]
w_du = 0.001

[[controllers]]
name = "SMC"
[controllers.controller]
type = "sliding_mode"
reaching_law = {{ type = "linear" }}
scheduler = {{ type = "fixed" }}

[[controllers]]
name = "alphaGamma"
[controllers.controller]
type = "sliding_mode"
reaching_law = {{ type = "linear" }}
scheduler = {{ type = "fuzzy", alpha_table = "paper", gamma_table = "paper" }}

[montecarlo]
runs = {runs}
seed = {seed}
keep_logs = {"true" if keep_logs else "false"}

[[montecarlo.vary]]
key = "plant.mass"
distribution = "uniform"
low = 0.85
high = 1.15
relative = true

[[montecarlo.vary]]
key = "plant.inertia[2]"
distribution = "uniform"
low = 0.8
high = 1.0
relative = true

[[montecarlo.vary]]
key = "disturbance[*].amplitude"
distribution = "choice"
values = [0.7, 1.0, 1.3, 100000.0]
relative = true
"""
    path = pathlib.Path(dir) / "robust.toml"
    path.write_text(text)
    return path


def files_of(dir):
    return sorted(
        str(p.relative_to(dir)) for p in pathlib.Path(dir).rglob("*") if p.is_file()
    )


def assert_same_files(a, b):
    assert files_of(a) == files_of(b)
    for name in files_of(a):
        assert filecmp.cmp(a / name, b / name, shallow=False), name


@pytest.fixture(scope="module")
def markers(tmp_path_factory):
    dir = tmp_path_factory.mktemp("fault")
    return {"montecarlo": dir / "killed", "tune": dir / "killed-tune"}


@pytest.fixture(scope="module")
def local_ray(markers):
    kill = f"{markers['montecarlo']}:{KILL_MONTECARLO},{markers['tune']}:{KILL_TUNE}"
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        runtime_env={"env_vars": {"STEWART_RAY_KILL_ONCE": kill}},
    )
    yield markers["montecarlo"]
    ray.shutdown()


def test_a_montecarlo_on_ray_writes_the_command_lines_files(cli, local_ray, tmp_path):
    config = experiment_file(tmp_path, runs=40)
    cli("experiment", "--config", config, "--out", tmp_path / "cli")
    result = distributed.experiment(config, tmp_path / "ray", chunk=7, progress=False)
    assert_same_files(tmp_path / "cli", tmp_path / "ray")
    # 40 draws × 2 scenarios × 2 controllers, the figures among the files, failed draws kept.
    assert len(result["draw"]) == 160
    assert sum(s != "ok" for s in result["status"]) > 0
    assert any(p.name == "montecarlo_cost.png" for p in map(pathlib.Path, result.figures))
    assert result.summary == (tmp_path / "cli" / "montecarlo.md").read_text()


def test_runs_seed_and_kept_logs_as_the_command_line(cli, local_ray, tmp_path):
    config = experiment_file(tmp_path, keep_logs=True)
    cli("experiment", "--config", config, "--out", tmp_path / "cli", "--runs", 6, "--seed", 3)
    distributed.experiment(config, tmp_path / "ray", runs=6, seed=3, chunk=4, progress=False)
    assert_same_files(tmp_path / "cli", tmp_path / "ray")
    assert (tmp_path / "ray" / "rotational" / "SMC" / "draw-5" / "trajectory.csv").is_file()


def test_scenario_and_controller_filters_as_the_command_line(cli, local_ray, tmp_path):
    config = experiment_file(tmp_path)
    cli(
        "experiment", "--config", config, "--out", tmp_path / "cli", "--runs", 4,
        "--scenario", "rotational", "--controller", "SMC",
    )
    result = distributed.experiment(
        config, tmp_path / "ray", runs=4, scenarios=["rotational"], controllers=["SMC"],
        chunk=3, progress=False,
    )
    assert_same_files(tmp_path / "cli", tmp_path / "ray")
    assert set(result["controller"]) == {"SMC"} and set(result["scenario"]) == {"rotational"}
    assert len(result["draw"]) == 4
    with pytest.raises(stewart.ConfigError, match="no controller `nope`"):
        distributed.experiment(config, tmp_path / "bad", controllers=["nope"], progress=False)


def test_a_killed_worker_is_retried_and_the_files_are_exact(cli, local_ray, tmp_path):
    # 10-s runs: the chunk of items 9..18 takes far longer than the 5 ms to its kill.
    config = experiment_file(tmp_path, duration=10.0)
    cli("experiment", "--config", config, "--out", tmp_path / "cli")
    assert not local_ray.exists()
    distributed.experiment(config, tmp_path / "ray", chunk=9, progress=False)
    assert local_ray.exists(), "the task of items 9..18 was killed once"
    pid = int(local_ray.read_text().split()[2])
    assert pid != os.getpid()
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    assert not pathlib.Path(f"{local_ray}.late").exists(), "killed mid-chunk, not after it"
    assert_same_files(tmp_path / "cli", tmp_path / "ray")


def test_the_progress_bar_counts_every_draw_once(local_ray, tmp_path):
    class Count:
        def __init__(self):
            self.done, self.closed = 0, False

        def update(self, n=1):
            self.done += n

        def close(self):
            self.closed = True

    config = experiment_file(tmp_path, runs=5)
    count = Count()
    distributed.experiment(config, tmp_path / "ray", chunk=3, progress=count)
    assert (count.done, count.closed) == (20, True)
    # Off a terminal the bar is plain lines: done, total, ETA.
    lines = []

    class Stream:
        def write(self, s):
            lines.append(s)

        def flush(self):
            pass

    bar = distributed.Progress(10, "10 draws", stream=Stream(), every=0.0)
    bar.update(4)
    bar.close()
    assert lines[0].startswith("10 draws [") and "4/10 ETA" in lines[0]
    assert "4/10" in lines[-1]


def test_a_robust_tuning_on_ray_is_stewart_tunes(cli, local_ray, markers, tmp_path):
    # 3-s runs: a task of two draws takes several times the 5 ms to its kill.
    config = experiment_file(tmp_path, runs=5, duration=3.0)
    cli(
        "tune", "--config", config, "--montecarlo", 5, "--max-evaluations", 12,
        "--out", tmp_path / "cli",
    )
    seen = []
    assert not markers["tune"].exists()
    result = distributed.tune(
        config,
        tmp_path / "ray",
        montecarlo=5,
        max_evaluations=12,
        chunk=2,
        progress=lambda i, n, j: seen.append((i, n, j)),
    )
    # One of its tasks was killed mid-run and retried: the tuning is still the command line's.
    assert markers["tune"].exists()
    assert not pathlib.Path(f"{markers['tune']}.late").exists()
    for name in ["tuned_alpha.fis", "tuned_gamma.fis", "table.txt", "history.csv"]:
        assert filecmp.cmp(tmp_path / "cli" / name, tmp_path / "ray" / name, shallow=False), name
    a = json.loads((tmp_path / "cli" / "summary.json").read_text())
    b = json.loads((tmp_path / "ray" / "summary.json").read_text())
    timing = {"seconds", "evaluations_per_second", "elapsed_s"}
    strip = lambda d: {k: v for k, v in d.items() if k not in timing}  # noqa: E731
    assert strip(a) == strip(b)
    assert result["evaluations"] == 12 or result["stop"] != "evaluation budget reached"
    assert seen and seen[-1][2] == result["best_cost"]
    # Tuned on the first scenario, checked on both, as the command line does.
    assert [(r["scenario"], r["tuned_on"]) for r in result["per_scenario"]] == [
        ("rotational", True),
        ("vertical", False),
    ]
    assert b["per_scenario"] == a["per_scenario"]


def test_an_edited_config_is_read_again_and_relative_paths_are_the_drivers(
    cli, local_ray, tmp_path, monkeypatch
):
    config = experiment_file(tmp_path, runs=3, seed=7)
    monkeypatch.chdir(tmp_path)
    distributed.experiment("robust.toml", "first", chunk=4, progress=False)
    config.write_text(config.read_text().replace("seed = 7", "seed = 99"))
    distributed.experiment("robust.toml", "second", chunk=4, progress=False)
    cli("experiment", "--config", config, "--out", tmp_path / "cli")
    assert_same_files(tmp_path / "cli", tmp_path / "second")
    first = (tmp_path / "first" / "montecarlo.csv").read_text()
    assert first != (tmp_path / "second" / "montecarlo.csv").read_text()


def test_a_progress_error_stops_the_tuning_with_it(local_ray, tmp_path):
    config = experiment_file(tmp_path, runs=2)

    def fail(iteration, evaluations, best_cost):
        if iteration == 1:
            raise OSError("the terminal went away")

    with pytest.raises(OSError, match="the terminal went away"):
        distributed.tune(config, tmp_path / "t", montecarlo=2, max_evaluations=40, progress=fail)


def test_without_ray_the_call_says_how_to_install_it(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ImportError, match=r'pip install "\./crates/python\[ray\]"'):
        distributed.experiment(experiment_file(tmp_path), tmp_path / "out")


def test_bad_arguments_are_clear_errors(local_ray, tmp_path):
    config = experiment_file(tmp_path, runs=2)
    for bad, error, says in [
        ({"chunk": 0}, ValueError, "chunk must be at least 1, got 0"),
        ({"chunk": 2.5}, TypeError, "chunk must be a whole number, got 2.5"),
        ({"runs": -1}, ValueError, "runs must be at least 1, got -1"),
        ({"scenarios": "vertical"}, TypeError, "scenarios must be a list"),
        ({"controllers": "SMC"}, TypeError, "controllers must be a list"),
        ({"threads": 0}, ValueError, "threads must be at least 1"),
    ]:
        with pytest.raises(error, match=says):
            distributed.experiment(config, tmp_path / "a", progress=False, **bad)
    with pytest.raises(TypeError, match="unknown tuning option `max_evals`; known: controller"):
        distributed.tune(config, tmp_path / "b", montecarlo=2, max_evals=3)
    with pytest.raises(stewart.ConfigError, match="montecarlo"):
        distributed.experiment(CONFIGS / "paper-experiment.toml", tmp_path / "c", progress=False)
    with pytest.raises(ValueError, match="montecarlo=N"):
        distributed.tune(config, tmp_path / "d", montecarlo=None)
    with pytest.raises(ValueError, match="unknown statistic `median`; known: mean, p95, max"):
        distributed.tune(config, tmp_path / "e", montecarlo=2, statistic="median")


def test_a_stopped_run_marks_the_files_partial_with_its_cause(local_ray, tmp_path):
    """An error in the driver's loop (here the progress object's) cancels the tasks; the files
    hold the chunks written before it, and PARTIAL names the cause, without Ray's wrapper or
    terminal colours when a task failed."""
    from stewart.distributed import _cause

    config = experiment_file(tmp_path, runs=4)

    class Broken:
        def update(self, n):
            raise OSError("the terminal went away")

        def close(self):
            pass

    with pytest.raises(OSError, match="the terminal went away"):
        distributed.experiment(config, tmp_path / "out", chunk=4, progress=Broken())
    partial = (tmp_path / "out" / "PARTIAL").read_text()
    assert partial.startswith("stopped: OSError: the terminal went away: "), partial
    assert (tmp_path / "out" / "montecarlo.md").is_file()

    class Boom(Exception):
        pass

    class Wrapped(Exception):
        cause = Boom("\x1b[36mthe real reason\x1b[39m")

    assert _cause(Wrapped("ray::_run_chunk() (pid=1)")) == "Boom: the real reason"


def test_a_worker_refuses_files_that_are_not_the_drivers(local_ray, tmp_path):
    config = experiment_file(tmp_path, runs=2)
    args = (str(config), None, None, None, None, None)
    # A worker that dies is retried; the task's own error is not (retry_exceptions=False).
    task = ray.remote(distributed._run_chunk).options(max_retries=2, retry_exceptions=False)
    ref = task.remote(args, "0123456789abcdef", 0, 1, str(tmp_path / "o"), 1)
    with pytest.raises(ray.exceptions.RayTaskError, match="is not the driver's"):
        ray.get(ref)


def test_the_cluster_recipe_writes_the_command_lines_files(cli, tmp_path):
    """examples/cluster/ray_experiment.py as the docs run it: its own local Ray, a process."""
    import subprocess

    from conftest import REPO

    config = experiment_file(tmp_path, runs=4)
    cli("experiment", "--config", config, "--out", tmp_path / "cli")
    done = subprocess.run(
        [sys.executable, str(REPO / "examples/cluster/ray_experiment.py"), str(config),
         str(tmp_path / "ray"), "--chunk", "5"],
        capture_output=True, text=True, timeout=300,
    )
    assert done.returncode == 0, done.stderr
    figures = len(list((tmp_path / "cli").rglob("*.png")))
    assert f"wrote 16 rows and {figures} figures" in done.stdout
    assert_same_files(tmp_path / "cli", tmp_path / "ray")


def test_the_jobs_pickle_as_their_arguments(tmp_path):
    """Ray ships a job's arguments; a job also pickles whole and is rebuilt from its files."""
    import pickle

    from stewart._stewart import _MonteCarloJob, _TuneJob

    config = experiment_file(tmp_path, runs=3)
    job = _MonteCarloJob(str(config), 2, 9)
    back = pickle.loads(pickle.dumps(job))
    assert (back.items, back.draws, back.config_hash) == (job.items, 2, job.config_hash)
    assert back.run_chunk(0, 3, str(tmp_path / "a")) == job.run_chunk(0, 3, str(tmp_path / "b"))
    tune = _TuneJob(str(config), {"montecarlo": 3, "max_evaluations": 5})
    again = pickle.loads(pickle.dumps(tune))
    assert (again.draws, again.max_evaluations, again.scenarios("check")) == (3, 5, 2)
    x = [2] * 50  # alphaGamma: the α and the Γ table
    costs = again.draw_costs("search", 0, x, float("inf"), 0, 3)
    assert costs == tune.draw_costs("search", 0, x, float("inf"), 0, 3)
    assert all(isinstance(c, float) and c > 0 for c in costs)
    with pytest.raises(ValueError, match="draws 2..7: the tuning has draws 0..3"):
        tune.draw_costs("search", 0, x, 1.0, 2, 7)
    with pytest.raises(ValueError, match='which: `both`; use "search" or "check"'):
        tune.draw_costs("both", 0, x, 1.0, 0, 1)


def test_ctrl_c_stops_a_tuning_with_the_best_point_so_far_written(tmp_path):
    """SIGINT to a process running distributed.tune (its own local Ray): it writes what
    `stewart tune` writes after SIGINT, marked interrupted, then raises KeyboardInterrupt."""
    import signal as signals
    import subprocess

    config = experiment_file(tmp_path, runs=5, duration=1.0)
    script = tmp_path / "tune.py"
    script.write_text(
        "import signal, sys\n"
        "import stewart.distributed as d\n"
        "# Ctrl-C's handler, even if the test runs with SIGINT ignored (started in the background).\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "try:\n"
        "    d.tune(sys.argv[1], sys.argv[2], montecarlo=5, max_evaluations=2000,\n"
        "           progress=lambda i, n, j: print('iteration', i, flush=True))\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(130)\n"
    )
    p = subprocess.Popen(
        [sys.executable, str(script), str(config), str(tmp_path / "out")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        for line in p.stdout:
            if line.startswith("iteration 2"):
                break
        p.send_signal(signals.SIGINT)
        out, err = p.communicate(timeout=120)
    finally:
        p.kill()
    assert p.returncode == 130, err[-2000:]
    assert "interrupted" in out
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["interrupted"] is True
    assert (tmp_path / "out" / "tuned_alpha.fis").is_file()
