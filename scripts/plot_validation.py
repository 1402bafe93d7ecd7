"""docs/img/validation_fixed_vs_8ms.png: turbo's structural plant over OpenFAST on fixed_vs_8ms.

python scripts/plot_validation.py
"""

import sys

sys.path.insert(0, "tests")
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import polars as pl
from test_structure import RPM, play_fixed_vs

ref = pl.read_csv("tests/data/openfast/fixed_vs_8ms.csv")
ours = play_fixed_vs("bem")
fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
for a, (name, scale, unit) in zip(
    ax, [("TwrBsMyt", 1e3, "kN m"), ("TTDspFA", 1.0, "m"), ("RotSpeed", RPM, "rpm")]
):
    col = "rotor_speed" if name == "RotSpeed" else name
    a.plot(ref["Time"], ref[name], "k", lw=1.2, label="OpenFAST v5.0")
    a.plot(ours["time"], ours[col] / scale, "C1--", lw=1.0, label="turbo, plant='structural', aero='bem'")
    a.set_ylabel(f"{name} ({unit})")
ax[0].legend(loc="lower right")
ax[-1].set_xlabel("time (s)")
ax[0].set_title("fixed_vs_8ms: 8 m/s, simple torque law, pitch 0, OpenFAST's initial state")
fig.tight_layout()
fig.savefig("docs/img/validation_fixed_vs_8ms.png", dpi=90)
