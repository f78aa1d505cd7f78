"""A Monte Carlo, and optionally a robust tuning, on a Ray cluster (docs/monte-carlo.md, "On Ray").

On one machine (a local Ray is started and stopped here):

    pip install "./crates/python[ray]"
    python examples/cluster/ray_experiment.py configs/realistic-experiment.toml results/ray

On a cluster, from a node of it, with the repository (the config and its .fis files) and OUT
on a file system every node sees, and the package installed on every node:

    python examples/cluster/ray_experiment.py CONFIG OUT --address auto --chunk 40

OUT then holds montecarlo.csv, montecarlo.md and the figures, byte for byte those of
`stewart experiment --config CONFIG --out OUT`. With --tune N it also runs
`stewart tune --config CONFIG --montecarlo N` on the cluster into OUT/tune.
"""

import argparse
import sys

import stewart.distributed as distributed


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("config", help="an experiment file with a [montecarlo] table")
    p.add_argument("out", help="the folder to write (as stewart experiment --out)")
    p.add_argument("--address", default=None, help="a Ray cluster (default: a local Ray)")
    p.add_argument("--runs", type=int, default=None, help="draws (as --runs)")
    p.add_argument("--seed", type=int, default=None, help="seed (as --seed)")
    p.add_argument("--chunk", type=int, default=None, help="(run, draw) items per task")
    p.add_argument("--tune", type=int, default=None, metavar="N",
                   help="also tune the config's fuzzy systems on its first N draws")
    p.add_argument("--max-evaluations", type=int, default=None)
    a = p.parse_args(argv)
    result = distributed.experiment(
        a.config, a.out, runs=a.runs, address=a.address, chunk=a.chunk, seed=a.seed
    )
    print(result.summary)
    print(f"wrote {len(result['draw'])} rows and {len(result.figures)} figures into {a.out}")
    if a.tune:
        options = {}
        if a.max_evaluations:
            options["max_evaluations"] = a.max_evaluations
        tuned = distributed.tune(
            a.config, f"{a.out}/tune", montecarlo=a.tune, address=a.address, **options
        )
        print(tuned["tables"])
        print(f"J {tuned['start_cost']:.6g} -> {tuned['best_cost']:.6g} "
              f"in {tuned['evaluations']} evaluations ({tuned['stop']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
