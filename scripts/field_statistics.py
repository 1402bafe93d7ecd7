"""turbo's IEC full fields (`WindSeries.iec_field`) against TurbSim's of the same inputs: the
OpenFAST references' TurbSim input (10.5 m/s, class B, shear 0.2, 13 x 13 points over 145 m,
20 Hz) on seeds 1-4, and turbo's fields on seeds 1-4.

    python scripts/field_statistics.py CASE    # CASE: a folder for the TurbSim boxes (reused)

Prints the hub's standard deviations of u, v, w, the low- and high-frequency spectrum of u, and
u's coherence between points 12, 24 and 48 m apart in three bands beside IEC's formula (the real
part of the pooled cross-spectrum over the pooled auto-spectra, every pair of the hub's row).
docs/campaign.md quotes them.
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np
from scipy.signal import csd, welch
from turbo.plant import WindSeries
from validate_turbulent import make_wind

REFS = pathlib.Path(__file__).resolve().parents[2] / "shared" / "refs" / "openfast"
TIMES = np.arange(0.0, 600.0, 0.05)
ROW_Y = (np.arange(13) - 6) * (145.0 / 12.0)
BANDS = [(0.01, 0.05), (0.05, 0.1), (0.1, 0.2)]


def hub_stats(w: WindSeries) -> list[float]:
    hub = np.array([w.field_at(t, 0.0, 0.0) for t in TIMES])
    f, p = welch(hub[:, 0] - hub[:, 0].mean(), fs=20.0, nperseg=4096)
    return [*hub.std(axis=0), p[(f > 0.005) & (f < 0.05)].mean(), p[(f > 0.5) & (f < 2.0)].mean()]


def coherency(rows: list[np.ndarray], sep: int) -> list[float]:
    num, den = np.zeros(len(BANDS)), np.zeros(len(BANDS))
    for r in rows:
        for i in range(13 - sep):
            a, b = r[i] - r[i].mean(), r[i + sep] - r[i + sep].mean()
            f, sab = csd(a, b, fs=20.0, nperseg=2048)
            _, saa = welch(a, fs=20.0, nperseg=2048)
            _, sbb = welch(b, fs=20.0, nperseg=2048)
            for k, (lo, hi) in enumerate(BANDS):
                m = (f >= lo) & (f < hi)
                num[k] += sab[m].real.sum()
                den[k] += np.sqrt(saa[m] * sbb[m]).sum()
    return list(num / den)


def main() -> None:
    case = pathlib.Path(sys.argv[1])
    theirs = [WindSeries.from_turbsim(make_wind(REFS, case, s)) for s in range(1, 5)]
    ours = [WindSeries.iec_field(mean_m_s=10.5, duration_s=600.0, seed=s) for s in range(1, 5)]
    names = ["std u", "std v", "std w", "PSD u 0.005-0.05 Hz", "PSD u 0.5-2 Hz"]
    a = np.mean([hub_stats(w) for w in ours], axis=0)
    b = np.mean([hub_stats(w) for w in theirs], axis=0)
    print("| hub statistic | turbo | TurbSim | ratio |\n|---|---|---|---|")
    for n, x, y in zip(names, a, b, strict=True):
        print(f"| {n} | {x:.4g} | {y:.4g} | {x / y:.3f} |")
    rows_ours = [np.array([[w.field_at(t, y, 0.0)[0] for t in TIMES] for y in ROW_Y]) for w in ours[:3]]
    rows_theirs = [np.array([[w.field_at(t, y, 0.0)[0] for t in TIMES] for y in ROW_Y]) for w in theirs[:3]]
    print("\n| separation | band, Hz | turbo | TurbSim | IEC |\n|---|---|---|---|---|")
    for sep in (1, 2, 4):
        r = sep * 145.0 / 12.0
        for (lo, hi), x, y in zip(BANDS, coherency(rows_ours, sep), coherency(rows_theirs, sep), strict=True):
            iec = np.exp(-12.0 * np.hypot(0.5 * (lo + hi) * r / 10.5, 0.12 * r / (8.1 * 42.0)))
            print(f"| {r:.1f} m | {lo:g}-{hi:g} | {x:.3f} | {y:.3f} | {iec:.3f} |")


if __name__ == "__main__":
    main()
