"""Monte Carlo experiments and robust tunings on Ray (SPEC §15).

``experiment(config, out, ...)`` fans the draws of an experiment's ``[montecarlo]`` out as Ray
tasks, in chunks of contiguous (run, draw) items, and writes ``out`` as
``stewart experiment --config F --out OUT`` does: ``montecarlo.csv``, ``montecarlo.md`` and
the figures, byte for byte. ``tune(config, out, montecarlo=N, ...)`` runs the search of
``stewart tune --montecarlo N`` here and each iteration's candidate × draw runs as Ray tasks;
its tuned tables, history and costs are those of the command line.

Each task runs its chunk in Rust with the GIL released; a task that fails (its worker killed,
its node lost) is retried by Ray (``max_retries``), and since a draw's row depends only on the
seed, its run and its draw, a retried chunk gives the same rows: the driver writes each chunk
once, in item order, and checks that it holds exactly its items, so no draw is lost or
counted twice.

The workers read the config and its ``.fis`` files from the same path as the driver: on a
cluster, keep them on a shared file system (or in Ray's ``runtime_env`` working_dir).
``out`` is written by the driver; with ``keep_logs`` the tasks write the draws' logs under it,
so it must be shared too.

Ray is an optional extra: ``pip install "./crates/python[ray]"``.
"""

import math
import os
import signal
import sys
import time

from ._stewart import _MonteCarloJob, _TuneJob

__all__ = ["experiment", "tune", "Progress"]

#: How often a task is retried after its worker died (Ray's ``max_retries``).
MAX_RETRIES = 3
#: The fewest items a chunk holds by default (the per-task overhead stays small beside it).
MIN_CHUNK = 20


def _ray():
    try:
        import ray
    except ImportError as e:
        raise ImportError(
            "stewart.distributed needs Ray: pip install \"./crates/python[ray]\" "
            "(or pip install ray)"
        ) from e
    return ray


def _connect(ray, address):
    """Connects to Ray (``address=None``: a local Ray on this machine, started here unless one
    is running); returns whether this call started it."""
    if ray.is_initialized():
        return False
    if address is None:
        ray.init(include_dashboard=False, log_to_driver=False)
    else:
        ray.init(address=address, log_to_driver=False)
    return True


class Progress:
    """A progress line on stderr: done, total and ETA.

    On a terminal it is redrawn in place; off a terminal (a script, CI) it is one plain line
    every ``every`` seconds and at the end.
    """

    def __init__(self, total, what, stream=None, every=5.0):
        self.total = total
        self.what = what
        self.stream = stream if stream is not None else sys.stderr
        self.every = every
        self.done = 0
        self.started = time.monotonic()
        self.shown = None
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def text(self):
        elapsed = time.monotonic() - self.started
        if self.done > 0 and self.done < self.total:
            eta = f"ETA {elapsed / self.done * (self.total - self.done):.0f} s"
        elif self.done >= self.total:
            eta = f"in {elapsed:.1f} s"
        else:
            eta = "ETA -"
        width = 30
        filled = width * self.done // max(self.total, 1)
        bar = "=" * filled + " " * (width - filled)
        return f"{self.what} [{bar}] {self.done}/{self.total} {eta}"

    def update(self, n=1):
        self.done += n
        now = time.monotonic()
        if self.tty:
            self.stream.write("\r" + self.text())
            self.stream.flush()
        elif self.shown is None or now - self.shown >= self.every:
            self.stream.write(self.text() + "\n")
            self.stream.flush()
            self.shown = now

    def close(self):
        if self.tty:
            self.stream.write("\r" + self.text() + "\n")
        else:
            self.stream.write(self.text() + "\n")
        self.stream.flush()


class _Silent:
    def update(self, n=1):
        pass

    def close(self):
        pass


def _progress(progress, total, what):
    if progress is True:
        return Progress(total, what)
    if not progress:
        return _Silent()
    return progress


# Jobs unpickled on a worker, kept for the worker's later tasks of the same job (a job is
# rebuilt from its files once per worker process, not once per task).
_JOBS = {}


