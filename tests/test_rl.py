"""The Gymnasium environment: Gymnasium's own checker on both engines, the shipped controller through it, vectorised."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import agv_mj.rl  # noqa: F401 - registers the environment
from agv_mj.control.reference import reference_of
from agv_mj.control.run import track
from agv_mj.formats.shipped import resolve
from agv_mj.rl.tracking import DEFAULT_PEAK_CURRENT_A, PathTrackingEnv, TrackerPolicy
from agv_mj.vehicle.load import load_spec
from helpers import path_file


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_gymnasium_check_env_passes(engine):
    env = gym.make("agv_mj.rl:PathTracking-v0", vehicle="concic2", path="straight", speed_mps=0.5, engine=engine)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    # Currents of both driven motors, bounded by the (assumed) peak current; CONCIC-2 steers nothing.
    assert env.action_space.shape == (2,) and np.all(env.action_space.high == DEFAULT_PEAK_CURRENT_A)


def test_spaces_follow_the_vehicle():
    env = PathTrackingEnv("concic3", "straight", speed_mps=0.5)
    # Two driving-steering units: two currents, then two steering angles within the units' limits.
    assert env.action_space.shape == (4,)
    np.testing.assert_allclose(env.action_space.high[2:], [1.5708, 1.5708])
    assert env.observation_space.shape == (8 + 2 * 4,)


def test_a_random_policy_runs_and_resets_to_the_same_start():
    env = PathTrackingEnv("concic2", "straight", speed_mps=0.5)
    env.action_space.seed(0)
    first, _ = env.reset(seed=0)
    total, steps = 0.0, 0
    for _ in range(200):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
        total += reward
        steps += 1
        if terminated or truncated:
            break
    assert steps > 10 and total < 0
    again, _ = env.reset(seed=1)
    np.testing.assert_array_equal(first, again)


# Half a metre straight, from rest to rest at 0.1 m/s^2 (4.5 s and the settling; the shipped 2 m at 0.05 m/s^2 take 12.6 s).
SHORT_STRAIGHT = """
[path]
name = "short_straight"
[[segments]]
type = "straight"
length_m = 0.5
[speed]
cruise_mps = 0.5
accel_mps2 = 0.1
"""


@pytest.fixture(scope="module")
def short_straight(tmp_path_factory):
    return path_file(tmp_path_factory.mktemp("paths"), SHORT_STRAIGHT)


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_the_shipped_controller_through_the_env_is_agv_mj_track(engine, short_straight):
    """The tracker as a policy reproduces ``track``'s states bit for bit (the same plant, the same controls), and tracks well."""
    spec = load_spec(resolve("concic2", "models"))
    ref = reference_of(short_straight, 0.5)
    env = PathTrackingEnv(spec, short_straight, speed_mps=0.5, engine=engine)
    policy = TrackerPolicy(env)
    env.reset(seed=0)
    states, rewards = [env.measurement.q.copy()], []
    while True:
        _, reward, terminated, truncated, _ = env.step(policy())
        states.append(env.measurement.q.copy())
        rewards.append(reward)
        if terminated or truncated:
            break
    run = track(spec, ref, engine, loop="python")  # the Python tracker's loop; the compiled one is its twin (tests/test_native_track.py)
    assert not terminated
    np.testing.assert_array_equal(np.array(states), run.states)
    assert max(-r for r in rewards) < 0.5 + 1.0  # within 5 mm of the reference point, plus the energy term


def test_vectorised_environments_step_together():
    envs = gym.make_vec(
        "agv_mj.rl:PathTracking-v0", num_envs=3, vectorization_mode="sync", vehicle="concic2", path="straight", speed_mps=0.5
    )
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (3, 16)
    acts = np.tile([[2.0, 2.0]], (3, 1))
    acts[1] = [1.0, 3.0]  # one of them turns
    for _ in range(50):
        obs, rew, term, trunc, _ = envs.step(acts)
    assert rew.shape == (3,) and not term.any()
    assert obs[0, 5] == obs[2, 5] and abs(obs[1, 5]) > 1e-3  # the same inputs the same yaw rate; the other turns
    envs.close()


def test_a_vehicle_whose_wheels_slip_runs_the_shipped_controller_as_track_does(short_straight):
    """Slipping wheels: the policy's tracker on the rolling twin reads the plant's state without its spins; the first second of the
    environment's states is track's (its currents stay inside the action space there)."""
    from pathlib import Path

    spec = load_spec(Path(__file__).parent.parent / "models" / "limits" / "four_ds_slip.toml")
    path = short_straight
    env = PathTrackingEnv(spec, path, speed_mps=0.5)
    policy = TrackerPolicy(env)
    env.reset(seed=0)
    states = [env.measurement.q.copy()]
    for _ in range(100):
        env.step(policy())
        states.append(env.measurement.q.copy())
    run = track(spec, reference_of(path, 0.5), "analytic", loop="python")
    assert run.states.shape[1] == 12  # the controller's 8 and the four spins
    np.testing.assert_array_equal(np.array(states), run.states[:101])
