"""The granular-temperature chute with the pressure as an unknown (MODELS 2.5).

The fully developed reduction leaves the pressure p open. With an insulated
wall the integrated balance ``int gd (tau - mu p) dy = 0`` ties p to the
level of theta: the steady states form a one-parameter family, labelled
here by theta in the wall cell, theta_w. The family runs between two
uniform sections, where the viscosity is the same everywhere and alpha =
mu p / (rho g c b) takes its uniform value (2/3 in the slot, 3/4 in the
pipe):

* its cold end, the section jammed on the viscosity cap (theta_w at or
  below theta_cap, where eta(theta_cap) = eta_max; the spurious state a
  flat initial guess finds): there the family starts, an exact state;
* its hot end, the uniform hot (Newtonian) section, theta everywhere far
  above theta_star, the fastest steady flow.

Between them alpha rises to a maximum alpha_max below 1 and falls back,
while the flow rate grows monotonically. So:

* an imposed flow rate picks one state of the family;
* an imposed pressure has no steady state above alpha_max, and two below
  it: the cold root (alpha rising with theta_w) and the hot runaway root
  (alpha falling).

The family is traced by continuation in ln theta_w (each state a bordered
Newton solve with p unknown, from a secant predictor of the two states
before it): a step Newton cannot take is shortened, easy steps are
lengthened. ln theta_w stays bounded along the hot branch (the hot end is
near theta_w ~ 1e6 theta_star at b = 50 d). The family is traced lazily,
only as far as a request needs (always past alpha_max, which is refined),
and kept for the next request on the same chute. The result says which
root it is and what family it came from.
"""

from __future__ import annotations

import json
import math
from collections import OrderedDict
from typing import Callable, Dict, List, Optional

import numpy as np

from granular import _cpp, _native
from granular.errors import SolverError

#: Scaled residual of the theta balance at convergence (units of the flux
#: k theta_star / b), relative to theta_w / theta_star when the section is
#: hotter than theta_star: the fluxes grow as theta_w, and with them the
#: round-off floor of the residual.
TOLERANCE = 1e-10
#: Continuation in x = ln theta_w: first, largest and smallest step.
FIRST_STEP, MAX_STEP, MIN_STEP = 0.05, 2.0, 1e-4
#: Newton iterations of one continuation step (no pseudo-time march: a
#: failed step is shortened instead), and the count under which the next
#: step is lengthened (by STEP_GROWTH).
STEP_ITERATIONS, EASY_ITERATIONS, STEP_GROWTH = 60, 8, 1.5
#: A section whose viscosity varies by less than this relative amount is
#: uniform: an end of the family.
UNIFORM_CONTRAST = 1e-3
#: theta_w of the cold-end seed, a fraction of theta_cap.
SEED_FRACTION = 0.9
#: Bounds of one trace: theta_w / theta_star and the number of states.
MAX_EDGE_TEMPERATURE, MAX_STATES = 1e15, 400
#: Families kept for the next request (least recently used dropped first).
CACHE_SIZE = 8

_CACHE: "OrderedDict[str, InsulatedFamily]" = OrderedDict()


def _solve(
    scene,
    wall_temperature: str,
    constraint: str,
    pressure: float,
    flow_rate: float = 0.0,
    edge_temperature: float = 0.0,
    guess: Optional[np.ndarray] = None,
    theta_level: float = 0.0,
    max_iterations: int = 200,
    max_continuation_steps: int = 400,
) -> Dict:
    """One native solve. theta_level: the largest theta expected [m^2/s^2];
    above theta_star the residual tolerance grows with it (TOLERANCE)."""
    tolerance = TOLERANCE * max(1.0, theta_level / scene.eyring.theta_star)
    return _cpp.fv.solve_temperature_chute(
        _native.temperature_chute_problem(
            scene,
            pressure,
            wall_temperature=wall_temperature,
            tolerance=tolerance,
            max_iterations=max_iterations,
            max_continuation_steps=max_continuation_steps,
            constraint=constraint,
            flow_rate=flow_rate,
            edge_temperature=edge_temperature,
            theta_guess=guess,
        )
    )