def _job(kind, args):
    key = (kind, args)
    job = _JOBS.get(key)
    if job is None:
        if kind == "montecarlo":
            config, runs, seed, duration, scenarios = args
            job = _MonteCarloJob(
                config, runs, seed, duration, list(scenarios) if scenarios else None
            )
        else:
            config, options = args
            job = _TuneJob(config, dict(options))
        _JOBS.clear()
        _JOBS[key] = job
    return job


def _fault_hook(tag):
    """Test hook: ``STEWART_RAY_KILL_ONCE=<marker file>:<tag>`` kills the worker that runs the
    task tagged ``tag`` 20 ms into its work, once (the marker file records the pid), so that
    the tests see a task killed mid-chunk and retried. Returns whether this task is the one
    to die. Unset, it does nothing."""
    spec = os.environ.get("STEWART_RAY_KILL_ONCE")
    if not spec:
        return False
    marker, _, want = spec.rpartition(":")
    if want != str(tag) or os.path.exists(marker):
        return False
    with open(marker, "w") as f:
        f.write(f"killed pid {os.getpid()} in task {tag}\n")
    import threading

    threading.Timer(0.02, lambda: os.kill(os.getpid(), signal.SIGKILL)).start()
    return True


def _doomed(marker_tag, result):
    """A task the hook is killing never returns: it records that its work ended before the
    kill (``<marker>.late``) and waits for the signal."""
    if marker_tag:
        marker = os.environ["STEWART_RAY_KILL_ONCE"].rpartition(":")[0]
        with open(marker + ".late", "w") as f:
            f.write("the chunk ended before the kill\n")
        time.sleep(60)
    return result


def _run_chunk(args, start, stop, out, threads):
    dying = _fault_hook(f"{start}-{stop}")
    return _doomed(dying, _job("montecarlo", args).run_chunk(start, stop, out, threads))


def _draw_costs(args, which, scenario, x, bound, start, stop, threads):
    dying = _fault_hook(f"{which}-{scenario}-{start}-{stop}")
    job = _job("tune", args)
    return _doomed(dying, job.draw_costs(which, scenario, x, bound, start, stop, threads))


def _cluster_cpus(ray):
    try:
        return max(1, int(ray.cluster_resources().get("CPU", 1)))
    except Exception:  # pragma: no cover - depends on the cluster
        return 1


def _chunks(total, chunk):
    return [(lo, min(lo + chunk, total)) for lo in range(0, total, chunk)]


def experiment(
    config,
    out,
    runs=None,
    address=None,
    chunk=None,
    *,
    seed=None,
    duration=None,
    scenarios=None,
    threads=1,
    max_retries=MAX_RETRIES,
    progress=True,
):
    """Run an experiment's Monte Carlo on Ray and write ``out`` as ``stewart experiment`` does.

    ``config``: the path of an experiment file with ``[montecarlo]``; ``runs``, ``seed``,
    ``duration`` and ``scenarios`` as ``--runs``, ``--seed``, ``--duration``, ``--scenario``.
    ``address``: a Ray cluster's address (None: a local Ray, started here if none runs; one
    started here is shut down at the end). ``chunk``: (run, draw) items per task (default:
    enough for four tasks per CPU of the cluster, at least 20). ``threads``: threads per task
    (Ray's ``num_cpus`` of each task). ``progress``: a bar on stderr (True), none (False), or
    an object with ``update(n)`` and ``close()``.

    Returns the :class:`stewart.ExperimentResult` of ``stewart.experiment`` (the columns of
    ``montecarlo.csv`` and ``.summary``), with ``.figures`` (the files drawn). On Ctrl-C the
    tasks are cancelled and the files hold the chunks written, marked by ``out/PARTIAL``.
    """
    from . import ExperimentResult

    ray = _ray()
    out = os.fspath(out)
    config = os.fspath(config)
    scenarios = tuple(scenarios) if scenarios is not None else None
    worker_args = (config, runs, seed, duration, scenarios)
    job = _job("montecarlo", worker_args)
    if threads is not None and threads < 1:
        raise ValueError("threads must be at least 1")
    started = _connect(ray, address)
    try:
        total = job.items
        if chunk is None:
            chunk = max(MIN_CHUNK, math.ceil(total / (4 * _cluster_cpus(ray))))
        if chunk < 1:
            raise ValueError("chunk must be at least 1")
        job.prepare(out)
        remote = ray.remote(_run_chunk).options(
            num_cpus=threads or 1, max_retries=max_retries, retry_exceptions=False
        )
        ranges = _chunks(total, chunk)
        pending = {
            remote.remote(worker_args, lo, hi, out, threads): (lo, hi) for lo, hi in ranges
        }
        writer = job.writer(out)
        bar = _progress(progress, total, f"{total} draws")
        done = {}
        try:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    lo, hi = pending.pop(ref)
                    done[lo] = (hi, ray.get(ref))
                    bar.update(hi - lo)
                # Write the chunks that are next in item order (the rest wait in memory).
                while writer.next_item in done:
                    lo = writer.next_item
                    hi, text = done.pop(lo)
                    writer.push(lo, hi - lo, text)
        except KeyboardInterrupt:
            for ref in pending:
                ray.cancel(ref, force=True)
            bar.close()
            writer.finish(interrupted=int(signal.SIGINT))
            raise
        except BaseException as e:
            for ref in pending:
                ray.cancel(ref, force=True)
            bar.close()
            writer.finish(reason=f"a chunk failed: {type(e).__name__}: {e}".splitlines()[0])
            raise
        bar.close()
        columns, summary, figures = writer.finish()
        result = ExperimentResult(columns, summary)
        result.figures = figures
        return result
    finally:
        if started:
            ray.shutdown()


