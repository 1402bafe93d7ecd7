"""DDPG across training seeds, on the study's protocol: does it beat the PI every time, and how fast.

    pip install '.[rl]' && python benches/bench_ddpg.py --case a --seeds 10
    python benches/bench_ddpg.py --case a --seeds 10 --timing-baseline   # adds the old settings' time
    python benches/bench_ddpg.py --case a --seeds 5 --set action_repeat=1 --set gamma=0.999  # an ablation

Each training seed ``t`` trains DDPG with the config's ``[ddpg]`` table on the training winds
``100000 + 1000 t + e`` (`turbo.experiments.train.train_ddpg`, the run `turbo reproduce` does),
then plays the config's held-out winds (``[seeds].evaluate``, `ExperimentConfig.eval_seeds`: 8 winds) with the final
deterministic policy, step by step like every controller (`reproduce.evaluate_task`). The PI
plays the same winds. A seed *beats the PI* when its mean held-out return exceeds the PI's.

Prints, and writes to ``--out`` as JSON: per seed, the mean held-out return, its margin over the
PI, power, the lowest and highest rotor speed, the time above rated speed, trips, stalls (see
`STALL_OF_RATED`) and the training wall time; then k of n seeds that beat the PI with the 95 %
Clopper-Pearson interval, the median and IQR of the margin, and the evaluation episodes that
tripped, stalled or fell below 0.7 x rated speed (the PI's count too).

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
import polars as pl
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


#: A stall: the lowest rotor speed below 0.7 x rated and 10 % below the PI's lowest on the same
#: wind (the PI itself dips below 0.7 x rated in a deep lull: wind 1005 falls to 4.5 m/s).
STALL_OF_RATED, STALL_OF_PI = 0.7, 0.9


def held_out_stats(ev: pl.DataFrame, pi: pl.DataFrame, rated_rad_s: float) -> dict[str, Any]:
    """A trained controller's held-out summaries ``ev`` against the PI's ``pi`` on the same winds
    (`reproduce.evaluate_task` rows), as one result row."""
    both = ev.join(pi.select("eval_seed", pl.col("min_rotor_speed_rad_s").alias("pi_min")), on="eval_seed")
    low = both["min_rotor_speed_rad_s"].to_numpy()
    under = low < STALL_OF_RATED * rated_rad_s
    return {
        "returns": ev["total_reward"].to_list(),
        "mean_return": float(ev["total_reward"].mean()),  # type: ignore[arg-type]
        "margin": float(ev["total_reward"].mean()) - float(pi["total_reward"].mean()),  # type: ignore[arg-type]
        "mean_power_w": float(ev["mean_power_w"].mean()),  # type: ignore[arg-type]
        "min_rotor_speed_rad_s": float(low.min()),
        "max_rotor_speed_rad_s": float(ev["max_rotor_speed_rad_s"].max()),  # type: ignore[arg-type]
        "time_above_rated_s": float(ev["time_above_rated_s"].mean()),  # type: ignore[arg-type]
        "trips": int(ev["tripped"].sum()),
        "under_0p7_rated": int(under.sum()),
        "stalls": int((under & (low < STALL_OF_PI * both["pi_min"].to_numpy())).sum()),
    }


def k_of_n(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """How many rows beat the PI (``margin > 0``), its 95 % Clopper-Pearson interval, and the
    margin's median and IQR."""
    n = len(rows)
    k = sum(r["margin"] > 0 for r in rows)
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
    q1, med, q3 = np.percentile([r["margin"] for r in rows], [25, 50, 75])
    return {
        "beats_pi": k,
        "seeds": n,
        "clopper_pearson_95": [float(ci.low), float(ci.high)],
        "margin_median": float(med),
        "margin_iqr": [float(q1), float(q3)],
        "eval_trips": sum(r["trips"] for r in rows),
        "eval_stalls": sum(r["stalls"] for r in rows),
        "eval_under_0p7_rated": sum(r["under_0p7_rated"] for r in rows),
        "train_wall_s_median": statistics.median(r["train_wall_s"] for r in rows),
    }