def alpha_of(scene, pressure: float) -> float:
    """alpha = mu p / tau_wall, tau_wall = rho g c b (c = 1 slot, 1/2 pipe)."""
    c = 1.0 if scene.geometry == "slot" else 0.5
    return scene.eyring.mu * pressure / (scene.eyring.rho * scene.g * c * scene.half_width)


def uniform_alpha(scene) -> float:
    """alpha of a uniform section (eta the same everywhere): 2/3 in the slot,
    3/4 in the pipe (int w tau (tau - mu p) = 0, w = 1 or r)."""
    return 2.0 / 3.0 if scene.geometry == "slot" else 0.75


def cap_temperature(scene) -> float:
    """theta_cap [m^2/s^2]: below it the Eyring viscosity sits on its cap,
    eta_max = rho d^2 eta_0 exp(theta_star / theta_cap)."""
    e = scene.eyring
    return e.theta_star / math.log(e.regularization.eta_max / (e.rho * e.d**2 * e.eta_0))


def _contrast(state: Dict) -> float:
    eta = state["viscosity"]
    return float(eta.max() / eta.min() - 1.0)


def _interpolate(a: Dict, b: Dict, x: float):
    """theta profile and pressure at x = ln theta_w, linear in (ln theta,
    ln p) through the states a and b (between them or beyond: the secant
    predictor)."""
    t = (x - a["x"]) / (b["x"] - a["x"])
    la, lb = np.log(a["theta_centres"]), np.log(b["theta_centres"])
    theta = np.exp(np.clip(la + t * (lb - la), -50.0, 50.0))
    p = math.exp(math.log(a["pressure"]) + t * (math.log(b["pressure"]) - math.log(a["pressure"])))
    return theta, p


