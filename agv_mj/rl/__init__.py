"""Gymnasium environments (``pip install 'agv-mj[rl]'``): path tracking on either engine.

Importing this module registers ``agv_mj.rl:PathTracking-v0`` with Gymnasium
(its convention), so ``gymnasium.make("agv_mj.rl:PathTracking-v0")`` and
``gymnasium.make_vec(...)`` work without another import.
"""

from __future__ import annotations

ENV_ID = "PathTracking-v0"

try:
    import gymnasium as _gym
except ImportError:  # pragma: no cover - the extra is not installed: the module stays importable
    _gym = None

if _gym is not None and ENV_ID not in _gym.registry:
    _gym.register(id=ENV_ID, entry_point="agv_mj.rl.tracking:PathTrackingEnv")
