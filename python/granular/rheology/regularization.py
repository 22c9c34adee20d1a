"""Regularisation at vanishing shear (MODELS 2.7)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from granular import _cpp
from granular import _validate as _v


@dataclass(frozen=True)
class Regularization:
    """How a law is kept finite where the shear rate vanishes.

    Parameters
    ----------
    gd_min:
        Minimum shear rate [1/s]: ``|gd| -> sqrt(|gd|^2 + gd_min^2)``.
        0 disables it.
    eta_max:
        Viscosity cap [Pa s]; ``inf`` disables it.
    cap_form:
        ``"hard"`` (``min(eta, eta_max)``) or ``"smooth"``
        (harmonic, ``1/eta_c = 1/eta + 1/eta_max``, differentiable).

    Every result records the regularisation it was computed with
    (:meth:`as_dict`).
    """

    gd_min: float = 0.0
    eta_max: float = math.inf
    cap_form: str = "hard"

    def __post_init__(self):
        checked = _v.arguments(
            _v.LAWS["Regularization"], {"gd_min": self.gd_min, "eta_max": self.eta_max, "cap_form": self.cap_form}
        )
        for name, value in checked.items():
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_cpp", self._build())

    def _build(self):
        form = getattr(_cpp.rheology.CapForm, self.cap_form)
        return _cpp.rheology.Regularization(float(self.gd_min), float(self.eta_max), form)

    @property
    def is_active(self) -> bool:
        return self.gd_min > 0.0 or math.isfinite(self.eta_max)

    def as_dict(self) -> dict:
        """JSON-ready description (eta_max None: no cap, JSON has no inf)."""
        cap = float(self.eta_max) if math.isfinite(self.eta_max) else None
        return {"gd_min": float(self.gd_min), "eta_max": cap, "cap_form": self.cap_form}


NONE = Regularization()