class InsulatedFamily:
    """The steady states of a chute with an insulated wall, traced by
    continuation in x = ln theta_w (see the module's docstring).

    states: the traced states in order of theta_w, each the native solution
    with "x", "edge_temperature" (theta_w), "alpha" and "contrast" (relative
    variation of the viscosity) added; alpha_max is refined once the trace
    has passed it. ends: why the trace stops at either end ("cold_end",
    "hot_end", "newton", "bound", "states"; None while it can go on).
    """

    def __init__(self, scene, seed_edge_temperature: Optional[float] = None):
        e = scene.eyring
        if not e.mu > 0.0:
            raise SolverError(
                "no steady state with an insulated wall at mu = 0: nothing cools the section "
                "(int gd (tau - mu p) dy = 0 needs mu > 0)"
            )
        self.theta_star = e.theta_star
        self.theta_cap = cap_temperature(scene)
        self.alpha_uniform = uniform_alpha(scene)
        self._trace: List[Dict] = []  # continuation states, in the order of x
        self._refined: List[Dict] = []  # states of the refinement of alpha_max
        self.peak: Optional[Dict] = None
        self.peak_found = False  # True once the trace has passed alpha_max and refined it
        self.ends: Dict[str, Optional[str]] = {"cold": None, "hot": None}
        self._step = FIRST_STEP
        if seed_edge_temperature is None:
            tw = SEED_FRACTION * self.theta_cap
            seed = self._seed(scene, tw, np.full(scene.cells, tw))
            self._trace.append(seed)
            self.ends["cold"] = "cold_end"
            # Below theta_cap the (hard) cap holds the same jammed section:
            # the first step goes past it.
            self._step = math.log(self.theta_cap / tw) + FIRST_STEP
        else:
            seed = self._seed(scene, seed_edge_temperature, None)
            self._trace.append(seed)
            self._continue(scene, -1, lambda: False)

    # -- states ------------------------------------------------------------

    def _state(self, s: Dict, x: float, scene) -> Dict:
        s["x"], s["edge_temperature"] = x, math.exp(x)
        s["alpha"] = alpha_of(scene, s["pressure"])
        s["contrast"] = _contrast(s)
        return s

    def _seed(self, scene, theta_w: float, guess: Optional[np.ndarray]) -> Dict:
        tau_w = scene.eyring.rho * scene.g * (1.0 if scene.geometry == "slot" else 0.5) * scene.half_width
        try:
            s = _solve(
                scene,
                "insulated",
                "edge_temperature",
                self.alpha_uniform * tau_w / scene.eyring.mu,
                edge_temperature=theta_w,
                guess=guess,
                theta_level=theta_w,
            )
        except SolverError as err:
            raise SolverError(
                f"the insulated-wall family could not be seeded at theta_w = {theta_w:.6g} m^2/s^2: {err}"
            ) from err
        return self._state(s, math.log(theta_w), scene)

    def solve_at(self, scene, x: float, theta: np.ndarray, p: float) -> Optional[Dict]:
        """The state at x = ln theta_w by Newton from (theta, p); None if
        Newton fails."""
        try:
            s = _solve(
                scene,
                "insulated",
                "edge_temperature",
                p,
                edge_temperature=math.exp(x),
                guess=theta,
                theta_level=math.exp(x),
                max_iterations=STEP_ITERATIONS,
                max_continuation_steps=0,
            )
        except SolverError:
            return None
        return self._state(s, x, scene)

    @property
    def states(self) -> List[Dict]:
        return sorted(self._trace + self._refined, key=lambda s: s["x"])

    @property
    def alpha_max(self) -> float:
        return self.peak["alpha"] if self.peak is not None else max(s["alpha"] for s in self._trace)

    def past_peak(self) -> bool:
        return self.peak is not None

    # -- tracing -----------------------------------------------------------

    def extend(self, scene, until: Callable[[], bool]) -> None:
        """Continue the trace towards hot states until until() holds, the
        trace has passed alpha_max and refined it, or the family ends."""
        self._continue(scene, +1, lambda: self.past_peak() and until())

    def _end(self, direction: int, state: Dict) -> Optional[str]:
        """The end of the family a state is at, if any."""
        if state["contrast"] >= UNIFORM_CONTRAST:
            return None
        theta = state["theta_centres"]
        if direction > 0 and theta.min() > self.theta_star:
            return "hot_end"
        if direction < 0 and theta.max() < self.theta_star:
            return "cold_end"
        return None

    def _continue(self, scene, direction: int, until: Callable[[], bool]) -> None:
        side = "hot" if direction > 0 else "cold"
        step = self._step if direction > 0 else FIRST_STEP
        while self.ends[side] is None and not until():
            last = self._trace[-1] if direction > 0 else self._trace[0]
            if len(self._trace) >= MAX_STATES:
                self.ends[side] = "states"
                break
            if direction > 0 and last["edge_temperature"] > MAX_EDGE_TEMPERATURE * self.theta_star:
                self.ends[side] = "bound"
                break
            x = last["x"] + direction * step
            if len(self._trace) >= 2:
                before = self._trace[-2] if direction > 0 else self._trace[1]
                theta, p = _interpolate(before, last, x)
            else:
                theta, p = last["theta_centres"], last["pressure"]
            s = self.solve_at(scene, x, theta, p)
            if s is None:
                step *= 0.5
                if step < MIN_STEP:
                    self.ends[side] = "newton"
                continue
            if direction > 0:
                self._trace.append(s)
            else:
                self._trace.insert(0, s)
            if s["newton_iterations"] < EASY_ITERATIONS:
                step = min(STEP_GROWTH * step, MAX_STEP)
            self.ends[side] = self._end(direction, s)
            if direction > 0 and self.peak is None:
                self._find_peak(scene)
        if direction > 0:
            self._step = step
        if direction > 0 and self.ends["hot"] is not None and self.peak is None:
            self._find_peak(scene, at_end=True)

    def _find_peak(self, scene, at_end: bool = False) -> None:
        """Once alpha has fallen after its maximum, refine the maximum by
        safeguarded parabolic interpolation in x (each state from the
        interpolation of the nearest two)."""
        trace = self.states
        alphas = [s["alpha"] for s in trace]
        k = int(np.argmax(alphas))
        if k == len(trace) - 1 and not at_end:
            return
        if alphas[-1] >= alphas[k] - 1e-9 * abs(alphas[k]) and not at_end:
            return
        if k == 0 or k == len(trace) - 1:  # the traced part has its maximum at an end
            self.peak = trace[k]
            return  # peak_found stays False: alpha_max is only the largest alpha traced
        pts = [trace[k - 1], trace[k], trace[k + 1]]
        golden = 0.381966
        for _ in range(40):
            a, b, c = pts
            # Stop where the three states agree to the solver's accuracy of alpha.
            if c["x"] - a["x"] < 1e-6 or max(b["alpha"] - a["alpha"], b["alpha"] - c["alpha"]) < 1e-11 * b["alpha"]:
                break
            # vertex of the parabola through the three points
            ba, bc = b["x"] - a["x"], b["x"] - c["x"]
            fa, fc = b["alpha"] - a["alpha"], b["alpha"] - c["alpha"]
            den = ba * fc - bc * fa
            x = b["x"] - 0.5 * (ba * ba * fc - bc * bc * fa) / den if den != 0.0 else math.nan
            lo, hi = a["x"] + 0.05 * (c["x"] - a["x"]), c["x"] - 0.05 * (c["x"] - a["x"])
            if not (lo < x < hi) or abs(x - b["x"]) < 1e-3 * (c["x"] - a["x"]):
                # golden-section step into the larger side
                x = b["x"] + golden * ((c["x"] - b["x"]) if c["x"] - b["x"] > b["x"] - a["x"] else (a["x"] - b["x"]))
            near = (a, b) if x < b["x"] else (b, c)
            s = None
            for _ in range(8):
                theta, p = _interpolate(near[0], near[1], x)
                s = self.solve_at(scene, x, theta, p)
                if s is not None:
                    break
                x = 0.5 * (x + b["x"])  # closer to the best state
            if s is None:
                break
            self._refined.append(s)
            gain = s["alpha"] - b["alpha"]
            if s["alpha"] > b["alpha"]:
                pts = [a, s, b] if x < b["x"] else [b, s, c]
            else:
                pts = [s, b, c] if x < b["x"] else [a, b, s]
            if abs(gain) < 1e-12 * abs(b["alpha"]):
                break
        self.peak = max(pts, key=lambda s: s["alpha"])
        self.peak_found = True

    # -- reports -------------------------------------------------------------

    def describe(self) -> str:
        """What has been traced, for error messages."""
        st = self.states
        first, last = st[0], st[-1]
        text = (
            f"traced over theta_w from {first['edge_temperature']:.4g} to {last['edge_temperature']:.4g} "
            f"m^2/s^2 ({len(st)} states): alpha from {first['alpha']:.6g}"
        )
        if self.peak is not None:
            text += (
                f" up to alpha_max = {self.peak['alpha']:.6g} (at theta_w = "
                f"{self.peak['edge_temperature']:.4g} m^2/s^2) and down to {last['alpha']:.6g}"
            )
        else:
            text += f" up to {last['alpha']:.6g}"
        return text

    def end_reason(self, side: str) -> str:
        """Where and why the trace stops at the cold or hot side."""
        st = self.states
        s = st[-1] if side == "hot" else st[0]
        where = f"alpha = {s['alpha']:.6g} at theta_w = {s['edge_temperature']:.4g} m^2/s^2"
        return {
            "cold_end": f"{where}: the uniform section jammed on the viscosity cap",
            "hot_end": f"{where}: the family's hot end, the uniform hot (Newtonian) section and its fastest flow",
            "newton": f"{where}, where Newton could not continue (steps in ln theta_w down to {MIN_STEP:g})",
            "bound": f"{where}, the trace's bound theta_w = {MAX_EDGE_TEMPERATURE:g} theta_star",
            "states": f"{where}, the trace's limit of {MAX_STATES} states",
            None: f"{where}, as far as it was traced",
        }[self.ends[side]]

    def diagnostics(self) -> Dict:
        """What every insulated result reports of its family."""
        pk = self.peak if self.peak is not None else max(self._trace, key=lambda s: s["alpha"])
        return {
            "alpha_max": float(pk["alpha"]),
            "alpha_max_edge_temperature": float(pk["edge_temperature"]),
            "alpha_max_flow_rate": float(pk["flow_rate"]),
            "alpha_max_pressure": float(pk["pressure"]),
            "family_cold_end_alpha": float(self.states[0]["alpha"]),
        }