def run_seed(
    env: dict[str, Any], ddpg: dict[str, Any], t: int, winds: list[int], root: pathlib.Path, pi: pl.DataFrame
) -> dict[str, Any]:
    """Trains turbo's DDPG on seed ``t`` and evaluates it on ``winds``; a `held_out_stats` row."""
    out = root / f"seed_{t}"
    t0 = time.perf_counter()
    log = train_ddpg(env, ddpg, train_seed=t, out_dir=out)
    wall = time.perf_counter() - t0
    ev = evaluate_task(
        env, "ddpg", winds, str(out / "eval.parquet"), train_seed=t, checkpoint=str(out / "checkpoint.pt")
    )
    rated = make_spec(env).rated_rotor_speed_rad_s
    return {"train_seed": t, "train_wall_s": wall, "episodes": log.height, **held_out_stats(ev, pi, rated)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="a", help="a, b or b_fatigue (the config case_<case>)")
    ap.add_argument("--seeds", type=int, default=10, help="how many training seeds")
    ap.add_argument("--episodes", type=int, default=None, help="training episodes (default: the config's)")
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=JSON", help="override a [ddpg] key (repeatable)"
    )
    ap.add_argument("--label", default=None, help="the row's name in REPORT.md's ablation table")
    ap.add_argument("--first-seed", type=int, default=0, help="the first training seed")
    ap.add_argument("--timing-baseline", action="store_true", help="also time one run of the old settings")
    ap.add_argument("--out", type=pathlib.Path, default=None, help="JSON results")
    args = ap.parse_args()

    cfg = load_config(f"case_{args.case}")
    env = resolved_env(cfg)
    ddpg = dict(cfg.ddpg)
    if args.episodes is not None:
        ddpg["total_episodes"] = args.episodes
    for item in args.set:
        key, _, value = item.partition("=")
        ddpg[key] = json.loads(value)
    if args.set:
        print("[ddpg] overrides:", ", ".join(args.set))
    winds = list(cfg.eval_seeds)
    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(tmp)
        pi = evaluate_task(env, "pi", winds, str(root / "pi.parquet"))
        pi_return = float(pi["total_reward"].mean())  # type: ignore[arg-type]
        pi_stats = held_out_stats(pi, pi, make_spec(env).rated_rotor_speed_rad_s)
        rows = []
        print(
            f"case {args.case}: PI mean held-out return {pi_return:.1f} on winds {winds[0]}..{winds[-1]} "
            f"(its lowest rotor speed {pi_stats['min_rotor_speed_rad_s']:.3f} rad/s)"
        )
        print(
            f"{'seed':>4} {'return':>9} {'vs PI':>8} {'MW':>6} {'min w':>6} {'max w':>6} {'above':>6} "
            f"{'trips':>5} {'stalls':>6} {'wall s':>7}"
        )
        for t in range(args.first_seed, args.first_seed + args.seeds):
            r = run_seed(env, ddpg, t, winds, root, pi)
            rows.append(r)
            print(
                f"{t:>4} {r['mean_return']:>9.1f} {r['margin']:>+8.1f} {r['mean_power_w'] / 1e6:>6.3f} "
                f"{r['min_rotor_speed_rad_s']:>6.3f} {r['max_rotor_speed_rad_s']:>6.3f} "
                f"{r['time_above_rated_s']:>6.1f} {r['trips']:>5} {r['stalls']:>6} {r['train_wall_s']:>7.1f}",
                flush=True,
            )
        summary: dict[str, Any] = {
            "case": args.case,
            "label": args.label,
            "overrides": args.set,
            "pi_mean_return": pi_return,
            "pi": pi_stats,
            "eval_episodes": len(rows) * len(winds),
            **k_of_n(rows),
        }
        lo, hi = summary["clopper_pearson_95"]
        q1, q3 = summary["margin_iqr"]
        print(
            f"beats the PI: {summary['beats_pi']} of {summary['seeds']} seeds (95 % CI {lo:.2f}-{hi:.2f}); "
            f"margin median {summary['margin_median']:+.1f}, IQR [{q1:+.1f}, {q3:+.1f}]; in "
            f"{summary['eval_episodes']} evaluation episodes {summary['eval_trips']} trips, "
            f"{summary['eval_stalls']} stalls, {summary['eval_under_0p7_rated']} below 0.7 x rated "
            f"(the PI: {pi_stats['under_0p7_rated']} of {len(winds)}); median training time "
            f"{summary['train_wall_s_median']:.1f} s"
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
