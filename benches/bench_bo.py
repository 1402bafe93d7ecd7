"""GP-LCB's suggestion time: the analytic-gradient search (`turbo.agents.bo.lcb_with_gradient`)
against the finite-difference search it replaced (L-BFGS-B on `GaussianProcessRegressor.predict`,
one point a call, from the same starts), on the same GP, in one run.

    python benches/bench_bo.py                  # 4 inputs, 100 observations, 5 repeats
    python benches/bench_bo.py --observations 40 --repeats 3 --out bo.json

Prints, and writes to ``--out`` as JSON, each search's median wall time per suggestion, the
ratio, and the acquisition each reached (the analytic search's should be no higher).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np
from scipy.optimize import minimize
from turbo.agents.bo import GPLCB, BOConfig, lcb_with_gradient


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--observations", type=int, default=100)
    ap.add_argument("--dim", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", type=pathlib.Path, default=None)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    opt = GPLCB(BOConfig(bounds=((-1.0, 1.0),) * args.dim, seed=0, noise=0.1))
    for _ in range(args.observations):
        x = rng.uniform(-1.0, 1.0, args.dim)
        opt.observe(x, float(np.sum((x - 0.3) ** 2) + 0.1 * rng.normal()))
    kappa = opt.config.kappa
    times: dict[str, list[float]] = {"analytic": [], "finite_difference": []}
    reached: dict[str, float] = {}
    for _ in range(args.repeats):
        state = opt._rng.bit_generator.state
        t0 = time.perf_counter()
        u = opt._to_unit(opt.suggest())
        times["analytic"].append(time.perf_counter() - t0)
        reached["analytic"] = lcb_with_gradient(opt._gp(), kappa)(u)[0]
        opt._rng.bit_generator.state = state
        t0 = time.perf_counter()
        gp = opt._gp()

        def lcb(v: np.ndarray, gp: object = gp) -> float:
            mu, sd = gp.predict(v.reshape(1, -1), return_std=True)  # type: ignore[attr-defined]
            return float(mu[0] - kappa * sd[0])

        starts = np.vstack(
            [
                opt._to_unit(np.array(opt.xs))[int(np.argmin(opt.ys))],
                opt._rng.random((opt.config.n_restarts - 1, args.dim)),
            ]
        )
        best = min(minimize(lcb, s, method="L-BFGS-B", bounds=[(0.0, 1.0)] * args.dim).fun for s in starts)
        times["finite_difference"].append(time.perf_counter() - t0)
        reached["finite_difference"] = float(best)
    result = {
        "observations": args.observations,
        "dim": args.dim,
        "median_s": {k: float(np.median(v)) for k, v in times.items()},
        "speedup": float(np.median(times["finite_difference"]) / np.median(times["analytic"])),
        "acquisition_reached": reached,
    }
    print(json.dumps(result, indent=2))
    if args.out is not None:
        args.out.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
