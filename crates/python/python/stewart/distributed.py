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
            self.stream.write("\r" + self.text() + "\x1b[K")
            self.stream.flush()
        elif self.shown is None or now - self.shown >= self.every:
            self.stream.write(self.text() + "\n")
            self.stream.flush()
            self.shown = now

    def close(self):
        if self.tty:
            self.stream.write("\r" + self.text() + "\x1b[K\n")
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


# The job of a worker's last task, kept for its later tasks of the same job (a job is rebuilt
# from its files once per worker process, not once per task).
_JOBS = {}


def _build(kind, args):
    if kind == "montecarlo":
        config, runs, seed, duration, scenarios, controllers = args
        return _MonteCarloJob(
            config,
            runs,
            seed,
            duration,
            list(scenarios) if scenarios else None,
            list(controllers) if controllers else None,
        )
    config, options = args
    return _TuneJob(config, dict(options))


def _job(kind, args, config_hash):
    """The job of `args` whose files hash to the driver's `config_hash`: the kept one if it is
    that, else built anew from the files (an edited config is read again); an error if this
    worker's files are not the driver's."""
    key = (kind, args)
    job = _JOBS.get(key)
    if job is None or job.config_hash != config_hash:
        job = _build(kind, args)
        _JOBS.clear()
        _JOBS[key] = job
    if job.config_hash != config_hash:
        raise RuntimeError(
            f"{args[0]} on this worker (config hash {job.config_hash}) is not the driver's "
            f"({config_hash}): every node must read the same config and .fis files"
        )
    return job


def _fault_hook(tag):
    """Test hook: ``STEWART_RAY_KILL_ONCE=<marker file>:<tag>[,<marker file>:<tag> ...]`` kills
    the worker that runs a task tagged ``tag`` 5 ms into its chunk, once per marker (the
    marker file records the pid), so that the tests see a task killed mid-chunk and retried.
    Returns the marker of the task that is to die, or None. Unset, it does nothing."""
    spec = os.environ.get("STEWART_RAY_KILL_ONCE")
    if not spec:
        return None
    for entry in spec.split(","):
        marker, _, want = entry.rpartition(":")
        if want == str(tag) and not os.path.exists(marker):
            with open(marker, "w") as f:
                f.write(f"killed pid {os.getpid()} in task {tag}\n")
            import threading

            threading.Timer(0.005, lambda: os.kill(os.getpid(), signal.SIGKILL)).start()
            return marker
    return None


def _doomed(marker, result):
    """A task the hook is killing never returns: it records that its work ended before the
    kill (``<marker>.late``) and waits for the signal."""
    if marker:
        with open(marker + ".late", "w") as f:
            f.write("the chunk ended before the kill\n")
        time.sleep(60)
    return result


def _run_chunk(args, config_hash, start, stop, out, threads):
    job = _job("montecarlo", args, config_hash)
    dying = _fault_hook(f"{start}-{stop}")
    return _doomed(dying, job.run_chunk(start, stop, out, threads))


def _draw_costs(args, config_hash, which, scenario, x, bound, start, stop, threads):
    job = _job("tune", args, config_hash)
    dying = _fault_hook(f"{which}-{scenario}-{start}-{stop}")
    return _doomed(dying, job.draw_costs(which, scenario, x, bound, start, stop, threads))


def _cancel(ray, refs):
    """Cancels the tasks of `refs` that have not finished (a finished one is left alone).

    Not forced: a task not yet started never starts, and one running ends at its chunk's end
    (a forced cancel kills the worker process, and may hit the next task that worker took)."""
    refs = list(refs)
    if not refs:
        return
    _, running = ray.wait(refs, num_returns=len(refs), timeout=0)
    for ref in running:
        ray.cancel(ref, force=False)


def _cause(e):
    """The cause of a failed task as one line: the task's own exception rather than Ray's
    wrapper of it, without terminal colours."""
    import re

    cause = getattr(e, "cause", None) or e
    text = f"{type(cause).__name__}: {cause}"
    text = re.sub(r"\x1b\[[0-9;]*m", "", text)
    return text.strip().splitlines()[-1] if text.strip() else type(cause).__name__


