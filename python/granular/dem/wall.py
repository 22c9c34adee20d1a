"""The stochastic wall-friction model (MODELS 4, thesis ch. 4).

One grain on a flat wall: constant tangential force T', random normal force
P'(t) piecewise linear between nodes spaced k rearrangement times apart,
Amontons friction (optionally a static coefficient above the dynamic one).
Integrated exactly, event by event, in C++ over ensembles of grains.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np

from granular import _cpp
from granular._collective import raise_on_all_ranks
from granular import _validate as _v
from granular._progress import progress_bar
from granular.dem.distributions import DistributionLike, get_distribution
from granular.result import Result

#: Arrays of a run, one value per T'.
RUN_FIELDS = (
    "V_mean",
    "V_mean_err",
    "V_var",
    "V_var_err",
    "stick_fraction",
    "stick_fraction_err",
    "V_mean_first_half",
    "V_mean_second_half",
)


class StochasticWall:
    """The stochastic wall model for one force distribution and friction pair.

    Parameters
    ----------
    distribution: "mueth" (default; a = 3, b = 0.75, beta = 1.5),
        "half_gaussian", "exponential" or a :class:`ForceDistribution`.
    mu_static: static friction coefficient, >= mu_dynamic; None for one
        Amontons coefficient. Only the ratio mu_static/mu_dynamic enters the
        rescaled model (T' is measured against the dynamic coefficient).
    mu_dynamic: dynamic (sliding) friction coefficient, > 0.
    node_spacing: k, the spacing of the force nodes in rearrangement times
        d sqrt(rho_p/p), > 0.
    seed: base seed; T' number i of a run uses stream i, so results do not
        depend on how many MPI ranks share the work.
    """

    def __init__(
        self,
        distribution: DistributionLike = "mueth",
        mu_static: Optional[float] = None,
        node_spacing: float = 1.0,
        seed: int = 0,
        mu_dynamic: float = 1.0,
    ):
        self.distribution = get_distribution(distribution)
        if not (mu_dynamic > 0 and math.isfinite(mu_dynamic)):
            raise ValueError(f"mu_dynamic = {mu_dynamic} is outside its valid range (0, inf)")
        if mu_static is not None and not mu_static >= mu_dynamic:
            raise ValueError(
                f"mu_static = {mu_static} is outside its valid range [mu_dynamic, inf) = [{mu_dynamic}, inf)"
            )
        if not (isinstance(seed, (int, np.integer)) and seed >= 0):
            raise ValueError(f"seed = {seed!r} is outside its valid range: an integer >= 0")
        self.mu_static, self.mu_dynamic = mu_static, float(mu_dynamic)
        self.static_ratio = 1.0 if mu_static is None else float(mu_static) / self.mu_dynamic
        self.node_spacing = float(node_spacing)
        self.seed = int(seed)
        self._cpp = _cpp.dem.StochasticWallModel(self.distribution._cpp, self.static_ratio, self.node_spacing)

    def parameters(self) -> dict:
        return {
            "distribution": self.distribution.as_dict(),
            "mu_static": self.mu_static,
            "mu_dynamic": self.mu_dynamic,
            "static_ratio": self.static_ratio,
            "node_spacing": self.node_spacing,
            "seed": self.seed,
        }

    def integrate_path(self, T_prime: float, nodes: Sequence[float], V0: float = 0.0) -> dict:
        """One grain through given force nodes (node j at t' = j k): the time
        integrals of V', V'^2, the stuck time, the sliding impulse
        int (T' - P') dt and the end state."""
        return self._cpp.integrate_path(float(T_prime), [float(x) for x in nodes], float(V0))

    def run(
        self,
        T_prime,
        duration: float = 2e4,
        grains: int = 64,
        blocks: int = 16,
        burn_in: Optional[float] = None,
        comm=None,
        progress: bool = True,
    ) -> Result:
        """Statistics of the slip velocity for each T' in (0, 1).

        duration: simulated time per grain after burn-in, in rearrangement
            times; burn_in defaults to max(20 k, duration/100).
        grains: independent grains per T'; blocks: blocks per grain from
            which standard errors are estimated (grains x blocks samples).
        comm: mpi4py communicator (default COMM_WORLD); the T' values are
            spread over its ranks and every rank returns the whole result.
        progress: a bar over the T' values (stderr, rank 0, a terminal only;
            granular._progress), advanced as rank 0 finishes each of its own.

        Returns a :class:`granular.Result` with grid "T_prime" and fields
        V_mean, V_mean_err, V_var (the wall granular temperature theta'),
        V_var_err, stick_fraction(_err), V_mean_first_half/second_half,
        converged (halves agree within 3 standard errors), segments (force
        intervals integrated) and events (stick/slip transitions).
        """
        from mpi4py import MPI

        a = _v.arguments(
            _v.LAWS["StochasticWall.run"],
            dict(duration=duration, grains=grains, blocks=blocks, burn_in=burn_in, progress=progress),
        )
        duration, grains, blocks, burn_in = a["duration"], a["grains"], a["blocks"], a["burn_in"]
        comm = comm or MPI.COMM_WORLD
        T = np.atleast_1d(np.asarray(T_prime, dtype=float))
        if T.ndim != 1 or T.size == 0:
            raise ValueError("T_prime must be a number or a non-empty 1-D sequence")
        bad = T[~((T > 0) & (T < 1))]
        if bad.size:
            raise ValueError(f"T_prime = {bad[0]} is outside its valid range (0, 1)")
        if burn_in is None:
            burn_in = max(20.0 * self.node_spacing, duration / 100.0)
        rank, size = comm.Get_rank(), comm.Get_size()
        mine = {}
        bar = progress_bar(T.size, "stochastic wall", unit="T'", enabled=progress, comm=comm)
        failed = None
        try:
            for i in range(rank, T.size, size):
                mine[i] = self._cpp.run(
                    float(T[i]), float(duration), int(grains), int(blocks), float(burn_in), self.seed, i
                )
                # The ranks run one T' each at a time: a round of `size` is done.
                bar.set_postfix(T=f"{T[i]:.4f}", refresh=False)
                bar.update(min(size, T.size - bar.n))
        except Exception as err:  # raised on every rank below, not only on this one
            failed = err
        finally:
            bar.close()
        raise_on_all_ranks(comm, failed)
        gathered = {}
        for part in comm.allgather(
            {i: {k: v for k, v in r.items() if not k.startswith("block_")} for i, r in mine.items()}
        ):
            gathered.update(part)
        rows = [gathered[i] for i in range(T.size)]
        fields = {k: np.array([r[k] for r in rows], dtype=float) for k in RUN_FIELDS}
        fields["converged"] = np.array([r["converged"] for r in rows], dtype=bool)
        fields["segments"] = np.array([r["segments"] for r in rows], dtype=np.int64)
        fields["events"] = np.array([r["events"] for r in rows], dtype=np.int64)
        diagnostics = {
            "all_converged": bool(fields["converged"].all()),
            "segments_total": int(fields["segments"].sum()),
            "max_relative_error_V_mean": float(
                np.max(fields["V_mean_err"] / np.maximum(fields["V_mean"], np.finfo(float).tiny))
            ),
        }
        return Result(
            fields=fields,
            grid={"T_prime": T},
            diagnostics=diagnostics,
            meta={
                "scene": {"job": "stochastic_wall", **self.parameters()},
                "parameters": {
                    "duration": float(duration),
                    "grains": int(grains),
                    "blocks": int(blocks),
                    "burn_in": float(burn_in),
                    "ranks": size,
                },
            },
        )


__all__ = ["StochasticWall"]
