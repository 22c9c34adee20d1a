"""Where a yield-stress layer starts, stops and accelerates (MODELS 2.6, 7).

For an :class:`~granular.InclinedChute` with ``model="yield_stress"``:

* start angle: the smallest angle at which a layer released from rest
  (T = 1e-6 g d) flows (transient outcome "steady", "accelerating" or
  "runaway", or still moving faster than the jammed creep when t_end is
  reached);
* stop angle: the smallest angle at which a flowing layer (the state found
  just above the start angle) keeps flowing;
* acceleration angle: the smallest angle at which the layer from rest runs
  away, without a steady state: it accelerates without bound
  ("accelerating"), or its temperature grows without bound while the
  velocity levels off ("runaway", for an f(T) that tends to a constant);
* the steady flowing branch by natural continuation in the angle, down and
  up from the start angle, with where it ends.

All located by bisection to ``tolerance`` degrees and compared with the
model's own thresholds theta_stop = atan(mu_y (z0 + H)/H) and
theta_start = atan(mu (z0 + H)/H). A hysteresis window is reported when the
stop angle lies below the start angle by more than the tolerance.
"""

from __future__ import annotations

import math
from typing import Callable, Dict, List, Optional

import numpy as np

from granular._progress import extend, progress_bar
from granular import _validate as _v
from granular.errors import SolverError
from granular.scenes.yield_stress_incline import RUNAWAY

FLOWING = ("steady",) + RUNAWAY


def _flows(r) -> bool:
    """Whether a transient's layer flows: a flowing outcome, or undecided at
    t_end while still moving faster than the jammed creep."""
    outcome = r.diagnostics["outcome"]
    return outcome in FLOWING or (outcome == "undecided" and r.diagnostics["state"] == "flowing")


def _what_happened(r) -> str:
    """A transient's outcome in words, for messages."""
    d = r.diagnostics
    outcome = d["outcome"]
    if outcome == "undecided":
        moving = "moving" if d["state"] == "flowing" else "no faster than the jammed creep"
        return (
            f"was still evolving when t_end = {d['final_time']:.4g} s was reached ({moving}, surface "
            f"velocity {d['surface_velocity']:.4g} m/s; a longer t_end may decide it)"
        )
    if outcome == "stopped":
        return "does not flow (it stays jammed)"
    if outcome == "runaway":
        return "runs away (T grows without bound while the velocity levels off)"
    if outcome == "accelerating":
        return "runs away (it accelerates without bound)"
    return f"flows ({outcome})"


def _halvings(width: float, tolerance: float) -> int:
    """How many bisection steps take an interval of ``width`` to ``tolerance``."""
    n = 0
    while width > tolerance:
        width *= 0.5
        n += 1
    return n


