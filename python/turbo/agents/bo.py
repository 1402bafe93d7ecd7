"""GP-LCB Bayesian optimisation, ask/tell, as in the seed: a Gaussian process with a Matérn 1.5
kernel (scikit-learn) as the surrogate and a lower confidence bound as the acquisition.

The objective is minimised (pass -R for a reward R). Inputs are scaled to the unit box before
the GP sees them; outputs are standardised (``normalize_y``). The length scale is fixed at 1.0
on the unit box by default, as the seed states; ``length_scale_bounds`` lets the GP fit it.
The acquisition ``mu - kappa sigma`` is minimised by multi-start L-BFGS-B over the box, on its
analytic gradient (`lcb_with_gradient`).

>>> import numpy as np
>>> from turbo.agents.bo import BOConfig, GPLCB
>>> opt = GPLCB(BOConfig(bounds=((-1.0, 1.0), (-1.0, 1.0)), n_initial=4, seed=0))
>>> for _ in range(12):
...     x = opt.suggest()
...     opt.observe(x, float(np.sum((x - 0.3) ** 2)))
>>> bool(opt.best_y < 0.05)
True
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import polars as pl
from scipy.optimize import minimize as scipy_minimize
from scipy.stats import qmc
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import Matern

from turbo.atomic_io import write_text_atomic
from turbo.errors import ConfigError, InputError

__all__ = ["BOConfig", "GPLCB", "lcb_with_gradient", "minimize"]


#: The most inputs GP-LCB takes, and the largest initial design and restart count: a GP over
#: more is not what this optimiser is for, and the limits bound what a saved state can allocate.
MAX_DIM = 1000
MAX_DESIGN = 100_000
#: Random points screened for each suggestion besides the restarts, and how many of the best
#: are polished by L-BFGS-B.
SCREEN_POINTS = 512
POLISHED = 4


@dataclass(frozen=True)
class BOConfig:
    """Settings of GP-LCB. ``bounds`` holds one ``(low, high)`` per input."""

    bounds: tuple[tuple[float, float], ...] = ((-1.0, 1.0),) * 4
    n_initial: int = 8
    kappa: float = 2.0
    length_scale: float = 1.0
    length_scale_bounds: tuple[float, float] | None = None
    noise: float = 1e-6
    n_restarts: int = 16
    seed: int = 0
    #: With a scale ``s``, the GP models ``asinh(y / s)`` instead of ``y``: values within a few
    #: ``s`` of 0 keep their scale, rare large ones (an episode ended by a trip) are compressed
    #: and no longer flatten the rest of the surrogate. ``None``: the GP models ``y``.
    warp: float | None = None

    def __post_init__(self) -> None:
        if not self.bounds:
            raise InputError("bounds must hold at least one (low, high) pair")
        for i, (lo, hi) in enumerate(self.bounds):
            if not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
                raise InputError(f"bounds[{i}] = ({lo}, {hi}): need finite low < high")
        if len(self.bounds) > MAX_DIM:
            raise InputError(f"bounds holds {len(self.bounds)} pairs, at most {MAX_DIM}")
        if not (1 <= self.n_initial <= MAX_DESIGN and 1 <= self.n_restarts <= MAX_DESIGN):
            # a saved state's n_initial of 1e9 asked for a 30-GB design
            raise InputError(
                f"n_initial and n_restarts must be >= 1 and at most {MAX_DESIGN}, "
                f"got {self.n_initial} and {self.n_restarts}"
            )
        if not (self.kappa >= 0 and self.length_scale > 0 and self.noise >= 0):
            raise InputError("kappa and noise must be >= 0, length_scale > 0")
        if self.warp is not None and not (math.isfinite(self.warp) and self.warp > 0):
            raise InputError(f"warp must be a finite scale > 0 or None, got {self.warp}")


def lcb_with_gradient(
    gp: GaussianProcessRegressor, kappa: float
) -> Callable[[npt.NDArray[np.float64]], tuple[float, npt.NDArray[np.float64]]]:
    """The acquisition ``mu(u) - kappa sd(u)`` of a fitted Matérn-1.5 GP (``normalize_y``) and its
    analytic gradient, for L-BFGS-B: with ``k_i = (1 + sqrt3 r_i) exp(-sqrt3 r_i)`` over the
    scaled distance ``r_i = |(u - X_i) / l|``, ``dk_i/du = -3 exp(-sqrt3 r_i) (u - X_i) / l^2``,
    ``mu = m + s k.alpha`` and ``var = s^2 (1 - k.K^-1 k)``. Equal to ``gp.predict`` to rounding
    (tests/test_bo.py), and one call costs microseconds where a finite-difference search of
    ``predict`` took seconds a suggestion."""
    from scipy.linalg import solve_triangular

    x_train = np.asarray(gp.X_train_, dtype=np.float64)
    length = np.asarray(gp.kernel_.length_scale, dtype=np.float64)
    alpha = np.asarray(gp.alpha_, dtype=np.float64).reshape(-1)
    chol = np.asarray(gp.L_, dtype=np.float64)
    y_mean = float(np.asarray(gp._y_train_mean).reshape(-1)[0])
    y_std = float(np.asarray(gp._y_train_std).reshape(-1)[0])
    sqrt3 = math.sqrt(3.0)

    def f(u: npt.NDArray[np.float64]) -> tuple[float, npt.NDArray[np.float64]]:
        diff = (u[None, :] - x_train) / length  # (n, d)
        r = np.sqrt(np.sum(diff * diff, axis=1))
        e = np.exp(-sqrt3 * r)
        k = (1.0 + sqrt3 * r) * e
        dk = -3.0 * e[:, None] * diff / length  # (n, d)
        v = solve_triangular(chol, k, lower=True)
        var = max(1.0 - float(v @ v), 0.0)
        kinv_k = solve_triangular(chol.T, v, lower=False)
        mu = y_mean + y_std * float(k @ alpha)
        dmu = y_std * (dk.T @ alpha)
        sd = y_std * math.sqrt(var)
        if var > 1e-12:
            dsd = -y_std * (dk.T @ kinv_k) / math.sqrt(var)
        else:
            dsd = np.zeros_like(u)
        return mu - kappa * sd, np.asarray(dmu - kappa * dsd, dtype=np.float64)

    return f


class GPLCB:
    """Ask/tell optimiser: ``suggest()`` the next input, ``observe(x, y)`` its value."""

    def __init__(self, config: BOConfig) -> None:
        self.config = config
        self._bounds: npt.NDArray[np.float64] = np.array(config.bounds, dtype=np.float64)
        self._rng = np.random.default_rng(config.seed)
        design = qmc.LatinHypercube(d=len(config.bounds), seed=config.seed).random(config.n_initial)
        self._initial = self._from_unit(design)
        self.xs: list[npt.NDArray[np.float64]] = []
        self.ys: list[float] = []

    @property
    def dim(self) -> int:
        return len(self.config.bounds)

    def _to_unit(self, x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        lo, hi = self._bounds[:, 0], self._bounds[:, 1]
        return np.asarray((x - lo) / (hi - lo), dtype=np.float64)

    def _from_unit(self, u: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        lo, hi = self._bounds[:, 0], self._bounds[:, 1]
        return np.asarray(lo + u * (hi - lo), dtype=np.float64)

    def _gp(self) -> GaussianProcessRegressor:
        c = self.config
        bounds: Any = c.length_scale_bounds if c.length_scale_bounds is not None else "fixed"
        gp = GaussianProcessRegressor(
            kernel=Matern(length_scale=c.length_scale, length_scale_bounds=bounds, nu=1.5),
            alpha=max(c.noise, 1e-10),
            normalize_y=True,
            optimizer="fmin_l_bfgs_b" if c.length_scale_bounds is not None else None,
            random_state=c.seed,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            gp.fit(self._to_unit(np.array(self.xs)), self._warped(np.array(self.ys)))
        return gp

    def _warped(self, y: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        w = self.config.warp
        return y if w is None else np.asarray(np.arcsinh(y / w), dtype=np.float64)

    def suggest(self) -> npt.NDArray[np.float64]:
        """The next input: the initial design first, then the minimiser of the LCB."""
        n = len(self.ys)
        if n < len(self._initial):
            return np.array(self._initial[n], dtype=np.float64)
        gp = self._gp()
        kappa = self.config.kappa
        lcb = lcb_with_gradient(gp, kappa)
        starts = np.vstack(
            [
                self._to_unit(np.array(self.xs))[int(np.argmin(self.ys))],
                self._rng.random((self.config.n_restarts - 1, self.dim)),
            ]
        )
        # Screen the starts and a batch of random points (seeded by the evaluation's index, so a
        # resumed run draws the same) in one vectorised prediction; polish the best few, and the
        # incumbent's start, by L-BFGS-B on the analytic gradient.
        screen = np.random.default_rng([self.config.seed, n]).random((SCREEN_POINTS, self.dim))
        candidates = np.vstack([starts, screen])
        mu, sd = gp.predict(candidates, return_std=True)
        order = [0, *(int(i) for i in np.argsort(mu - kappa * sd) if i != 0)][: POLISHED + 1]
        best_u, best_v = starts[0], math.inf
        for s in candidates[order]:
            res = scipy_minimize(lcb, s, jac=True, method="L-BFGS-B", bounds=[(0.0, 1.0)] * self.dim)
            if res.fun < best_v:
                best_u, best_v = np.clip(res.x, 0.0, 1.0), float(res.fun)
        return self._from_unit(best_u)

    def observe(self, x: Sequence[float] | npt.NDArray[np.float64], y: float) -> None:
        """Records objective value ``y`` (to be minimised) at input ``x``."""
        xa = np.asarray(x, dtype=float).reshape(-1)
        if xa.shape != (self.dim,):
            raise InputError(f"x must have {self.dim} entries, got {xa.size}")
        if not (np.all(np.isfinite(xa)) and math.isfinite(y)):
            raise InputError(f"non-finite observation: x = {xa.tolist()}, y = {y}")
        self.xs.append(xa)
        self.ys.append(float(y))

    @property
    def best_x(self) -> npt.NDArray[np.float64]:
        return self.xs[int(np.argmin(self.ys))].copy()

    def recommend(self, admissible: Sequence[bool] | None = None) -> tuple[npt.NDArray[np.float64], float]:
        """The evaluated input with the lowest GP posterior mean, and that mean: on a noisy
        objective (a new wind per evaluation) the best raw observation is biased low. With
        ``admissible`` (one flag per evaluation), only the flagged inputs compete, unless none
        is flagged."""
        if not self.ys:
            raise InputError("recommend: no observations yet")
        mu = self._gp().predict(self._to_unit(np.array(self.xs)))
        if admissible is not None:
            ok = np.asarray(admissible, dtype=bool)
            if ok.shape != mu.shape:
                raise InputError(f"admissible needs {mu.size} flags, got {ok.size}")
            if ok.any():
                mu = np.where(ok, mu, np.inf)
        i = int(np.argmin(mu))
        w = self.config.warp
        return self.xs[i].copy(), float(mu[i] if w is None else w * np.sinh(mu[i]))

    @property
    def best_y(self) -> float:
        return min(self.ys)

    def history(self) -> pl.DataFrame:
        """One row per evaluation: the inputs ``x0..``, ``y`` and the running best."""
        cols: dict[str, Any] = {f"x{i}": [x[i] for x in self.xs] for i in range(self.dim)}
        cols["y"] = self.ys
        cols["best_y"] = np.minimum.accumulate(self.ys).tolist() if self.ys else []
        return pl.DataFrame(
            cols,
            schema={**{f"x{i}": pl.Float64 for i in range(self.dim)}, "y": pl.Float64, "best_y": pl.Float64},
        )

    def save(self, path: str | pathlib.Path) -> None:
        """Writes the configuration and every observation (JSON), for ``load`` to resume."""
        state = {
            "config": dataclasses.asdict(self.config),
            "xs": [x.tolist() for x in self.xs],
            "ys": self.ys,
        }
        write_text_atomic(path, json.dumps(state))

    @classmethod
    def load(cls, path: str | pathlib.Path) -> GPLCB:
        """An optimiser with the saved configuration and observations; it suggests on from there."""
        try:
            text = pathlib.Path(path).read_bytes().decode()
        except UnicodeDecodeError as e:
            raise ConfigError(f"{path}: not a saved GP-LCB state (not UTF-8 text: {e})") from e
        if not text.strip():
            raise ConfigError(
                f"{path}: not a saved GP-LCB state: the file is empty ({len(text)} bytes), a write "
                "cut off by a kill; delete it to start the run afresh"
            )
        try:
            state = json.loads(text)
            cfg = state["config"]
            cfg["bounds"] = tuple(tuple(b) for b in cfg["bounds"])
            if cfg.get("length_scale_bounds") is not None:
                cfg["length_scale_bounds"] = tuple(cfg["length_scale_bounds"])
            opt = cls(BOConfig(**cfg))
            for x, y in zip(state["xs"], state["ys"], strict=True):
                opt.observe(x, y)
        except json.JSONDecodeError as e:
            raise ConfigError(
                f"{path}: not a saved GP-LCB state: invalid JSON at line {e.lineno}, column {e.colno} "
                f"({e.msg}; a write cut off by a kill?)"
            ) from e
        except (KeyError, TypeError, ValueError) as e:
            if isinstance(e, InputError):  # a setting out of range: its class, and the file
                raise type(e)(f"{path}: {e}") from e
            raise ConfigError(f"{path}: not a saved GP-LCB state ({e})") from e
        # Replay the restart draws so that a resumed run suggests what an uninterrupted one would.
        for _ in range(max(0, len(opt.ys) - len(opt._initial))):
            opt._rng.random((opt.config.n_restarts - 1, opt.dim))
        return opt


def minimize(
    objective: Callable[[npt.NDArray[np.float64]], float] | Callable[[npt.NDArray[np.float64], int], float],
    config: BOConfig | None = None,
    *,
    n_evals: int = 40,
    state_path: str | pathlib.Path | None = None,
    indexed: bool = False,
) -> GPLCB:
    """Runs ``n_evals`` evaluations in all (40 by default, as in the seed). With ``state_path``,
    the state is saved after every evaluation and a run resumes from it. With ``indexed``, the
    objective is called as ``objective(x, i)`` with the evaluation's index ``i`` (0-based, also
    after a resume), e.g. to pick the ``i``-th training wind."""
    path = pathlib.Path(state_path) if state_path is not None else None
    opt = GPLCB.load(path) if path is not None and path.exists() else GPLCB(config or BOConfig())
    while len(opt.ys) < n_evals:
        x = opt.suggest()
        y = objective(x, len(opt.ys)) if indexed else objective(x)  # type: ignore[call-arg]
        opt.observe(x, float(y))
        if path is not None:
            opt.save(path)
    return opt
