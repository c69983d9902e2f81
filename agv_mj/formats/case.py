"""The comparison case file: what to run on both engines, and what to compare.

A case names a vehicle file, the inputs and duration, the options of the
model and of each engine, the signals compared with their tolerances, the
final-pose tolerances, and the thesis's qualitative claims as checks
(``docs/compare.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Mapping

from agv_mj.formats.declare import Scalar, decl
from agv_mj.formats.forces import Floor
from agv_mj.formats.options import AnalyticOptions, ModelOptions, MujocoOptions, RunOptions
from agv_mj.formats.signals import Schedule

CHECK_KINDS = ("near_zero", "settles", "decays", "grows", "larger", "ordered", "oscillates")


@dataclass(frozen=True, kw_only=True)
class CaseHeader(RunOptions):
    """What to run."""

    name: str = decl(doc="Case name.")
    description: str = decl("", doc="What the case reproduces.")
    model: str = decl(doc="Vehicle file, relative to the case file.")
    dof: int | None = decl(None, doc="Override of the analytic DOF.", ge=2, le=4)


@dataclass(frozen=True, kw_only=True)
class SignalTolerance:
    """A compared signal (a trace column): its tolerance is the error budget, optionally with fixed bounds besides.

    The budget: MuJoCo's discretisation error at its step, estimated from runs
    at dt, dt/2 and dt/4, plus ``model_difference``, the documented
    difference between the two engines' models (0 where they model the same
    vehicle). The engines pass when what remains once the discretisation is
    extrapolated away stays within the documented difference.
    """

    name: str = decl(doc="Trace column, e.g. u_mps or front.slip_rad.")
    model_difference: float = decl(
        0.0, ge=0, doc="Largest documented |analytic - MuJoCo| that remains as MuJoCo's step goes to 0 (0: the same model in both)."
    )
    note: str = decl("", doc="What the documented modelling difference is and where its size comes from (required when it is not 0).")
    max_abs: float | None = decl(None, doc="Optional fixed bound on max |analytic - mujoco| over the run.", gt=0)
    normalised: float | None = decl(None, doc="Optional fixed bound on max error / range of the analytic signal.", gt=0)
    rms: float | None = decl(None, doc="Optional fixed bound on the RMS of the error.", gt=0)

    def check(self):
        if self.model_difference > 0 and not self.note:
            return [(("note",), None, "is required when model_difference > 0: say what differs and where the number comes from")]
        return []


@dataclass(frozen=True, kw_only=True)
class Check:
    """A qualitative claim of the thesis, checked on a trace (or, with ``variant:column`` signals, across runs)."""

    claim: str = decl(doc="The claim in words, with its place in the thesis.")
    kind: Literal["near_zero", "settles", "decays", "grows", "larger", "ordered", "oscillates"] = decl(
        doc="near_zero: max |.| <= tol; settles: the last 10 % of the window varies by <= tol; decays: late mean |.| <= tol x peak; "
        "grows: each quarter of the window has a larger mean |.| than the one before and end / start >= tol; "
        "larger: the first signal's peak |.| >= (1 + tol) x every other's; ordered: the signals' peaks |.| increase along the list; "
        "oscillates: the signal's rate changes sign at least tol times in the window."
    )
    signals: tuple[str, ...] = decl(doc="Trace columns the check reads; `name:column` reads the run of the variant `name`.")
    of: Literal["value", "rate"] = decl(
        "value", doc="Check the signal itself or its rate of change (d/dt, e.g. accelerations from velocities)."
    )
    t_start_s: float = decl(0.0, doc="Start of the window.", ge=0)
    t_end_s: float | None = decl(None, doc="End of the window (default: end of run).", gt=0)
    tol: float = decl(0.0, doc="The threshold of the test (see kind).", ge=0)
    threshold: str = decl("", doc="Why the threshold has this value (required when tol is not 0).")
    holds: Literal["yes", "no"] = decl("yes", doc="Whether the claim holds in agv-mj's model.")
    reason: str = decl("", doc="Why a claim does not hold (required with holds = no).")
    engines: Literal["both", "analytic", "mujoco"] = decl("both", doc="Which traces the check runs on.")

    def check(self):
        out = []
        if self.holds == "no" and not self.reason:
            out.append((("reason",), None, 'is required when holds = "no": say why the claim does not hold'))
        if self.tol != 0 and not self.threshold:
            out.append((("threshold",), None, "is required when tol is not 0: say why the threshold has this value"))
        need = 2 if self.kind in ("larger", "ordered") else 1
        if len(self.signals) < need:
            out.append((("signals",), list(self.signals), f"kind {self.kind} needs at least {need} signals"))
        if self.t_end_s is not None and not self.t_end_s > self.t_start_s:
            out.append((("t_end_s",), self.t_end_s, f"must be > t_start_s = {self.t_start_s}"))
        return out


@dataclass(frozen=True, kw_only=True)
class FinalPose:
    """The final pose, held to its error budget like a signal."""

    position_difference_m: float = decl(
        0.0, ge=0, doc="Documented distance between the final positions that remains as MuJoCo's step goes to 0."
    )
    yaw_difference_rad: float = decl(0.0, ge=0, doc="Documented final yaw difference that remains as MuJoCo's step goes to 0.")
    note: str = decl("", doc="What the documented difference is (required when one is not 0).")

    def check(self):
        if (self.position_difference_m > 0 or self.yaw_difference_rad > 0) and not self.note:
            return [(("note",), None, "is required when a documented difference is not 0")]
        return []


@dataclass(frozen=True, kw_only=True)
class CaseFile:
    """A comparison case."""

    case: CaseHeader = decl(doc="What to run.")
    inputs: Schedule | None = decl(None, doc="Inputs, as in a vehicle file (default: the vehicle file's own).")
    model: ModelOptions = decl(ModelOptions(), doc="Physics options of both engines.")
    analytic: AnalyticOptions = decl(AnalyticOptions(), doc="Analytic engine options.")
    mujoco: MujocoOptions = decl(MujocoOptions(), doc="MuJoCo engine options.")
    overrides: Mapping[str, Scalar] = decl(
        {}, doc='Changes to the vehicle file: `"units.<name>.<field>" = value` (a path into the file, a unit by name).'
    )
    floor: Floor | None = decl(None, doc="The floor the case runs on, in place of the vehicle file's (friction patches; docs/limits.md).")
    variants: Mapping[str, Schedule] = decl(
        {}, doc="Further input schedules `[variants.<name>]` run on both engines for claims across runs (`<name>:<column>`)."
    )
    signals: tuple[SignalTolerance, ...] = decl(doc="Compared signals (`[[signals]]`).", min_items=1)
    final_pose: FinalPose = decl(FinalPose(), doc="The final pose's documented difference.")
    checks: tuple[Check, ...] = decl((), doc="Qualitative claims (`[[checks]]`).")
