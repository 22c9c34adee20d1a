"""The granular-temperature chute with the pressure as an unknown (MODELS 2.5).

The fully developed reduction leaves the pressure p open. With an insulated
wall the integrated balance ``int gd (tau - mu p) dy = 0`` ties p to the
level of theta: the steady states form a one-parameter family, labelled
here by theta in the wall cell, theta_w. Along it ``alpha = mu p / (rho g c
b)`` rises from 2/3 (a uniform, cold section: the spurious state a flat
initial guess finds) to a maximum below 1 and falls again, while the flow
rate grows. So:

* an imposed flow rate picks one state of the family (the flow rate grows
  with theta_w);
* an imposed pressure has no steady state above the maximum of alpha, and
  two below it: the cold root (alpha rising with theta_w) and the hot
  runaway root (alpha falling).

The family is traced by continuation in theta_w (each state a bordered
Newton solve with p unknown); the result says which root it is.
"""

from __future__ import annotations

import math
from typing import Dict, List, Optional

import numpy as np

from granular import _cpp
from granular.errors import SolverError

# theta_w / theta_star of the continuation ladder: from the cold end of the
# family (alpha ~ 2/3) to far past its maximum of alpha.
LADDER = tuple(np.geomspace(0.05, 20.0, 28))


def _solve(
    scene,
    wall_temperature: str,
    constraint: str,
    pressure: float,
    flow_rate: float = 0.0,
    edge_temperature: float = 0.0,
    guess: Optional[np.ndarray] = None,
) -> Dict:
    return _cpp.fv.solve_temperature_chute(
        scene.geometry,
        scene.half_width,
        scene.eyring._cpp,
        scene.g,
        pressure,
        wall_temperature,
        scene.wall_temperature if wall_temperature == "fixed" else 0.0,
        scene.wall.slip_length,
        scene.cells,
        scene.grading,
        0.0,
        1e-10,
        200,
        constraint,
        flow_rate,
        edge_temperature,
        np.zeros(0) if guess is None else guess,
    )


def alpha_of(scene, pressure: float) -> float:
    """alpha = mu p / tau_wall, tau_wall = rho g c b (c = 1 slot, 1/2 pipe)."""
    c = 1.0 if scene.geometry == "slot" else 0.5
    return scene.eyring.mu * pressure / (scene.eyring.rho * scene.g * c * scene.half_width)


def insulated_family(scene, ladder=LADDER) -> List[Dict]:
    """States of the insulated family along theta_w / theta_star = ladder
    (continuation: each solve starts from the previous state). Stops at the
    first state Newton cannot reach."""
    ts = scene.eyring.theta_star
    states, guess, p = [], None, 0.0
    for x in ladder:
        try:
            s = _solve(scene, "insulated", "edge_temperature", p, edge_temperature=x * ts, guess=guess)
        except SolverError:
            break
        guess, p = s["theta_centres"], s["pressure"]
        s["edge_temperature"] = x * ts
        s["alpha"] = alpha_of(scene, p)
        states.append(s)
    if len(states) < 3:
        raise SolverError("the insulated-wall family could not be traced (fewer than 3 states converged)")
    return states


def _refine(scene, states, k: int, target: float, key: str):
    """The state between states[k] and states[k+1] where `key` equals
    `target`, by regula falsi (Illinois) on theta_w; each step a bordered
    solve from the nearer state."""
    a, b = states[k], states[k + 1]
    xa, xb = math.log(a["edge_temperature"]), math.log(b["edge_temperature"])
    fa, fb = a[key] - target, b[key] - target
    best = a if abs(fa) < abs(fb) else b
    side = 0
    for _ in range(60):
        x = (xa * fb - xb * fa) / (fb - fa)
        s = _solve(
            scene,
            "insulated",
            "edge_temperature",
            best["pressure"],
            edge_temperature=math.exp(x),
            guess=best["theta_centres"],
        )
        s["edge_temperature"], s["alpha"] = math.exp(x), alpha_of(scene, s["pressure"])
        f = s[key] - target
        best = s
        if abs(f) <= 1e-10 * abs(target):
            return s
        if (f > 0) == (fb > 0):
            xb, fb = x, f
            if side == 1:
                fa *= 0.5
            side = 1
        else:
            xa, fa = x, f
            if side == -1:
                fb *= 0.5
            side = -1
        if abs(xb - xa) < 1e-13:
            return s
    return best


