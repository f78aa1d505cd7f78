"""Ray against the command line, side by side in one run (BENCHMARKS.md, "Ray").

    cargo build --release --bin stewart && pip install "./crates/python[ray]"
    python crates/python/benches/ray_bench.py [--runs 25] [--repeat 3]

Measures, on configs/realistic-experiment.toml with --runs R (8 controllers × 2 scenarios × R
runs of 10 s):
- `stewart experiment` with 1 and 2 threads (wall time, best of --repeat);
- stewart.distributed.experiment on a local Ray of 1 and 2 CPUs (1 thread per task), chunks of
  20, Ray's start excluded (it is timed on its own);
- the per-task overhead: the same 40 short runs (0.05 s) as 40 tasks of 1 and as 1 task of 40;
- the driver's cost per row (decoding a chunk's rows and writing montecarlo.csv);
and prints the table of BENCHMARKS.md with the 10⁵-draw estimate for 64 nodes of 32 cores.
"""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import ray

import stewart.distributed as distributed
from stewart._stewart import _MonteCarloJob

REPO = pathlib.Path(__file__).resolve().parents[3]
CONFIG = REPO / "configs" / "realistic-experiment.toml"
BIN = pathlib.Path(os.environ.get("STEWART_BIN") or REPO / "target" / "release" / "stewart")


def best(repeat, f):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def cli(runs, threads, out, duration=None):
    args = [str(BIN), "experiment", "--config", str(CONFIG), "--out", out, "--runs", str(runs)]
    if duration is not None:
        args += ["--duration", str(duration)]
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    subprocess.run(args, check=True, capture_output=True, env=env)


def on_ray(cpus, f):
    t = time.perf_counter()
    ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False)
    started = time.perf_counter() - t
    try:
        return started, f()
    finally:
        ray.shutdown()


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--runs", type=int, default=25)
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="ray-bench-"))
    job = _MonteCarloJob(str(CONFIG), a.runs)
    items = job.items
    print(f"# {items} runs (configs/realistic-experiment.toml --runs {a.runs}); "
          f"load before: {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs")
    cli1 = best(a.repeat, lambda: cli(a.runs, 1, str(tmp / "cli1")))
    cli2 = best(a.repeat, lambda: cli(a.runs, 2, str(tmp / "cli2")))

    def ray_run(out):
        return lambda: distributed.experiment(
            CONFIG, tmp / out, runs=a.runs, chunk=20, progress=False
        )

    start1, ray1 = on_ray(1, lambda: best(a.repeat, ray_run("ray1")))
    start2, ray2 = on_ray(2, lambda: best(a.repeat, ray_run("ray2")))
    same = all(
        (tmp / "cli2" / f).read_bytes() == (tmp / "ray2" / f).read_bytes()
        for f in ["montecarlo.csv", "montecarlo.md"]
    )

    # Per-task overhead: 40 short runs as 40 tasks of one and as one task of 40.
    short = {"runs": 3, "duration": 0.05}  # 8 × 2 × 3 = 48 runs
    short_items = _MonteCarloJob(str(CONFIG), 3, None, 0.05).items

    def tasks(chunk):
        return lambda: distributed.experiment(
            CONFIG, tmp / f"short{chunk}", chunk=chunk, progress=False, **short
        )

    _, (many, one) = on_ray(1, lambda: (best(a.repeat, tasks(1)), best(a.repeat, tasks(short_items))))
    per_task = (many - one) / (short_items - 1)

    # The driver's serial cost per row: decode and write the chunks of a finished run.
    texts = []
    for lo in range(0, items, 20):
        texts.append((lo, min(lo + 20, items), job.run_chunk(lo, min(lo + 20, items), str(tmp / "w"), 2)))

    def pushes(chunks):
        """Seconds of the writer's pushes alone (what the driver does as chunks arrive)."""
        w = job.writer(str(tmp / "w"))
        t = time.perf_counter()
        for lo, hi, text in chunks:
            w.push(lo, hi - lo, text)
        spent = time.perf_counter() - t
        w.finish(reason="benchmark: no figures")
        return spent

    driver = min(pushes(texts) for _ in range(a.repeat)) / items
    # Rows after the first 200 draws carry no e(t) samples: the same rows without them.
    import json

    def strip(text):
        lines = []
        for line in text.decode().splitlines():
            row = json.loads(line)
            row.pop("e", None)
            lines.append(json.dumps(row, ensure_ascii=False))
        return ("\n".join(lines) + "\n").encode()

    plain_texts = [(lo, hi, strip(t)) for lo, hi, t in texts]

    driver_plain = min(pushes(plain_texts) for _ in range(a.repeat)) / items
    print(f"load after: {os.getloadavg()[0]:.2f}")
    per_run = cli1 / items
    rows = [
        ("stewart experiment, 1 thread", cli1, cli1 / items),
        ("stewart experiment, 2 threads", cli2, cli2 / items),
        ("Ray, 1 CPU, chunks of 20", ray1, ray1 / items),
        ("Ray, 2 CPUs, chunks of 20", ray2, ray2 / items),
    ]
    print("| what | wall s | per run ms |")
    print("|---|---|---|")
    for name, t, r in rows:
        print(f"| {name} | {t:.2f} | {1e3 * r:.2f} |")
    print(f"\nRay overhead per run against the CLI: 1 CPU {100 * (ray1 / cli1 - 1):+.1f} %, "
          f"2 CPUs {100 * (ray2 / cli2 - 1):+.1f} %")
    print(f"Ray scaling 1 → 2 CPUs: speed-up {ray1 / ray2:.2f}, efficiency {ray1 / ray2 / 2:.0%}; "
          f"CLI 1 → 2 threads: {cli1 / cli2:.2f}")
    print(f"Ray start: {start1:.1f} s (1 CPU), {start2:.1f} s (2 CPUs); files equal to the CLI's: {same}")
    print(f"per-task overhead: {1e3 * per_task:.2f} ms ({short_items} tasks {many:.2f} s, 1 task {one:.2f} s)")
    print(f"driver per row: {1e6 * driver:.0f} µs with e(t) samples (the first 200 draws of a run), "
          f"{1e6 * driver_plain:.0f} µs without")
    draws, nodes, cores, chunk = 100_000, 64, 32, 100
    pairs = items // a.runs
    n = draws * pairs
    work = n * per_run / (nodes * cores)
    overhead = (n / chunk) * per_task / (nodes * cores)
    serial = pairs * 200 * driver + (n - pairs * 200) * driver_plain
    print(f"10^5 draws of this file ({pairs} runs of 10 s each, {n:.2e} runs) on {nodes}×{cores} cores, "
          f"chunks of {chunk}: work {work:.0f} s + task overhead {overhead:.1f} s; the driver writes "
          f"the rows as they come, {serial:.0f} s; so about max = {max(work + overhead, serial):.0f} s "
          f"(one core: {n * per_run / 3600:.0f} h)")


if __name__ == "__main__":
    sys.exit(main())