def _count(value, name, low=1):
    """`value` as a whole number ≥ `low` (None stays None), or a clear error naming it."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{name} must be a whole number, got {value!r}")
    if value < low:
        raise ValueError(f"{name} must be at least {low}, got {value}")
    return value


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
    controllers=None,
    threads=1,
    max_retries=MAX_RETRIES,
    progress=True,
):
    """Run an experiment's Monte Carlo on Ray and write ``out`` as ``stewart experiment`` does.

    ``config``: the path of an experiment file with ``[montecarlo]``; ``runs``, ``seed``,
    ``duration``, ``scenarios`` and ``controllers`` as ``--runs``, ``--seed``, ``--duration``,
    ``--scenario`` and ``--controller``.
    ``address``: a Ray cluster's address (None: a local Ray, started here if none runs; one
    started here is shut down at the end; if Ray is already initialised in this process, that
    Ray is used and ``address`` is not looked at). ``chunk``: (run, draw) items per task
    (default: enough for four tasks per CPU of the cluster, at least 20). ``threads``: threads
    per task and Ray's ``num_cpus`` of each task (None: the worker's every core, one CPU
    reserved). ``max_retries``: Ray's retries of a task whose worker died. ``progress``: a bar
    on stderr (True), none (False), or an object with ``update(n)`` and ``close()``.
    Relative paths are made absolute here, so every worker reads and writes the same files.

    Returns the :class:`stewart.ExperimentResult` of ``stewart.experiment`` (the columns of
    ``montecarlo.csv`` and ``.summary``), with ``.figures`` (the files drawn). On Ctrl-C the
    tasks are cancelled and the files hold the chunks written, marked by ``out/PARTIAL``.
    """
    from . import ExperimentResult

    ray = _ray()
    if isinstance(scenarios, (str, bytes)):
        raise TypeError("scenarios must be a list of scenario names, not one string")
    if isinstance(controllers, (str, bytes)):
        raise TypeError("controllers must be a list of controller names, not one string")
    runs = _count(runs, "runs")
    chunk = _count(chunk, "chunk")
    threads = _count(threads, "threads")
    _count(max_retries, "max_retries", low=0)
    # The workers read and write the same paths, whatever their working folder.
    out = os.path.abspath(os.fspath(out))
    config = os.path.abspath(os.fspath(config))
    scenarios = tuple(scenarios) if scenarios is not None else None
    controllers = tuple(controllers) if controllers is not None else None
    worker_args = (config, runs, seed, duration, scenarios, controllers)
    job = _build("montecarlo", worker_args)
    started = _connect(ray, address)
    try:
        total = job.items
        if chunk is None:
            chunk = max(MIN_CHUNK, math.ceil(total / (4 * _cluster_cpus(ray))))
        # The writer first: it takes out's lock and clears an earlier run's files there.
        writer = job.writer(out)
        remote = ray.remote(_run_chunk).options(
            num_cpus=threads or 1, max_retries=max_retries, retry_exceptions=False
        )
        pending = {
            remote.remote(worker_args, job.config_hash, lo, hi, out, threads): (lo, hi)
            for lo, hi in _chunks(total, chunk)
        }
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
        except BaseException as e:
            _cancel(ray, pending)
            # The files first: they hold what was written, marked by PARTIAL with why.
            if isinstance(e, KeyboardInterrupt):
                writer.finish(interrupted=int(signal.SIGINT))
            else:
                writer.finish(reason=f"stopped: {_cause(e)}")
            try:
                bar.close()
            finally:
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
    returns the dict of :func:`stewart.tune`. ``progress``: a bar of evaluations on stderr
    (True), none (False), or a callable ``progress(iteration, evaluations, best_cost)``; an
    exception it raises stops the tuning at the next batch and is raised. On Ctrl-C the search
    stops as ``stewart tune`` stops after SIGINT: the best point found so far is written,
    marked interrupted in ``summary.json``, and then ``KeyboardInterrupt`` is raised.
    ``address``, ``threads`` and ``max_retries`` as for :func:`experiment`.
    """
    ray = _ray()
    chunk = _count(chunk, "chunk")
    threads = _count(threads, "threads")
    _count(max_retries, "max_retries", low=0)
    if montecarlo is None:
        raise ValueError("a distributed tuning is a robust one: give montecarlo=N")
    # The workers read the same paths, whatever their working folder.
    out = os.path.abspath(os.fspath(out))
    config = os.path.abspath(os.fspath(config))
    options = dict(tune_options)
    options["montecarlo"] = montecarlo
    worker_args = (config, tuple(sorted(options.items())))
    job = _build("tune", worker_args)
    draws = job.draws
    chunk = draws if chunk is None else chunk
    started = _connect(ray, address)
    try:
        remote = ray.remote(_draw_costs).options(
            num_cpus=threads or 1, max_retries=max_retries, retry_exceptions=False
        )

        def runner(which, scenario, jobs):
            refs = [
                [
                    remote.remote(
                        worker_args, job.config_hash, which, scenario, x, bound, lo, hi, threads
                    )
                    for lo, hi in _chunks(draws, chunk)
                ]
                for x, bound in jobs
            ]
            try:
                results = [ray.get(parts) for parts in refs]
            except BaseException:
                _cancel(ray, [ref for parts in refs for ref in parts])
                raise
            return [[c for part in parts for c in part] for parts in results]

        bar = None
        if progress is True:
            bar = Progress(job.max_evaluations, "tune: evaluations")

            def show(iteration, evaluations, best_cost):
                bar.what = f"tune: iteration {iteration}, best J {best_cost:.6g}, evaluations"
                bar.update(evaluations - bar.done)

            observer = show
        elif progress:
            observer = progress
        else:
            observer = None
        try:
            return job.run(out, runner, observer)
        finally:
            if bar is not None:
                bar.close()
    finally:
        if started:
            ray.shutdown()