def solve_insulated(
    scene, flow_rate: Optional[float] = None, pressure: Optional[float] = None, root: str = "cold"
) -> Dict:
    """Steady state with an insulated wall at an imposed flow rate or
    pressure; returns the native solution with "root" ("cold"/"hot"),
    "alpha", "alpha_max" and "family_points" added. Raises SolverError where
    no steady state exists (alpha outside (2/3, alpha_max) or a flow rate
    beyond the traced family)."""
    if root not in ("cold", "hot"):
        raise ValueError(f"root = {root!r} is not one of 'cold', 'hot'")
    states = insulated_family(scene)
    alphas = np.array([s["alpha"] for s in states])
    peak = int(np.argmax(alphas))
    alpha_max = float(alphas[peak])
    if flow_rate is not None:
        q = np.array([s["flow_rate"] for s in states])
        if not np.all(np.diff(q) > 0):
            raise SolverError(
                "the flow rate does not grow monotonically along the insulated family: "
                "the imposed flow rate may have several steady states"
            )
        if not (q[0] < flow_rate <= q[-1]):
            raise SolverError(
                f"flow_rate = {flow_rate:.6g} is outside the insulated-wall family traced "
                f"({q[0]:.4g} to {q[-1]:.4g}): no steady state found"
            )
        k = int(np.searchsorted(q, flow_rate)) - 1
        guess = states[k]
        s = _solve(
            scene, "insulated", "flow_rate", guess["pressure"], flow_rate=flow_rate, guess=guess["theta_centres"]
        )
        s["alpha"] = alpha_of(scene, s["pressure"])
        s["root"] = "cold" if k < peak else "hot"
    else:
        target = alpha_of(scene, pressure)
        if target >= alpha_max:
            raise SolverError(
                f"no steady state with an insulated wall at pressure = {pressure:.6g} Pa: "
                f"alpha = mu p / tau_wall = {target:.6g} is above the family's maximum "
                f"{alpha_max:.6g} (the section heats without bound)"
            )
        if target <= alphas[0]:
            raise SolverError(
                f"no flowing steady state with an insulated wall at pressure = {pressure:.6g} "
                f"Pa: alpha = {target:.6g} is at or below the cold end of the family "
                f"({alphas[0]:.6g}, a uniform section that jams)"
            )
        branch = range(0, peak) if root == "cold" else range(peak, len(states) - 1)
        k = next((j for j in branch if (alphas[j] - target) * (alphas[j + 1] - target) <= 0), None)
        if k is None:
            raise SolverError(
                f"no {root} root with an insulated wall at alpha = {target:.6g} within the "
                f"traced family (alpha from {alphas.min():.4g} to {alpha_max:.4g})"
            )
        s = _refine(scene, states, k, target, "alpha")
        s["root"] = root
    s["alpha_max"] = alpha_max
    s["family_points"] = len(states)
    return s


def solve_fixed_flow_rate(scene, flow_rate: float, alphas=None) -> Dict:
    """Steady state with a fixed wall temperature at an imposed flow rate,
    on the cold branch: continuation down the pressure ladder alpha = 3 ...
    0.5 (each state from the previous; the flow rate grows as the pressure,
    and with it frictional cooling, falls) brackets the flow rate, then the
    bordered Newton solve (p unknown) starts from the nearer state. Where
    the ladder fails first (the cold branch ends) the flow rate is out of
    the cold branch's reach: SolverError."""
    tau_w = scene.eyring.rho * scene.g * (1.0 if scene.geometry == "slot" else 0.5) * scene.half_width
    alphas = np.geomspace(3.0, 0.5, 40) if alphas is None else np.asarray(alphas)
    states, guess = [], None
    for a in alphas:
        try:
            st = _solve(scene, "fixed", "pressure", a * tau_w / scene.eyring.mu, guess=guess)
        except SolverError:
            break
        if st["theta_centres"].max() > 10.0 * scene.wall_temperature:
            break  # jumped to the hot runaway root: the cold branch has ended
        guess = st["theta_centres"]
        states.append(st)
        if st["flow_rate"] > flow_rate:
            break
    q = np.array([st["flow_rate"] for st in states])
    if len(states) < 2 or not (q.min() <= flow_rate <= q.max()):
        reach = f" ({q.min():.4g} to {q.max():.4g})" if len(q) else ""
        raise SolverError(
            f"flow_rate = {flow_rate:.6g} is beyond the cold branch with a fixed wall "
            f"temperature{reach}: no physical steady state (above it only the hot runaway "
            "root exists)"
        )
    near = states[int(np.argmin(np.abs(np.log(q / flow_rate))))]
    out = _solve(scene, "fixed", "flow_rate", near["pressure"], flow_rate=flow_rate, guess=near["theta_centres"])
    out["alpha"] = alpha_of(scene, out["pressure"])
    return out


__all__ = ["insulated_family", "solve_insulated", "solve_fixed_flow_rate", "alpha_of"]
