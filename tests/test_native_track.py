"""The compiled closed loop (agv_mj/native/control.c, track_mujoco.c) against its readable twin, the Python tracker at every tick.

The two loops run the same plant from the same state: they may differ only by
rounding (numpy's SVD-based pinv against one-sided Jacobi in C, sums in
another order), which a stable loop does not amplify. 1e-9 relative is that
bound with room (the loops' own steps are exact to 1e-15). Every field of the
run is compared, on both engines, on vehicles that exercise each branch: a
differential drive with casters (concic2), front-steered (concic3), four
driving-steering units whose wheel-speed errors are projected (four_ds), the
heavy six-wheel AGV with load transfer, PR2's powered casters (Type B offset
inverse kinematics).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agv_mj.control import native
from agv_mj.control.reference import load_path, reference_of
from agv_mj.control.run import track
from agv_mj.control.tracker import Gains
from agv_mj.errors import EngineError
from agv_mj.formats.shipped import resolve
from agv_mj.vehicle.load import load_spec
from helpers import path_file

MODELS = Path(__file__).parent.parent / "models"
FIELDS = ("states", "steer", "current", "omega", "F_z", "cross_track_m", "heading_err_rad", "point_xy", "ref_xy", "qpos")
TOL = 1e-9

# A short path with every piece: straight, clothoid, arc, a rest (about 3.5 s at up to 0.5 m/s).
SHORT = """
[path]
name = "short"
[[segments]]
type = "straight"
length_m = 0.3
[[segments]]
type = "clothoid"
length_m = 0.2
curvature_end_per_m = 0.8
[[segments]]
type = "arc"
radius_m = 1.25
angle_rad = 0.3
[speed]
cruise_mps = 0.5
accel_mps2 = 0.5
"""


@pytest.fixture(scope="module")
def short_ref(tmp_path_factory):
    return reference_of(path_file(tmp_path_factory.mktemp("paths"), SHORT))


def assert_twins(a, b):
    assert len(a.time_s) == len(b.time_s)
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        if x is None:
            assert y is None, f
            continue
        scale = 1.0 + np.max(np.abs(x))
        assert np.max(np.abs(x - y)) <= TOL * scale, (f, np.max(np.abs(x - y)) / scale)


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
@pytest.mark.parametrize("name", ["concic2", "concic3", "four_ds", "six_wheel_agv", "pr2", "limits/four_ds_slip"])
def test_compiled_loop_is_the_python_tracker(name, engine, short_ref):
    """(four_ds_slip: wheels that slip, the tracker on its rolling twin; the analytic plant's spins after the controller's state.)"""
    spec = load_spec(resolve(name, "models") if "/" not in name else MODELS / f"{name}.toml")
    py = track(spec, short_ref, engine, loop="python")
    c = track(spec, short_ref, engine, loop="compiled")
    assert c.time_s[-1] >= short_ref.duration_s
    assert_twins(py, c)
    assert np.max(np.abs(c.cross_track_m)) < 0.02  # and it tracks (a wrong twin pair could agree on nonsense)


def test_the_compiled_loop_stops_where_the_python_loop_does():
    """A wrong gain sign leaves the path (tests/test_control.py): both loops stop at the first tick beyond ``diverged_m``."""
    spec = load_spec(resolve("concic2", "models"))
    ref = reference_of(load_path(resolve("circle_2m", "paths")), 0.5)
    runs = [track(spec, ref, "analytic", gains=Gains(sign=-1.0), diverged_m=0.1, loop=lp) for lp in ("python", "compiled")]
    for r in runs:
        assert abs(r.cross_track_m[-1]) > 0.1 and np.all(np.abs(r.cross_track_m[:-1]) <= 0.1)
        assert r.time_s[-1] < ref.duration_s
    assert len(runs[0].time_s) == len(runs[1].time_s)


def test_an_unstable_loop_stops_with_the_same_error_on_both_loops():
    """Wheel-speed gains far beyond the motor's reach make MuJoCo's step blow up: one line naming the warning, from either loop."""
    spec = load_spec(resolve("concic2", "models"))
    ref = reference_of(load_path(resolve("straight", "paths")), 0.5)
    msgs = []
    for lp in ("python", "compiled"):
        with pytest.raises(EngineError) as e:
            track(spec, ref, "mujoco", gains=Gains(wheel_bandwidth_radps=1e7), loop=lp)
        msgs.append(str(e.value))
    assert msgs[0] == msgs[1] and "MuJoCo stopped the run" in msgs[0] and "\n" not in msgs[0]


def test_a_bad_loop_name_is_refused():
    with pytest.raises(EngineError, match="loop = 'fast': choose one of compiled, python"):
        track(load_spec(resolve("concic2", "models")), reference_of(load_path(resolve("straight", "paths"))), loop="fast")


def test_the_mujoco_loop_is_built():
    """The package builds ``libagv_mj_track.so``: without it tracking on MuJoCo silently runs the Python loop."""
    assert native.track_library() is not None