def _key(scene) -> str:
    return json.dumps(
        [
            scene.geometry,
            float(scene.half_width),
            scene.eyring.as_dict(),
            float(scene.g),
            float(scene.wall.slip_length),
            int(scene.cells),
            float(scene.grading),
        ],
        sort_keys=True,
    )


def family(scene) -> InsulatedFamily:
    """The (cached) insulated family of a chute, traced as far as earlier
    requests needed."""
    key = _key(scene)
    fam = _CACHE.get(key)
    if fam is None:
        fam = InsulatedFamily(scene)
        _CACHE[key] = fam
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    _CACHE.move_to_end(key)
    return fam


def insulated_family(scene, seed_edge_temperature: Optional[float] = None) -> List[Dict]:
    """The whole insulated family, from its cold end to its hot end (or as
    far as Newton goes), in order of theta_w: the native solutions with "x"
    (ln theta_w), "edge_temperature", "alpha" and "contrast" (relative
    variation of the viscosity across the section). By default traced from the
    cold end; seed_edge_temperature [m^2/s^2]: from the state at that
    theta_w instead (Newton, then pseudo-time continuation, from a uniform
    guess), continued both ways."""
    if seed_edge_temperature is None:
        fam = family(scene)
    else:
        if not (math.isfinite(seed_edge_temperature) and seed_edge_temperature > 0.0):
            raise ValueError(
                f"seed_edge_temperature = {seed_edge_temperature!r} is outside its valid range (0, inf) m^2/s^2"
            )
        fam = InsulatedFamily(scene, seed_edge_temperature)
    fam.extend(scene, lambda: False)
    return [dict(s) for s in fam.states]


