"""DDPG across training seeds, on the study's protocol: does it beat the PI every time, and how fast.

    pip install '.[rl]' && python benches/bench_ddpg.py --case a --seeds 10
    python benches/bench_ddpg.py --case a --seeds 10 --timing-baseline   # adds the old settings' time

Each training seed ``t`` trains DDPG with the config's ``[ddpg]`` table on the training winds
``100000 + 1000 t + e`` (`turbo.experiments.train.train_ddpg`, the run `turbo reproduce` does),
then plays the config's held-out winds (``[seeds].evaluate``, 8 winds) with the final
deterministic policy, step by step like every controller (`reproduce.evaluate_task`). The PI
plays the same winds. A seed *beats the PI* when its mean held-out return exceeds the PI's.

Prints, and writes to ``--out`` as JSON: per seed, the mean held-out return, its margin over the
PI, power, the lowest and highest rotor speed, trips, stalls (min omega < 0.7 x rated) and the
training wall time; then k of n seeds that beat the PI with the 95 % Clopper-Pearson interval,
the median and IQR of the margin, and the number of evaluation episodes that stalled or tripped.

``--timing-baseline`` also trains one seed with the settings DDPG had before the residual
action form (rate actions every 0.025 s, OU noise, 8,000 warm-up steps, 2 updates per round
step) on the same code and machine, and prints the ratio of wall times. Runs are sequential, one
torch thread each: the times are one core's, on whatever else the machine is doing.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import sys
import tempfile
import time
from typing import Any

import numpy as np
from scipy.stats import binomtest
from turbo.experiments.config import load_config
from turbo.experiments.evaluate import make_spec
from turbo.experiments.reproduce import evaluate_task
from turbo.experiments.train import resolved_env, train_ddpg

#: DDPG's settings before the residual action form (the configs' [ddpg] table until then).
OLD_SETTINGS: dict[str, Any] = {
    "total_episodes": 40,
    "num_envs": 4,
    "updates_per_step": 2,
    "actor_lr": 1e-4,
    "noise_sigma": 0.05,
    "observe": ["pitch", "torque"],
}


def run_seed(
    env: dict[str, Any], ddpg: dict[str, Any], t: int, winds: list[int], root: pathlib.Path
) -> dict[str, Any]:
    out = root / f"seed_{t}"
    t0 = time.perf_counter()
    log = train_ddpg(env, ddpg, train_seed=t, out_dir=out)
    wall = time.perf_counter() - t0
    ev = evaluate_task(
        env, "ddpg", winds, str(out / "eval.parquet"), train_seed=t, checkpoint=str(out / "checkpoint.pt")
    )
    return {
        "train_seed": t,
        "train_wall_s": wall,
        "episodes": log.height,
        "returns": ev["total_reward"].to_list(),
        "mean_return": float(ev["total_reward"].mean()),  # type: ignore[arg-type]
        "mean_power_w": float(ev["mean_power"].mean()),  # type: ignore[arg-type]
        "min_rotor_speed_rad_s": float(ev["min_rotor_speed"].min()),  # type: ignore[arg-type]
        "max_rotor_speed_rad_s": float(ev["max_rotor_speed"].max()),  # type: ignore[arg-type]
        "time_above_rated_s": float(ev["time_above_rated_s"].mean()),  # type: ignore[arg-type]
        "trips": int(ev["tripped"].sum()),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="a", help="a, b or b_fatigue (the config case_<case>)")
    ap.add_argument("--seeds", type=int, default=10, help="training seeds 0 .. n-1")
    ap.add_argument("--episodes", type=int, default=None, help="training episodes (default: the config's)")
    ap.add_argument("--timing-baseline", action="store_true", help="also time one run of the old settings")
    ap.add_argument("--out", type=pathlib.Path, default=None, help="JSON results")
    args = ap.parse_args()

    cfg = load_config(f"case_{args.case}")
    env = resolved_env(cfg)
    ddpg = dict(cfg.ddpg)
    if args.episodes is not None:
        ddpg["total_episodes"] = args.episodes
    winds = list(cfg.seeds.evaluate)
    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(tmp)
        pi = evaluate_task(env, "pi", winds, str(root / "pi.parquet"))
        pi_return = float(pi["total_reward"].mean())  # type: ignore[arg-type]
        rated = make_spec(env).rated_rotor_speed
        rows = []
        print(f"case {args.case}: PI mean held-out return {pi_return:.1f} on winds {winds[0]}..{winds[-1]}")
        print(
            f"{'seed':>4} {'return':>9} {'vs PI':>8} {'MW':>6} {'min w':>6} {'max w':>6} {'trips':>5} {'wall s':>7}"
        )
        for t in range(args.seeds):
            r = run_seed(env, ddpg, t, winds, root)
            r["margin"] = r["mean_return"] - pi_return
            r["stalled"] = r["min_rotor_speed_rad_s"] < 0.7 * rated
            rows.append(r)
            print(
                f"{t:>4} {r['mean_return']:>9.1f} {r['margin']:>+8.1f} {r['mean_power_w'] / 1e6:>6.3f} "
                f"{r['min_rotor_speed_rad_s']:>6.3f} {r['max_rotor_speed_rad_s']:>6.3f} {r['trips']:>5} "
                f"{r['train_wall_s']:>7.1f}",
                flush=True,
            )
        n = len(rows)
        k = sum(r["margin"] > 0 for r in rows)
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
        margins = np.array([r["margin"] for r in rows])
        q1, med, q3 = np.percentile(margins, [25, 50, 75])
        summary: dict[str, Any] = {
            "case": args.case,
            "pi_mean_return": pi_return,
            "beats_pi": k,
            "seeds": n,
            "clopper_pearson_95": [ci.low, ci.high],
            "margin_median": med,
            "margin_iqr": [q1, q3],
            "eval_episodes": n * len(winds),
            "eval_trips": sum(r["trips"] for r in rows),
            "eval_stalls_seeds": sum(r["stalled"] for r in rows),
            "train_wall_s_median": statistics.median(r["train_wall_s"] for r in rows),
        }
        print(
            f"beats the PI: {k} of {n} seeds (95 % CI {ci.low:.2f}-{ci.high:.2f}); margin median {med:+.1f}, "
            f"IQR [{q1:+.1f}, {q3:+.1f}]; trips {summary['eval_trips']} and seeds with a stall "
            f"{summary['eval_stalls_seeds']} in {summary['eval_episodes']} evaluation episodes; "
            f"median training time {summary['train_wall_s_median']:.1f} s"
        )
        if args.timing_baseline:
            old = {**OLD_SETTINGS, "total_episodes": ddpg["total_episodes"]}
            t0 = time.perf_counter()
            train_ddpg(env, old, train_seed=0, out_dir=root / "old_settings")
            old_wall = time.perf_counter() - t0
            summary["old_settings_wall_s"] = old_wall
            summary["speedup"] = old_wall / summary["train_wall_s_median"]
            print(
                f"old settings: {old_wall:.1f} s for one run; {summary['speedup']:.1f} x the median run above"
            )
    if args.out is not None:
        args.out.write_text(json.dumps({"summary": summary, "seeds": rows}, indent=2))


if __name__ == "__main__":
    sys.exit(main())
