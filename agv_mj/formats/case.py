"""The comparison case file: what to run on both engines, and what to compare.

A case names a vehicle file, the inputs and duration, the options of the
model and of each engine, the signals compared with their tolerances, the
final-pose tolerances, and the thesis's qualitative claims as checks
(``docs/compare.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from agv_mj.formats.declare import decl
from agv_mj.formats.options import AnalyticOptions, ModelOptions, MujocoOptions, RunOptions
from agv_mj.formats.signals import Schedule

CHECK_KINDS = ("near_zero", "settles", "decays", "grows", "larger")


@dataclass(frozen=True, kw_only=True)
class CaseHeader(RunOptions):
    """What to run."""

    name: str = decl(doc="Case name.")
    description: str = decl("", doc="What the case reproduces.")
    model: str = decl(doc="Vehicle file, relative to the case file.")
    dof: int | None = decl(None, doc="Override of the analytic DOF.", ge=2, le=4)


@dataclass(frozen=True, kw_only=True)
class SignalTolerance:
    """A compared signal (a trace column) and its tolerances."""

    name: str = decl(doc="Trace column, e.g. u_mps or front.slip_rad.")
    max_abs: float | None = decl(None, doc="Largest allowed |analytic - mujoco| over the run.", gt=0)
    normalised: float | None = decl(None, doc="Largest allowed max error / range of the analytic signal.", gt=0)
    rms: float | None = decl(None, doc="Largest allowed RMS of the error (for signals whose max error sits in a known transient).", gt=0)
    note: str = decl("", doc="Why this tolerance / what remains different.")

    def check(self):
        if self.max_abs is None and self.normalised is None and self.rms is None:
            return [((), None, "needs at least one tolerance: max_abs, normalised or rms")]
        return []


@dataclass(frozen=True, kw_only=True)
class Check:
    """A qualitative claim of the thesis, checked on a trace."""

    claim: str = decl(doc="The claim in words, with its place in the thesis.")
    kind: Literal["near_zero", "settles", "decays", "grows", "larger"] = decl(doc="The test applied.")
    signals: tuple[str, ...] = decl(doc="Trace columns the check reads.")
    t_start_s: float = decl(0.0, doc="Start of the window.", ge=0)
    t_end_s: float | None = decl(None, doc="End of the window (default: end of run).", gt=0)
    tol: float = decl(0.0, doc="Tolerance of the test.", ge=0)
    holds: Literal["yes", "no"] = decl("yes", doc="Whether the claim holds in agv-mj's model.")
    reason: str = decl("", doc="Why a claim does not hold (required with holds = no).")
    engines: Literal["both", "analytic", "mujoco"] = decl("both", doc="Which traces the check runs on.")

    def check(self):
        out = []
        if self.holds == "no" and not self.reason:
            out.append((("reason",), None, 'is required when holds = "no": say why the claim does not hold'))
        need = 2 if self.kind == "larger" else 1
        if len(self.signals) < need:
            out.append((("signals",), list(self.signals), f"kind {self.kind} needs at least {need} signals"))
        if self.t_end_s is not None and not self.t_end_s > self.t_start_s:
            out.append((("t_end_s",), self.t_end_s, f"must be > t_start_s = {self.t_start_s}"))
        return out


@dataclass(frozen=True, kw_only=True)
class FinalPose:
    """Tolerances on the final pose."""

    position_m: float | None = decl(None, doc="Largest distance between the final positions.", gt=0)
    yaw_rad: float | None = decl(None, doc="Largest difference of the final yaw.", gt=0)


@dataclass(frozen=True, kw_only=True)
class CaseFile:
    """A comparison case."""

    case: CaseHeader = decl(doc="What to run.")
    inputs: Schedule | None = decl(None, doc="Inputs, as in a vehicle file (default: the vehicle file's own).")
    model: ModelOptions = decl(ModelOptions(), doc="Physics options of both engines.")
    analytic: AnalyticOptions = decl(AnalyticOptions(), doc="Analytic engine options.")
    mujoco: MujocoOptions = decl(MujocoOptions(), doc="MuJoCo engine options.")
    signals: tuple[SignalTolerance, ...] = decl(doc="Compared signals (`[[signals]]`).", min_items=1)
    final_pose: FinalPose = decl(FinalPose(), doc="Tolerances on the final pose.")
    checks: tuple[Check, ...] = decl((), doc="Qualitative claims (`[[checks]]`).")