def _refine(fam: InsulatedFamily, scene, a: Dict, b: Dict, target: float, key: str, log: bool = False) -> Dict:
    """The state between the family's states a and b where `key` equals
    `target` (in logarithms if log), by regula falsi (Illinois) on x = ln
    theta_w; each solve from the interpolation of the bracket's ends (halved
    towards the nearer end where Newton fails)."""
    f = (lambda s: math.log(s[key] / target)) if log else (lambda s: s[key] - target)
    fa, fb = f(a), f(b)
    best = a if abs(fa) < abs(fb) else b
    side = 0
    for _ in range(80):
        x = (a["x"] * fb - b["x"] * fa) / (fb - fa)
        near = a if abs(x - a["x"]) < abs(x - b["x"]) else b
        s = None
        for _ in range(12):
            theta, p = _interpolate(a, b, x)
            s = fam.solve_at(scene, x, theta, p)
            if s is not None:
                break
            x = 0.5 * (x + near["x"])
        if s is None:
            raise SolverError(
                f"{key} = {target:.6g} could not be reached between theta_w = {a['edge_temperature']:.6g} "
                f"and {b['edge_temperature']:.6g} m^2/s^2 of the insulated-wall family (Newton failed)"
            )
        fs = f(s)
        best = s
        if abs(fs) <= (1e-10 if log else 1e-10 * abs(target)):
            return s
        if (fs > 0) == (fb > 0):
            b, fb = s, fs
            if side == 1:
                fa *= 0.5
            side = 1
        else:
            a, fa = s, fs
            if side == -1:
                fb *= 0.5
            side = -1
        if abs(b["x"] - a["x"]) < 1e-13:
            return s
    return best


