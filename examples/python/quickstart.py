"""Load the paper's config, simulate it, and plot the pitch error e_theta.

    pip install ./crates/python        # from the repository root
    python examples/python/quickstart.py
"""

import pathlib

import stewart

CONFIGS = pathlib.Path(__file__).resolve().parents[2] / "configs"

config = stewart.Config.load(CONFIGS / "paper.toml")
run = stewart.simulate(config)  # 10 s at 1 ms, the GIL released
print(run)
print(f"RMS e_theta = {run.metrics['rms_e_theta']:.3e} rad, cost J = {run.metrics['cost']:.4f}")

t, e_theta = run.log["t"], run.log["e_theta"]
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no figure (pip install matplotlib)")
else:
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(t, e_theta)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("e_theta (rad)")
    ax.set_title("Pitch tracking error, the paper's alphaGamma controller")
    fig.tight_layout()
    out = pathlib.Path("results/python")
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "e_theta.png", dpi=120)
    print(f"wrote {out / 'e_theta.png'}")

# The folder `stewart simulate --out` writes (trajectory.csv and metrics.csv byte for byte).
run.save("results/python/paper-run")