def tune(
    config,
    out,
    montecarlo,
    *,
    address=None,
    chunk=None,
    threads=1,
    max_retries=MAX_RETRIES,
    progress=True,
    **tune_options,
):
    """``stewart tune --config F --montecarlo N`` with its runs on Ray.

    The search runs here; each of its batches (an iteration's poll points, evaluated together
    by the command line too) is sent as Ray tasks of ``chunk`` draws of one candidate (default:
    all N). ``tune_options`` are those of :func:`stewart.tune` (``controller``, ``system``,
    ``scenario``, ``start``, ``ranges``, ``statistic``, ``failure_cost``, ``max_evaluations``,
    ``max_time``, ``duration``, ``w_du``, ``polling``, ``early_abort``); ``max_time`` is
    checked between batches. Writes what ``stewart tune`` writes into ``out``
    (``tuned_*.fis``, ``table.txt``, ``history.csv``, ``summary.json`` and the figures) and
    returns the dict of :func:`stewart.tune`. ``progress``: a line per iteration on stderr
    (True), none (False), or a callable ``progress(iteration, evaluations, best_cost)``.
    """
    ray = _ray()
    out = os.fspath(out)
    config = os.fspath(config)
    options = dict(tune_options)
    options["montecarlo"] = montecarlo
    job = _TuneJob(config, options)
    if threads is not None and threads < 1:
        raise ValueError("threads must be at least 1")
    draws = job.draws
    chunk = draws if chunk is None else chunk
    if chunk < 1:
        raise ValueError("chunk must be at least 1")
    worker_args = (config, tuple(sorted(options.items())))
    started = _connect(ray, address)
    try:
        remote = ray.remote(_draw_costs).options(
            num_cpus=threads or 1, max_retries=max_retries, retry_exceptions=False
        )

        def runner(which, scenario, jobs):
            refs = []
            for x, bound in jobs:
                refs.append(
                    [
                        remote.remote(worker_args, which, scenario, x, bound, lo, hi, threads)
                        for lo, hi in _chunks(draws, chunk)
                    ]
                )
            try:
                results = [ray.get(parts) for parts in refs]
            except BaseException:
                for parts in refs:
                    for ref in parts:
                        ray.cancel(ref, force=True)
                raise
            return [[c for part in parts for c in part] for parts in results]

        if progress is True:
            budget = job.max_evaluations
            started_at = time.monotonic()

            def show(iteration, evaluations, best_cost):
                elapsed = time.monotonic() - started_at
                sys.stderr.write(
                    f"tune: iteration {iteration}, {evaluations}/{budget} evaluations, "
                    f"best J {best_cost:.6g}, {elapsed:.1f} s\n"
                )
                sys.stderr.flush()

            observer = show
        elif progress:
            observer = progress
        else:
            observer = None
        return job.run(out, runner, observer)
    finally:
        if started:
            ray.shutdown()