def solve_insulated(
    scene, flow_rate: Optional[float] = None, pressure: Optional[float] = None, root: str = "cold"
) -> Dict:
    """Steady state with an insulated wall at an imposed flow rate or
    pressure; returns the native solution with "root" ("cold"/"hot"),
    "alpha", "edge_temperature", "alpha_max", "family_points" and "family"
    (the family's diagnostics: alpha_max and where it is) added. Raises
    SolverError where no steady state exists (alpha at or below the cold end
    or above alpha_max, a flow rate beyond the family), naming what was
    traced."""
    if root not in ("cold", "hot"):
        raise ValueError(f"root = {root!r} is not one of 'cold', 'hot'")
    fam = family(scene)
    if flow_rate is not None:
        fam.extend(scene, lambda: fam._trace[-1]["flow_rate"] >= flow_rate)
        states = fam.states
        q = np.array([s["flow_rate"] for s in states])
        if not np.all(np.diff(q) > 0):
            raise SolverError(
                "the flow rate does not grow monotonically along the insulated family: "
                "the imposed flow rate may have several steady states"
            )
        if not (q[0] < flow_rate <= q[-1]):
            why = (
                f"the family starts at {fam.end_reason('cold')}, whose creep is its slowest flow"
                if flow_rate <= q[0]
                else f"the family was traced up to {fam.end_reason('hot')}"
            )
            raise SolverError(
                f"flow_rate = {flow_rate:.6g} is outside the insulated-wall family traced "
                f"({q[0]:.6g} to {q[-1]:.6g}): no steady state found; {why} ({fam.describe()})"
            )
        k = int(np.searchsorted(q, flow_rate)) - 1
        a, b = states[k], states[k + 1]
        t = math.log(flow_rate / a["flow_rate"]) / math.log(b["flow_rate"] / a["flow_rate"])
        theta, p = _interpolate(a, b, a["x"] + t * (b["x"] - a["x"]))
        try:
            s = _solve(
                scene,
                "insulated",
                "flow_rate",
                p,
                flow_rate=flow_rate,
                guess=theta,
                theta_level=max(a["edge_temperature"], b["edge_temperature"]),
            )
            s["edge_temperature"] = float(s["theta_centres"][-1])
        except SolverError:
            s = _refine(fam, scene, a, b, flow_rate, "flow_rate", log=True)
        s["alpha"] = alpha_of(scene, s["pressure"])
        s["root"] = "cold" if b["x"] <= fam.peak["x"] else "hot"
    else:
        fam.extend(scene, lambda: True)
        target = alpha_of(scene, pressure)
        alpha_max = fam.alpha_max
        if target >= alpha_max and not fam.peak_found:
            raise SolverError(
                f"no steady state found with an insulated wall at pressure = {pressure:.6g} Pa: "
                f"alpha = mu p / tau_wall = {target:.6g} is above the largest alpha traced, "
                f"{alpha_max:.6g}, and the trace ended before alpha passed its maximum, at "
                f"{fam.end_reason('hot')}; {fam.describe()}"
            )
        if target >= alpha_max:
            raise SolverError(
                f"no steady state with an insulated wall at pressure = {pressure:.6g} Pa: "
                f"alpha = mu p / tau_wall = {target:.6g} is above the family's maximum "
                f"alpha_max = {alpha_max:.6g} (the section heats without bound); {fam.describe()}"
            )
        if root == "cold":
            states = fam.states
            cold_end = states[0]["alpha"]
            if target <= cold_end:
                raise SolverError(
                    f"no flowing steady state with an insulated wall at pressure = {pressure:.6g} Pa: "
                    f"alpha = {target:.6g} is at or below the cold end of the family "
                    f"({fam.end_reason('cold')}); {fam.describe()}"
                )
        else:
            fam.extend(scene, lambda: fam._trace[-1]["alpha"] <= target)
            states = fam.states
        peak = next(j for j, s in enumerate(states) if s is fam.peak)
        branch = range(0, peak) if root == "cold" else range(peak, len(states) - 1)
        k = next((j for j in branch if (states[j]["alpha"] - target) * (states[j + 1]["alpha"] - target) <= 0), None)
        if k is None:
            raise SolverError(
                f"no {root} root with an insulated wall at alpha = {target:.6g}: the {root} branch was "
                f"traced from alpha_max = {alpha_max:.6g} down to {fam.end_reason(root)}; {fam.describe()}"
            )
        s = _refine(fam, scene, states[k], states[k + 1], target, "alpha")
        s["root"] = root
    s["family"] = fam.diagnostics()
    s["alpha_max"] = s["family"]["alpha_max"]
    s["family_points"] = len(fam.states)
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


__all__ = [
    "InsulatedFamily",
    "alpha_of",
    "cap_temperature",
    "family",
    "insulated_family",
    "solve_fixed_flow_rate",
    "solve_insulated",
    "uniform_alpha",
]
