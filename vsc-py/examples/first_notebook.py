"""What a notebook user writes first: fly the CSM and the DSM of the ALV
study, plot them if matplotlib is there, check the margins against
python-control if it is there, and fly a plant of one's own.

    python vsc-py/examples/first_notebook.py [--plot FILE.png]
"""

import sys

import numpy as np

import vsc
from vsc import alv

sc = alv.Scenario()  # the paper's vehicle, program and disturbances
csm, csm_trace = alv.simulate(sc, "csm")  # the paper's constants: rho = 0.01 < f12
dsm, dsm_trace = alv.simulate(sc, "dsm")  # W(s) redesigned on line
for m in (csm, dsm):
    print(f"{m['law']}: completed {m['completed']}, max |theta_e| {m['max_abs_theta_e_deg']:.4g} deg, "
          f"TV delta_c {m['tv_delta_c_deg']:.4g} deg")
assert dsm["completed"] and dsm["max_abs_theta_e_deg"] < 1.0, "the DSM holds the unmatched disturbances"
assert csm["max_abs_theta_e_deg"] > 10.0, "the CSM at rho = 0.01 does not"

try:  # pandas in one line, if it is there
    import pandas as pd

    print(pd.DataFrame(dsm_trace).describe().T[["min", "max"]].head(6))
except ImportError:
    pass

# The frozen-time margins, and python-control's opinion of the same loop.
row = alv.analyze(sc, "dsm", at=40.0)
print(f"DSM at 40 s: phase margin {row['pm_deg'][0]:.2f} deg at {row['w_pm_rad_s'][0]:.4g} rad/s, "
      f"delay margin {row['delay_margin_ms'][0]:.3g} ms")
try:
    import control

    A, B, C, D = alv.frozen_loop(sc, "dsm", 40.0)
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(control.ss(A, B, C, D), returnall=True)
    i = int(np.argmin(np.abs(pm)))
    print(f"python-control: phase margin {pm[i]:.2f} deg at {wgc[i]:.4g} rad/s")
    assert abs(pm[i] - row["pm_deg"][0]) < 1e-6 * abs(pm[i])
except ImportError:
    print("(python-control is not installed: margins not cross-checked)")

# A plant of your own: a lag behind an integrator with an unmatched offset.
plant = vsc.RegularPlant([[-1.0]], [[1.0]], [[0.0]], 0.0, 1.0, f1=0.5)
law = vsc.ReachingLaw.saturation(rho=2.0, eps=0.01)
for name, manifold in [("CSM", vsc.ConventionalManifold([2.0])), ("DSM", vsc.DynamicManifold([1.0], wn=2.0))]:
    tr = vsc.simulate(plant, vsc.Controller(manifold, law), [0.3, 0.0], 20.0, 1e-3, every=100)
    print(f"{name} on the lag: x1(20 s) = {tr['x1[0]'][-1]:.3g}")

if "--plot" in sys.argv:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("(matplotlib is not installed: no plot)")
    else:
        out = sys.argv[sys.argv.index("--plot") + 1]
        fig, ax = plt.subplots(figsize=(8, 4))
        for tr, label in [(csm_trace, "CSM, paper constants"), (dsm_trace, "DSM, defaults")]:
            ax.semilogy(tr["t_s"], np.degrees(np.abs(tr["theta_c_rad"] - tr["theta_rad"])) + 1e-6, label=label)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("|theta_e| (deg)")
        ax.legend()
        fig.savefig(out, dpi=100)
        print(f"wrote {out}")
