"""The model advisor: which model level a scene needs, and why
(ARCHITECTURE "Models"; MODELS 2.3-2.6, 5).

:func:`advise` returns the cheapest level of a scene whose assumptions hold
for the requested outputs, with the quantitative criteria it used.
:func:`solve_auto` (what ``model="auto"`` of VerticalChute and
ShearCellProfile runs) solves that level, checks the level's assumptions on
its own result and escalates to the next level that exists when they fail,
recording every step in the Result.

The advisor imports no scene. A scene declares its levels and checks its
own results (:class:`LeveledScene`: ``levels``, ``at_level``, ``checks``),
building each criterion with the functions here; the advisor keeps the
assumptions, the criteria and their thresholds, and chooses.

Every level of a 1D scene assumes the flow is fully developed and free of
gas drag; mu(I) also assumes a uniform solid fraction, a local rheology and
a single flowing state. Each richer level relaxes some of these and may add
assumptions of its own (``RELAXES``, ``ADDS``)::

    level                 relaxes                       adds
    mu_i                  -                             -
    phi_closure           incompressible                linear_dilatancy
    granular_temperature  local                         physical_root
    yield_stress          local, no_hysteresis          -

Criteria and thresholds (module constants, justified where defined):

    solid_fraction_variation  dphi/phi over the I range     < 10 %     incompressible
    shear_band_width_d        band width / d (chute)        >= 5       local
    plug_width_d              plug width / d (chute)        >= 5       local
    sheared_thickness_d       sheared layer / d             >= 5       local
    dilatancy_range           I_max / I at phi_min          < 1        linear_dilatancy
    temperature_root          root of the theta balance     "cold"     physical_root
    hysteresis_band           angle in [theta_stop, start]  outside    no_hysteresis
    development_length        L / development length        >= 1       fully_developed
    gas_drag_to_weight        (dp/dz)_gas / (rho_p phi g)   < 0.1      no_gas
    outputs_*                 requested outputs a level lacks           (by output)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Dict, Iterable, List, Optional, Protocol, Tuple, Union, runtime_checkable

import numpy as np

from granular.errors import GranularError
from granular.result import Result

# -- thresholds -----------------------------------------------------------
#: MODELS 2.5 and ARCHITECTURE level 3: the incompressible forms are used
#: while phi varies by less than about 10 %; the weight rho_p phi g, hence
#: every stress of a chute, then errs by less than that.
PHI_VARIATION_MAX = 0.10
#: Non-local effects (creep into sub-yield zones, band widths set by the
#: grain scale) reach a few grain diameters from a band edge: a band or plug
#: narrower than this is shaped by them, which a local law cannot represent.
NONLOCAL_WIDTH_D = 5.0
#: Gas drag over bed weight (MODELS 5-6, chi): the solids feel the effective
#: gravity g (1 - chi), so below 10 % the stresses change by less than the
#: tolerance accepted for phi; at 1 the bed fluidises (T5.8).
GAS_DRAG_MAX = 0.10
#: Development lengths count e-folds of an exponential approach: 3 gives
#: 95 % of the fully developed value.
DEVELOPMENT_EFOLDS = 3.0
#: Lateral stress ratio of the Janssen estimate: 1, the isotropic pressure
#: the fully developed chute itself assumes.
JANSSEN_K = 1.0
#: I within this fraction of the saturation counts as saturated (the phi
#: closure stops a hair short of phi_min).
SATURATION_TOLERANCE = 1e-6

ASSUMPTIONS = {
    "incompressible": "a uniform solid fraction",
    "local": "a local rheology (no creep into sub-yield zones)",
    "no_hysteresis": "a single flowing state (no start/stop hysteresis)",
    "fully_developed": "flow that does not change along the flow direction",
    "no_gas": "no interstitial gas drag",
    "linear_dilatancy": "I within the linear dilatancy law (above phi_min)",
    "physical_root": "the cold, physical root of the temperature balance",
}
BASE = frozenset({"incompressible", "local", "no_hysteresis", "fully_developed", "no_gas"})
RELAXES = {
    "mu_i": frozenset(),
    "phi_closure": frozenset({"incompressible"}),
    "granular_temperature": frozenset({"local"}),
    "yield_stress": frozenset({"local", "no_hysteresis"}),
}
ADDS = {"phi_closure": frozenset({"linear_dilatancy"}), "granular_temperature": frozenset({"physical_root"})}

#: Output names and the assumption a level must relax to give them (None:
#: every level gives them).
OUTPUTS = {
    "velocity": None,
    "flow_rate": None,
    "plug_velocity": None,
    "slip_velocity": None,
    "surface_velocity": None,
    "shear_band_width": None,
    "pressure": None,
    "wall_stress": None,
    "decay_length": None,
    "regime": None,
    "stress_ratio": None,
    "solid_fraction": "incompressible",  # a phi profile: mu_i holds phi fixed
    "creep": "local",
    "granular_temperature": "local",
    "hysteresis": "no_hysteresis",
    "start_angle": "no_hysteresis",
    "stop_angle": "no_hysteresis",
}
_OUTPUT_CRITERIA = {
    "incompressible": "outputs_solid_fraction",
    "local": "outputs_nonlocal",
    "no_hysteresis": "outputs_hysteresis",
}


class ModelSelectionWarning(UserWarning):
    """A result violates an assumption of its level that no available level
    relaxes (the Result's model_selection record says which and why)."""


def assumptions(level: str) -> frozenset:
    """What a model level assumes."""
    return (BASE - RELAXES[level]) | ADDS.get(level, frozenset())


def _finite(x: Any) -> Any:
    # Result meta is strict JSON: no inf or NaN.
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


def criterion(value: Any, threshold: Any, passed: Optional[bool], assumption: str, reason: str) -> dict:
    """One criterion as the advisor records it: its value against its
    threshold, whether it passed (None: not applicable or not evaluated,
    the reason says which), the assumption (a key of ASSUMPTIONS) it tests
    and a sentence with the numbers."""
    return {"value": value, "threshold": threshold, "passed": passed, "assumption": assumption, "reason": reason}


def _failed(criteria: Dict[str, dict]) -> set:
    return {c["assumption"] for c in criteria.values() if c["passed"] is False}


# -- criteria computed from a result (a scene's checks use them) -------------
def phi_variation(material, I) -> dict:
    """Relative solid-fraction variation the material's dilatancy law gives
    over the I values of a profile, against PHI_VARIATION_MAX."""
    if material.phi_max is None or material.phi_min is None:
        return criterion(
            None,
            PHI_VARIATION_MAX,
            None,
            "incompressible",
            f"solid-fraction variation not estimated: material {material.name!r} has no "
            "dilatancy constants (phi_max, phi_min)",
        )
    law = material.dilatancy()
    lo, hi = float(np.min(I)), float(np.max(I))
    dense, loose = float(law.solid_fraction(lo)), float(law.solid_fraction(hi))
    v = (dense - loose) / dense
    ok = v < PHI_VARIATION_MAX
    return criterion(
        v,
        PHI_VARIATION_MAX,
        ok,
        "incompressible",
        f"solid-fraction variation {100 * v:.1f} % {'<' if ok else '>='} "
        f"{100 * PHI_VARIATION_MAX:.0f} %: the dilatancy law phi = {law.phi_max:g} - "
        f"{law.slope:g} I (not below {law.phi_min:g}) gives phi = {dense:.4f} at I = {lo:.3g} "
        f"and {loose:.4f} at I = {hi:.3g}; " + ("an incompressible model holds" if ok else "compressibility matters"),
    )


def dilatancy_range(material, I) -> dict:
    """Whether I stays below the saturation of the linear dilatancy law,
    where the phi closure would pin phi at phi_min."""
    if material.phi_max is None or material.phi_min is None:
        return criterion(None, 1.0, None, "linear_dilatancy", "dilatancy range not evaluated: no dilatancy law")
    sat = material.dilatancy().I_saturation
    v = float(np.max(I)) / sat
    ok = v < 1.0 - SATURATION_TOLERANCE
    return criterion(
        v,
        1.0,
        ok,
        "linear_dilatancy",
        f"I reaches {float(np.max(I)):.3g} = {v:.3g} times the saturation of the linear dilatancy "
        f"law (I = {sat:.3g}, phi = phi_min): "
        + (
            "within the law"
            if ok
            else "beyond it, so a phi closure pins phi at phi_min there and its result is not the compressible flow"
        ),
    )


def nonlocal_width(value_d: float, what: str) -> dict:
    """A width in grain diameters (`what`: a band, a plug, a sheared layer)
    against NONLOCAL_WIDTH_D: the test of a local rheology."""
    ok = value_d >= NONLOCAL_WIDTH_D
    return criterion(
        value_d,
        NONLOCAL_WIDTH_D,
        ok,
        "local",
        f"{what} {value_d:.3g} d {'>=' if ok else '<'} {NONLOCAL_WIDTH_D:g} d: "
        + (
            "non-local creep stays a minor correction"
            if ok
            else "non-local effects (creep, grain-scale band widths) shape it"
        ),
    )


def sheared_thickness(result: Result, coordinate: str, d: float) -> dict:
    """Extent of the sheared part of a depth profile, in grain diameters."""
    z, sheared = result[coordinate], result["shear_rate"] > 0
    t = float(z[sheared].max() - z[sheared].min()) if sheared.sum() > 1 else 0.0
    return nonlocal_width(t / d, "sheared layer")


def temperature_root(state: str) -> dict:
    """Which root of the temperature balance a result is on ("cold", the
    physical one, or "hot_runaway", MODELS 2.5)."""
    return criterion(
        state,
        "cold",
        state == "cold",
        "physical_root",
        f"temperature balance root: {state}"
        + (
            ""
            if state == "cold"
            else " (the section runs far hotter than its wall: the spurious hot root of MODELS 2.5)"
        ),
    )


# -- criteria from the context (a scene's context_checks use them) ----------
def gas_drag(context: dict, rho_bulk: float, g: float) -> dict:
    """The gas pressure gradient of the context (``gas_pressure_gradient``
    [Pa/m]) over the bed weight rho_bulk g, against GAS_DRAG_MAX; not
    applicable without one."""
    if "gas_pressure_gradient" not in context:
        return criterion(
            None,
            GAS_DRAG_MAX,
            None,
            "no_gas",
            "gas: not applicable, no gas pressure gradient given (no interstitial gas; "
            "gas_pressure_gradient=... [Pa/m] checks its drag)",
        )
    chi = abs(float(context["gas_pressure_gradient"])) / (rho_bulk * g)
    ok = chi < GAS_DRAG_MAX
    text = (
        f"gas drag over bed weight chi = |dp/dz| / (rho_p phi g) = {chi:.3g} {'<' if ok else '>='} {GAS_DRAG_MAX:g}: "
    )
    if ok:
        text += "the gas changes the effective gravity g (1 - chi) by less than the tolerance"
    else:
        text += (
            "the bed is fluidised (chi >= 1, MODELS 5); no dense-flow level applies"
            if chi >= 1
            else "the gas carries part of the weight; a moving-bed level with gas (MODELS 5) is needed "
            "and does not exist yet"
        )
    return criterion(chi, GAS_DRAG_MAX, ok, "no_gas", text)


def _outputs(requested: Tuple[str, ...], allowed: Tuple[str, ...]) -> Dict[str, dict]:
    out = {}
    for assumption, name in _OUTPUT_CRITERIA.items():
        if not any(OUTPUTS[o] == assumption for o in allowed):
            continue
        asked = [o for o in requested if OUTPUTS[o] == assumption]
        out[name] = criterion(
            asked,
            [],
            not asked,
            assumption,
            f"requested outputs {asked}: no level assuming {ASSUMPTIONS[assumption]} gives them"
            if asked
            else f"requested outputs: none needs to drop {ASSUMPTIONS[assumption]}",
        )
    return out


def development_length(length: Optional[float], estimate_m: Optional[float], how: str) -> dict:
    """A flow's length [m] (None: not given) over its development length
    [m] (`estimate_m`, DEVELOPMENT_EFOLDS e-folds of the approach to the
    developed flow, estimated as `how` says; None: not estimated), against 1."""
    if length is None:
        return criterion(
            None,
            1.0,
            None,
            "fully_developed",
            "fully developed by construction (1D scene); give length=... [m] to compare "
            f"with the development length ({how})",
        )
    if estimate_m is None:
        return criterion(None, 1.0, None, "fully_developed", "development length not estimated (no estimate solve)")
    v = float(length) / estimate_m if estimate_m > 0 else math.inf
    ok = v >= 1.0
    return criterion(
        v,
        1.0,
        ok,
        "fully_developed",
        f"length {float(length):g} m is {v:.3g} times the development length {estimate_m:.3g} m "
        f"({how}): "
        + (
            "the flow is fully developed over most of it"
            if ok
            else "much of it is still developing; a 2D solver would be needed (not yet available)"
        ),
    )


def hysteresis_band(angle: float, band: Optional[Tuple[float, float]], material: str) -> dict:
    """Whether an inclination `angle` [deg] lies outside the hysteresis band
    ``band`` = (theta_stop, theta_start) [deg] of the yield-stress constants
    (MODELS 7); None: `material` (its name) has no such constants."""
    if band is None:
        return criterion(
            angle,
            None,
            None,
            "no_hysteresis",
            f"hysteresis band not evaluated: material {material!r} has no yield-stress constants",
        )
    stop, start = band
    inside = stop <= angle <= start
    return criterion(
        angle,
        [stop, start],
        not inside,
        "no_hysteresis",
        f"angle {angle:g} deg is {'inside' if inside else 'outside'} the hysteresis band "
        f"[theta_stop, theta_start] = [{stop:.2f}, {start:.2f}] deg of the yield-stress constants "
        "(MODELS 7)" + (": whether it flows depends on its history" if inside else ""),
    )


# -- what the advisor needs of a scene ----------------------------------------
@runtime_checkable
class LeveledScene(Protocol):
    """A scene with model levels, as :func:`advise` and :func:`solve_auto`
    use it (VerticalChute, ShearCellProfile and InclinedChute are ones).

    levels: the scene's model levels, cheapest first (those RELAXES knows
        are used).
    at_level(level, **operating_point): the same scene at `level`, ready for
        ``solve(**operating_point)``; ValueError naming what that level
        lacks (the level is then not available).
    checks(result): criterion name -> :func:`criterion`, the checks of the
        level's assumptions on `result`, a Result of its own ``solve``.

    Optional members, each with its default when a scene has none:

    advice_outputs: the OUTPUTS names the scene gives (none).
    advice_context: the names advise() takes as context, the operating point
        first (none).
    operating_point(context): the ``solve`` arguments among them; ValueError
        when they make none (no arguments).
    context_checks(context, estimate): criteria from the context and from
        the estimate Result (None without one) (none).
    unsolved_levels: level -> why the advisor does not solve it: it is no
        estimate, and :func:`solve_auto` refuses the scene (none).
    """

    @property
    def levels(self) -> Tuple[str, ...]: ...

    def at_level(self, level: str, **operating_point: Any) -> Any: ...

    def checks(self, result: Result) -> Dict[str, dict]: ...


class _Scene:
    """A LeveledScene with the defaults of its optional members, and the
    levels it is built at (once each) for one operating point."""

    def __init__(self, scene):
        if not isinstance(scene, LeveledScene):
            raise TypeError(
                "advise() takes a scene with model levels (levels, at_level, checks: VerticalChute, "
                f"ShearCellProfile, InclinedChute), got {type(scene).__name__}"
            )
        self.scene, self.name = scene, type(scene).__name__
        # Read at call time: a level added to the scene is picked up (those
        # the advisor does not know are left out).
        self.levels = tuple(m for m in scene.levels if m in RELAXES)
        self.outputs = tuple(getattr(scene, "advice_outputs", ()))
        self.context_keys = tuple(getattr(scene, "advice_context", ()))
        self.unsolved = dict(getattr(scene, "unsolved_levels", {}))
        self.op: dict = {}
        self._built: Dict[str, Any] = {}

    def operating_point(self, context: dict) -> dict:
        """The solve arguments of `context`; the levels are built for them."""
        get = getattr(self.scene, "operating_point", None)
        self.op, self._built = ({} if get is None else dict(get(context))), {}
        return self.op

    def context_checks(self, context: dict, estimate: Optional[Result]) -> Dict[str, dict]:
        get = getattr(self.scene, "context_checks", None)
        return {} if get is None else dict(get(context, estimate))

    def at_level(self, level: str):
        if level not in self._built:
            self._built[level] = self.scene.at_level(level, **self.op)
        return self._built[level]

    def available(self, level: str) -> Tuple[bool, str]:
        try:
            self.at_level(level)
        except ValueError as err:
            return False, str(err)
        return True, ""

    def run(self, level: str) -> Result:
        return self.at_level(level).solve(**self.op)

    def checks(self, level: str, result: Result) -> Dict[str, dict]:
        return dict(self.at_level(level).checks(result))


# -- choosing a level --------------------------------------------------------
def _violations(level: str, failed: set, relaxable: frozenset) -> set:
    return failed & assumptions(level) & relaxable


def _choose(
    candidates: List[str], failed: set, relaxable: frozenset, avail: Dict[str, Tuple[bool, str]]
) -> Tuple[Optional[str], List[str]]:
    """The cheapest available candidate with the fewest relaxable
    violations, and notes on unavailable candidates that would do better."""
    count = {m: len(_violations(m, failed, relaxable)) for m in candidates}
    ok = [m for m in candidates if avail[m][0]]
    if not ok:
        return None, []
    best = min(ok, key=lambda m: (count[m], candidates.index(m)))
    notes = [
        f"{m} would relax {sorted(_violations(best, failed, relaxable) - _violations(m, failed, relaxable))} "
        f"but is not available: {avail[m][1]}"
        for m in candidates
        if not avail[m][0] and count[m] < count[best]
    ]
    return best, notes


@dataclass
class Advice:
    """The model level a scene needs and why.

    model: the level to run (a name the scene's ``model`` takes); level: its
    index in ``levels`` (cheapest first); needed: the cheapest level whose
    assumptions all hold (None when no level of the scene has them all; it
    may be unavailable, see warnings); reasons: sentences with the numbers;
    criteria: name -> {value, threshold, passed (None: not applicable),
    assumption, reason}; warnings: what the recommended level still
    violates; estimate: the Result of the cheap solve the criteria came
    from (estimate_model its level), reused by :func:`solve_auto`.
    """

    scene: str
    model: str
    level: int
    levels: Tuple[str, ...]
    needed: Optional[str]
    reasons: List[str]
    criteria: Dict[str, dict]
    warnings: List[str]
    outputs: Tuple[str, ...]
    estimate_model: Optional[str] = None
    estimate: Optional[Result] = field(default=None, repr=False, compare=False)

    @property
    def failed(self) -> set:
        """Assumptions the criteria reject."""
        return _failed(self.criteria)

    def as_dict(self) -> dict:
        """JSON-ready (no estimate Result, no inf)."""
        return _finite(
            {
                "scene": self.scene,
                "model": self.model,
                "level": self.level,
                "levels": list(self.levels),
                "needed": self.needed,
                "reasons": list(self.reasons),
                "criteria": self.criteria,
                "warnings": list(self.warnings),
                "outputs": list(self.outputs),
                "estimate_model": self.estimate_model,
            }
        )


def _check_outputs(outputs: Union[None, str, Iterable[str]], allowed: Tuple[str, ...], scene: str) -> Tuple[str, ...]:
    if outputs is None:
        return ()
    names = (outputs,) if isinstance(outputs, str) else tuple(outputs)
    bad = [o for o in names if o not in allowed]
    if bad:
        raise ValueError(f"outputs {bad} are not known for {scene}; allowed: {', '.join(allowed)}")
    return names


def advise(scene, outputs: Union[None, str, Iterable[str]] = None, **context) -> Advice:
    """The cheapest model level `scene` needs for `outputs`, and why.

    scene: a :class:`LeveledScene` (VerticalChute, ShearCellProfile,
        InclinedChute; TypeError for another object).
    outputs: names of the quantities wanted (see the error for the list a
        scene allows); None: the scene's standard profiles and diagnostics.
    context: the operating point of ``scene.solve`` (VerticalChute: exactly
        one of flow_rate, plug_velocity, pressure), ``length`` (chute length
        [m], compared with a development length) and
        ``gas_pressure_gradient`` ([Pa/m], compared with the bed weight).

    The I range and band widths come from one solve of the cheapest level
    the scene can run (a mu(I) chute solve takes about a millisecond).
    """
    return _advise(_Scene(scene), outputs, context)


def _advise(sc: _Scene, outputs: Union[None, str, Iterable[str]], context: dict) -> Advice:
    unknown = sorted(set(context) - set(sc.context_keys))
    if unknown:
        raise ValueError(f"advise() got unknown context {unknown} for {sc.name}; allowed: {', '.join(sc.context_keys)}")
    requested = _check_outputs(outputs, sc.outputs, sc.name)
    sc.operating_point(context)
    levels = sc.levels
    avail = {m: sc.available(m) for m in levels}
    relaxable = frozenset().union(*(RELAXES[m] for m in levels))

    criteria = _outputs(requested, sc.outputs)
    est_model = next((m for m in levels if avail[m][0] and m not in sc.unsolved), None)
    estimate = sc.run(est_model) if est_model is not None else None
    if estimate is not None:
        criteria.update(sc.checks(est_model, estimate))
    criteria.update(sc.context_checks(context, estimate))
    failed = _failed(criteria)

    reasons = [c["reason"] for c in criteria.values()]
    if estimate is not None:
        reasons.insert(
            0,
            f"estimate: one {est_model} solve (I from {float(np.min(estimate['I'])):.3g} "
            f"to {float(np.max(estimate['I'])):.3g})",
        )
    else:
        reasons.insert(
            0,
            "no estimate solve: the scene can run no level that serves as one; "
            "criteria needing the I range are not evaluated",
        )
    needed = next((m for m in levels if not _violations(m, failed, relaxable)), None)
    model, warns = _choose(list(levels), failed, relaxable, avail)
    if model is None:
        raise ValueError(
            f"this {sc.name} can run none of its levels: " + "; ".join(f"{m}: {why}" for m, (_, why) in avail.items())
        )
    if needed is None and failed & relaxable:
        warns.append(f"no level of {sc.name} ({', '.join(levels)}) relaxes all of {sorted(failed & relaxable)}")
    warns += _unrelaxable(model, criteria, relaxable, sc.name)
    relaxed, still = sorted(RELAXES[model] & failed), sorted(_violations(model, failed, relaxable))
    text = f"recommended: {model} (level {levels.index(model)} of {' < '.join(levels)})"
    if relaxed:
        text += f", which relaxes {relaxed}"
    reasons.append(text + (f"; it still assumes {still}" if still else ""))
    reasons += [f"{m} not available: {why}" for m, (ok, why) in avail.items() if not ok]
    return Advice(
        sc.name, model, levels.index(model), levels, needed, reasons, criteria, warns, requested, est_model, estimate
    )


def _unrelaxable(model: str, criteria: Dict[str, dict], relaxable: frozenset, scene: str) -> List[str]:
    """Warnings for failed criteria of assumptions no level of the scene relaxes."""
    return [
        f"{model} assumes {ASSUMPTIONS[c['assumption']]}, which {name} rejects and no level of {scene} relaxes"
        for name, c in criteria.items()
        if c["passed"] is False and c["assumption"] in assumptions(model) - relaxable
    ]


# -- model="auto" ------------------------------------------------------------
def model_selection(result: Result) -> Optional[dict]:
    """The record :func:`solve_auto` left in a Result (None if it has none)."""
    return result.meta.get("model_selection")


def _record(result: Result, record: dict) -> None:
    result.meta["model_selection"] = _finite(record)
    result.diagnostics["model"] = record["model"]


def solve_auto(scene, outputs: Union[None, str, Iterable[str]] = None, **context) -> Result:
    """Solve `scene` at the level :func:`advise` recommends and return its
    Result, with the selection in ``model_selection(result)``.

    Starting from the advice's estimate solve (already done, the cheapest
    level the scene can run), each level's assumptions are checked on its
    own result (the scene's ``checks``); when some fail that another level
    relaxes, the next such level that exists and that the scene can run is
    solved. When none can (a missing input, no such level yet), the last
    result is kept and a ModelSelectionWarning says why (also in the
    record's warnings). A scene with levels the advisor does not solve
    (``unsolved_levels``, InclinedChute's yield_stress) is refused.
    context: as for :func:`advise`; the operating point is passed to solve.
    """
    sc = _Scene(scene)
    if sc.unsolved:
        raise ValueError(
            f"model='auto' is not offered for {sc.name} ({'; '.join(sc.unsolved.values())}): "
            "use granular.advise and choose the model"
        )
    advice = _advise(sc, outputs, context)
    levels = advice.levels
    relaxable = frozenset().union(*(RELAXES[m] for m in levels))
    avail = {m: sc.available(m) for m in levels}
    # A level's own check replaces, criterion by criterion, what the advice
    # (or a lower level) found.
    criteria = dict(advice.criteria)
    warns: List[str] = []
    tried: List[dict] = []
    level, result, final = advice.estimate_model or advice.model, None, None
    while level is not None:
        if level == advice.estimate_model:
            r, source = advice.estimate, "the advice's estimate solve"
        else:
            try:
                r, source = sc.run(level), "solve"
            except GranularError as err:
                if result is None:
                    raise
                warns.append(f"{level} failed to solve ({type(err).__name__}: {err}); kept the {final} result")
                tried.append({"model": level, "source": "solve", "outcome": f"failed: {err}"})
                break
        result, final = r, level
        checks = sc.checks(level, r)
        criteria.update(checks)
        failed = _failed(criteria)
        now = _violations(level, failed, relaxable)
        entry = {"model": level, "source": source, "criteria": checks, "violates": sorted(now)}
        tried.append(entry)
        level = None
        if not now:
            rest = sorted(failed & assumptions(final))
            entry["outcome"] = "accepted" + (f", though it violates {rest}, which no level relaxes" if rest else "")
            continue
        above = list(levels[levels.index(final) + 1 :])
        nxt, notes = _choose(above, failed, relaxable, avail)
        if nxt is not None and len(_violations(nxt, failed, relaxable)) < len(now):
            warns += notes
            entry["outcome"] = f"escalated to {nxt}: {final} assumes {sorted(now)}, which its checks reject"
            level = nxt
            continue
        better = [m for m in above if len(_violations(m, failed, relaxable)) < len(now)]
        why = (
            "; ".join(f"{m} would relax it but is not available: {avail[m][1]}" for m in better)
            if better
            else f"no level of {sc.name} above {final} relaxes {sorted(now)}"
        )
        entry["outcome"] = f"kept: violates {sorted(now)}; {why}"
        warns.append(
            f"the {final} result violates {sorted(now)} "
            f"({'; '.join(ASSUMPTIONS[a] for a in sorted(now))}); not escalated: {why}"
        )
    warns += _unrelaxable(final, criteria, relaxable, sc.name)
    record = {
        "requested": "auto",
        "model": final,
        "advice": advice.as_dict(),
        "tried": tried,
        "escalations": [t["outcome"] for t in tried if t["outcome"].startswith("escalated")],
        "warnings": warns,
    }
    _record(result, record)
    for w in warns:
        warnings.warn(f"{sc.name} model='auto': {w}", ModelSelectionWarning, stacklevel=3)
    return result


__all__ = [
    "advise",
    "Advice",
    "LeveledScene",
    "solve_auto",
    "model_selection",
    "assumptions",
    "criterion",
    "phi_variation",
    "dilatancy_range",
    "nonlocal_width",
    "sheared_thickness",
    "temperature_root",
    "gas_drag",
    "development_length",
    "hysteresis_band",
    "ModelSelectionWarning",
    "PHI_VARIATION_MAX",
    "NONLOCAL_WIDTH_D",
    "GAS_DRAG_MAX",
    "DEVELOPMENT_EFOLDS",
    "JANSSEN_K",
    "OUTPUTS",
]
