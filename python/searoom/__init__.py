"""searoom: an unmanned surface vehicle among maritime traffic, with a velocity-obstacle shield.

``searoom.env`` holds the Gymnasium environment ``SearoomEnv``; importing ``searoom`` registers
its ids (``searoom/HeadOn-v0``, ``searoom/CrossingGiveWay-v0``, ``searoom/CrossingStandOn-v0``,
``searoom/Overtaking-v0``, ``searoom/MultiShip-v0``, ``searoom/Harbour-v0``,
``searoom/Imazu-v0``, ``searoom/Mixed-v0``) with Gymnasium. ``searoom.geometry`` holds the
velocity-obstacle geometry (time to collision, CPA, VO/IVO/HIVO cones, ``d_safe``, the adaptive
safety radius, the velocity change space and safe-velocity selection). ``searoom.exceptions``
holds the exception classes. ``searoom.vector`` holds the Gymnasium batch and builds the
stable-baselines3 one of ``searoom.sb3`` (imported on first use: stable-baselines3 imports
torch). ``searoom.evaluation`` runs and reports the evaluation suite; ``python -m
searoom.geometry_tour`` prints worked examples of the geometry.
"""

from searoom import geometry
from searoom._native import __version__
from searoom._registration import ENV_IDS, register_envs
from searoom.env import SearoomEnv
from searoom.exceptions import (
    InternalError,
    InvalidArgumentError,
    ResetNeededError,
    SearoomError,
)

register_envs()

__all__ = [
    "ENV_IDS",
    "InternalError",
    "InvalidArgumentError",
    "ResetNeededError",
    "SearoomEnv",
    "SearoomError",
    "__version__",
    "geometry",
]
