"""A PD controller with gravity compensation written in numpy, run in the Rust loop.

The controller sees what a built-in one sees (with leg encoders: the estimate) and its
forces are clamped to the force limit like any controller's.

    python examples/python/pd_controller.py
"""

import pathlib

import numpy as np

import stewart

CONFIGS = pathlib.Path(__file__).resolve().parents[2] / "configs"


class PD:
    """tau = J^-T (G + M (qdd_ref + Kd ed + Kp e)): PD in task space on the rigid-body model."""

    diagnostics = [f"e_norm_{c}" for c in ("trans", "rot")]

    def __init__(self, model, kp=400.0, kd=40.0):
        self.model, self.kp, self.kd = model, kp, kd

    def reset(self):
        pass

    def compute(self, t, q, qd, q_ref, qd_ref, qdd_ref):
        e, ed = q_ref - q, qd_ref - qd
        terms = self.model.terms(q, qd)
        wrench = terms["gravity"] + terms["coriolis"] + terms["mass"] @ (qdd_ref + self.kd * ed + self.kp * e)
        tau = np.linalg.solve(terms["jacobian"].T, wrench)
        return tau, [np.linalg.norm(e[:3]), np.linalg.norm(e[3:])]


config = stewart.Config.load(CONFIGS / "paper.toml")
pd = stewart.simulate(config, controller=PD(stewart.Model(config)))
smc = stewart.simulate(config)
for name, run in [("PD (numpy)", pd), ("alphaGamma SMC", smc)]:
    m = run.metrics
    print(f"{name:>15}: RMS e_theta {m['rms_e_theta']:.3e} rad, peak tau {m['peak_tau_max']:.1f} N, J {m['cost']:.4f}")
print("logged:", pd.columns[pd.columns.index("ed_psi") + 1 : pd.columns.index("tau_cmd_1")])
