"""A Monte Carlo of the realistic experiment in a few lines: 20 draws per controller.

    python examples/python/montecarlo.py
"""

import pathlib

import numpy as np

import stewart

EXPERIMENT = pathlib.Path(__file__).resolve().parents[2] / "configs" / "realistic-experiment.toml"

rows = stewart.experiment(EXPERIMENT, runs=20, seed=1, duration=4.0, scenarios=["vertical"])
for controller in dict.fromkeys(rows["controller"]):
    mine = np.array(rows["controller"]) == controller
    cost = rows["cost"][mine]
    print(f"{controller:>22}: J mean {np.nanmean(cost):.4f}  p95 {np.nanpercentile(cost, 95):.4f}")

# Draw 3 of one controller as an ordinary run config, run on its own:
config = stewart.draw(EXPERIMENT, 3, scenario="vertical", controller="SMC")
print(stewart.simulate(config, duration=4.0).metrics["cost"])
