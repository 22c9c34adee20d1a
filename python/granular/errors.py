"""Exceptions raised by granular.

Invalid input raises the built-in :class:`ValueError` (the message names the
parameter and its valid range); a damaged result file raises its subclass
:class:`CorruptFileError`, naming the file. Failures of the numerical libraries and of the
solvers raise a subclass of :class:`GranularError`, carrying the library's own
message.

A wrong type (a string for a number, a float for a count) raises
:class:`ParameterTypeError`, both a TypeError and a ValueError, naming the
parameter. Inputs that are valid but leave the range a law was calibrated
on, or results the model gives there but a granular material cannot (a
pull), warn with a :class:`GranularWarning` subclass.
"""


class GranularError(RuntimeError):
    """Base class of the errors granular raises for failures (not bad input)."""


class PETScError(GranularError):
    """A PETSc call failed; the message is PETSc's, with the failing call."""


class SUNDIALSError(GranularError):
    """A SUNDIALS call failed; the message is SUNDIALS' own."""


class SolverError(GranularError):
    """A solver ran but did not converge: the message gives the iterations,
    the residual and where the iteration stopped.

    ``last_iterate``: the state where it stopped, as a dict of NumPy arrays
    named by field (e.g. ``"theta"`` on the cell centres); empty when the
    solver has no such state."""

    def __init__(self, *args):
        super().__init__(*args)
        self.last_iterate = {}


class ClosureLimitError(SolverError):
    """No state within a constitutive closure's range: the solid fraction
    would have to leave [phi_min, phi_max] (e.g. the wall layer loosen past
    phi_min); the message says where and what the closure reaches."""


class NegativeSlipError(ValueError):
    """An operating point below the least the boundaries admit (a flow rate
    or plug velocity the shear zone alone exceeds): imposing it would need
    a slip velocity against the flow. The message names the value and the
    least admitted."""


class CorruptFileError(ValueError):
    """A file granular wrote (a result of :meth:`granular.Result.save`) is
    damaged: its structure cannot be read, a checksum does not match, or it
    claims more than the file holds. ``path``: the file."""

    def __init__(self, path, reason: str):
        super().__init__(f"{path} is corrupted: {reason}")
        self.path, self.reason = path, reason

    def __reduce__(self):  # picklable (the default would call it with the message alone)
        return type(self), (self.path, self.reason)


class ParameterTypeError(TypeError, ValueError):
    """A parameter of the wrong type (``cells='10'``, ``grains=2.7``, a bool
    for a number): the message names the parameter, the type given and the
    one expected. A ValueError too, so that bad input is caught as one."""


class GranularWarning(UserWarning):
    """Base class of the warnings granular gives."""


class CalibrationWarning(GranularWarning):
    """Valid input that leaves the range a law was calibrated on (e.g.
    inertial numbers far above those of the mu(I) data): the result is the
    model's, not a validated prediction."""


class TensionWarning(GranularWarning):
    """The solved state pulls somewhere (a negative pressure), which a
    cohesionless granular material cannot: the message names the least
    pressure and where it is."""


class JammedWarning(GranularWarning):
    """A discharge that the regularisation sets: the material over the
    orifice sits at the viscosity cap (a creep whose rate falls as the cap
    is raised), not a flow the rheology predicts."""


__all__ = [
    "GranularError",
    "PETScError",
    "SUNDIALSError",
    "SolverError",
    "CorruptFileError",
    "ParameterTypeError",
    "GranularWarning",
    "CalibrationWarning",
    "TensionWarning",
    "JammedWarning",
]