def _bisect(flows: Callable[[float], bool], lo: float, hi: float, tolerance: float) -> float:
    """The boundary angle between `lo` (flows(lo) False) and `hi` (True)."""
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        if flows(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def flow_thresholds(
    chute,
    tolerance: float = 0.02,
    t_end: Optional[float] = None,
    span: float = 2.0,
    continuation_step: float = 0.05,
    progress: bool = True,
) -> Dict:
    """Start, stop and acceleration angles of `chute` (degrees) from
    transients, and its steady flowing branch (see the module docstring).

    tolerance: bisection width [deg]. t_end: longest transient [s] (default
    2e5 sqrt(d/g); transients end as soon as their outcome is decided).
    span: how far [deg] below theta_stop and above theta_start to bracket.
    progress: a bar over the runs (transients, then the branch's steady
    solves) on stderr, rank 0, a terminal only (granular._progress); each
    search's count is known when it starts, the branch's is an upper bound.
    Returns a dict: theta_stop, theta_start (theory), start_angle,
    stop_angle, acceleration_angle (None if none below theta_start + span),
    hysteresis (bool), hysteresis_width, branch_angles, branch_surface_velocity,
    branch_low_end, branch_high_end, runs (number of transients),
    outcome_at_top (the outcome from rest at the top of the bracket,
    theta_start + span: "accelerating" or "runaway" where no steady flow
    is left there), and the energy boundary conditions.
    """
    angle = _v.Real(0.0, 90.0, unit="deg")
    tolerance, span, continuation_step = (
        angle.check(name, v)
        for name, v in (("tolerance", tolerance), ("span", span), ("continuation_step", continuation_step))
    )
    theta_stop, theta_start = chute.thresholds()
    d, g = chute.material.d, chute.g
    t_end = (
        _v.SOLVE["InclinedChute.transient"]["t_end"].check("t_end", t_end)
        if t_end is not None
        else 2e5 * math.sqrt(d / g)
    )
    lo, hi = max(theta_stop - span, 0.5 * theta_stop), min(theta_start + span, 89.0)
    runs = {"count": 0}
    states: Dict[float, object] = {}
    bar = progress_bar(2 + _halvings(hi - lo, tolerance), "flow thresholds", unit="run", enabled=progress)
    try:
        return _thresholds(
            chute, tolerance, t_end, lo, hi, continuation_step, theta_stop, theta_start, runs, states, bar
        )
    finally:
        bar.close()


def _thresholds(chute, tolerance, t_end, lo, hi, continuation_step, theta_stop, theta_start, runs, states, bar) -> Dict:
    """The searches of flow_thresholds, counted on ``bar``."""

    def transient(angle: float, initial):
        runs["count"] += 1
        r = chute.with_angle(angle).transient(t_end, initial=initial)
        bar.set_postfix(angle=f"{angle:.4f} deg", outcome=r.diagnostics["outcome"], refresh=False)
        bar.update()
        return r

    def from_rest(angle: float):
        r = transient(angle, "rest")
        states[angle] = r
        return r

    bottom = from_rest(lo)
    if _flows(bottom):
        raise SolverError(
            f"the layer released from rest at {lo:.4g} deg (below theta_stop - span) {_what_happened(bottom)}"
        )
    top = from_rest(hi)
    if not _flows(top):
        raise SolverError(f"the layer released from rest at {hi:.4g} deg (theta_start + span) {_what_happened(top)}")
    start = _bisect(lambda a: _flows(from_rest(a)), lo, hi, tolerance)

    # A flowing state just above the start angle: its final temperature
    # field seeds the runs at lower angles.
    flowing_angle = min(a for a, r in states.items() if _flows(r))
    flowing = states[flowing_angle]
    extend(bar, _halvings(flowing_angle - lo, tolerance))
    stop = _bisect(lambda a: _flows(transient(a, flowing)), lo, flowing_angle, tolerance)

    acceleration = None
    if top.diagnostics["outcome"] in RUNAWAY:
        extend(bar, _halvings(hi - flowing_angle, tolerance))
        acceleration = _bisect(lambda a: from_rest(a).diagnostics["outcome"] in RUNAWAY, flowing_angle, hi, tolerance)

    # The branch: at most the steps to either end of the bracket plus the
    # halvings of the step in each direction; the bar ends where it does.
    halvings = _halvings(continuation_step, tolerance) + 1
    extend(bar, math.ceil((hi - lo) / continuation_step) + 2 * halvings)
    angles, velocities, low_end, high_end = _continuation(
        chute, flowing, flowing_angle, lo, hi, continuation_step, tolerance, bar
    )
    bar.total = bar.n
    bar.refresh()
    window = start - stop
    return {
        "theta_stop": theta_stop,
        "theta_start": theta_start,
        "start_angle": start,
        "stop_angle": stop,
        "acceleration_angle": acceleration,
        "hysteresis": bool(window > 2 * tolerance),
        "hysteresis_width": window,
        "branch_angles": np.asarray(angles),
        "branch_surface_velocity": np.asarray(velocities),
        "branch_low_end": low_end,
        "branch_high_end": high_end,
        "runs": runs["count"],
        "outcome_at_top": top.diagnostics["outcome"],
        "tolerance": tolerance,
        "depth": chute.depth,
        "z0": chute.z0,
        "base_energy": chute.yield_stress_incline.base_energy,
        "surface_energy": chute.yield_stress_incline.surface_energy,
    }


def _continuation(chute, seed, seed_angle: float, lo: float, hi: float, step: float, tolerance: float, bar=None):
    """Natural continuation of the steady flowing branch from `seed` down to
    where it ends (jams or Newton fails) and up to where it fails (no
    steady state); the step halves at each failure down to `tolerance`.
    ``bar`` (granular._progress) advances by one per solve."""
    points: List[tuple] = []
    ends = {}
    for direction in (-1.0, 1.0):
        angle, state, h = seed_angle, seed, step
        while h >= tolerance:
            trial = angle + direction * h
            if not (lo <= trial <= hi):
                break
            try:
                r = chute.with_angle(trial).solve(initial=state)
                ok = r.diagnostics["state"] == "flowing"
            except SolverError:
                ok = False
            if bar is not None:
                if bar.total is not None and bar.n >= bar.total:
                    extend(bar, 1)
                bar.update()
            if ok:
                angle, state = trial, r
                points.append((trial, r.diagnostics["surface_velocity"]))
            else:
                h *= 0.5
        ends[direction] = angle
    points.sort()
    return [p[0] for p in points], [p[1] for p in points], ends[-1.0], ends[1.0]


__all__ = ["flow_thresholds"]
