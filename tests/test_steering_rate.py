"""Ideal steering at a rate (ramps, tables, sines): both engines keep the wheels' spin rolling with the turning heading.

MuJoCo turns an ideal fork a little at every step and its slip law re-matches
the spin each time; the analytic engine's steering jump does the same with
the ground's impulse. Along a ramp the limit of those impulses is the force
``-k g (g' . w)`` (``k`` the spin's added mass, ``g'`` the rate of the spin
point's heading velocity per generalised speed), which the analytic engine
carries (docs/model.md). Without it the ramped case below left 7e-8 rad of
slip angle between the engines once MuJoCo's discretisation was extrapolated
away (measured; with it 6e-9), beyond the budget.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from agv_mj.compare.case import load_case
from agv_mj.compare.run import compare
from agv_mj.formats.signals import Signal

CASES = Path(__file__).parent.parent / "compare"


def test_a_ramped_steer_passes_the_budget():
    case = load_case(CASES / "four_ds_split.toml")
    ramp = Signal.ramp(0.05, start_s=1.0, end_s=1.2)  # the shipped step, as a 0.2 s ramp
    steer = {name: ramp for name in case.schedule.steer_rad}
    r = compare(replace(case, schedule=replace(case.schedule, steer_rad=steer)))
    assert r.ok, r.failures()  # without the spin's re-match: v, r and both slip angles beyond their budgets
