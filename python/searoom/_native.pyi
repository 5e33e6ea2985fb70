"""Native core of searoom (private; use searoom.geometry).

Units: m, m/s, s, rad; x east, y north, angles counter-clockwise from east. ``p = p_O - p_R``,
``v = v_R - v_O``, ``r = r_R + r_O``. Vector arguments are length-2 sequences of numbers; batch
arguments are C-contiguous float64 arrays (``(n, 2)`` vectors or ``(n,)`` scalars) and are
rejected otherwise.
"""

from collections.abc import Iterable
from typing import Any, Final, Literal, final

import numpy as np
from numpy.typing import NDArray

_Vec = tuple[float, float] | list[float] | NDArray[Any]
_F64 = NDArray[np.float64]
# A configuration document: a dict of str, int, float, bool, None, lists and dicts (numpy
# scalars count as numbers); None is the defaults.
_Doc = dict[str, Any] | None

__all__ = [
    "AdaptiveRadius",
    "Batch",
    "Cone",
    "Env",
    "InternalError",
    "InvalidArgumentError",
    "MissingFileError",
    "MultiBatch",
    "MultiEnv",
    "Renderer",
    "ResetNeededError",
    "SearoomError",
    "Vcs",
    "VelocityObstacle",
    "__version__",
    "_panic_for_tests",
    "audit_encounters",
    "collision_distance",
    "contains_batch",
    "cpa",
    "cpa_batch",
    "d_safe",
    "default_audit_config",
    "default_reward_weights",
    "discrete_action_names",
    "encounter_names",
    "family_names",
    "feature_table",
    "generate_scenario",
    "min_distance",
    "min_time_to_collision",
    "relative",
    "reward_term_names",
    "reward_term_table",
    "safe_velocity",
    "shield_mode_names",
    "ship_role_names",
    "time_to_collision",
    "time_to_collision_batch",
]

__version__: Final[str]

class SearoomError(Exception):
    """Base class of every exception searoom raises."""

class InvalidArgumentError(SearoomError, ValueError):
    """An argument was rejected: non-finite, negative, out of range, or of the wrong shape or
    dtype."""

    path: str | None
    """The rejected field (``"shield.rule17.tcpa"``, ``"config.rewards.goal"``,
    ``"scenario.targets[0].ship.length"``), or None when the error names no field."""

class MissingFileError(InvalidArgumentError, FileNotFoundError):
    """A file named as an argument (a scenario or model file) does not exist."""

class ResetNeededError(SearoomError, RuntimeError):
    """The environment must be reset: step was called before reset or after the episode ended."""

class InternalError(SearoomError, RuntimeError):
    """A bug inside searoom (a Rust panic was caught at the boundary)."""

def time_to_collision(p: _Vec, v: _Vec, r: float) -> float:
    """Time to collision (s); 0 when the discs already touch, inf when never."""

def cpa(p: _Vec, v: _Vec) -> tuple[float, float]:
    """Closest point of approach (tcpa (s), dcpa (m))."""

def min_distance(p: _Vec, v: _Vec, horizon: float = ...) -> float:
    """Minimum centre distance (m) over t in [0, horizon]."""

def relative(p_own: _Vec, v_own: _Vec, p_obs: _Vec, v_obs: _Vec) -> tuple[_F64, _F64]:
    """(p_obs - p_own (m), v_own - v_obs (m/s))."""

def time_to_collision_batch(p: _F64, v: _F64, r: _F64) -> _F64:
    """Row-wise time_to_collision: p, v float64 (n, 2), r float64 (n,)."""

def cpa_batch(p: _F64, v: _F64) -> tuple[_F64, _F64]:
    """Row-wise cpa: p, v float64 (n, 2); returns (tcpa (n,), dcpa (n,))."""

def contains_batch(
    kind: Literal["vo", "ivo", "hivo"],
    u: _F64,
    p: _F64,
    v_r: _F64,
    v_o: _F64,
    r: _F64,
    horizon: _F64,
) -> NDArray[np.bool_]:
    """Row-wise membership of u[i] in the cone of kind built from row i of the other columns."""

def d_safe(r_or: float, v_or: float, t: float, a_o_max: float) -> float:
    """Safety distance of eq. 4 (m)."""

def collision_distance(d_ro: float, r_or: float) -> float:
    """Collision distance of eq. 5 (m)."""

def safe_velocity(
    command: _Vec, vcs: Vcs, obstacles: Iterable[VelocityObstacle]
) -> tuple[_F64, dict[str, bool | float]]:
    """Nearest admissible velocity outside every cone (m/s) and its report dict (intervened,
    correction, infeasible, command_admissible, min_ttc_command, min_ttc)."""

def min_time_to_collision(u: _Vec, obstacles: Iterable[VelocityObstacle]) -> float:
    """Minimum time to collision (s) of u over obstacles; inf when none."""

# Test and benchmark hooks: present only in a build with the cargo feature `fault-injection`
# (`make build`); a published wheel has none of them.
def _panic_for_tests(detached: bool = False) -> None:
    """Test-only (fault-injection builds): panics on purpose; the panic surfaces as
    InternalError."""

@final
class Cone:
    """A collision cone in velocity space, possibly truncated at a time horizon."""

    @staticmethod
    def rcc(p: _Vec, r: float, horizon: float = ...) -> Cone:
        """Relative collision cone RCC, apex at the origin."""
    @staticmethod
    def vo(p: _Vec, v_o: _Vec, r: float, horizon: float = ...) -> Cone:
        """VO = ACC of eq. 1, apex v_o."""
    @staticmethod
    def ivo(p: _Vec, v_r: _Vec, v_o: _Vec, r: float, horizon: float = ...) -> Cone:
        """IVO of eq. 2, apex (v_r + v_o) / 2."""
    @property
    def apex(self) -> _F64:
        """Apex (m/s)."""
    @property
    def relative_position(self) -> _F64:
        """p = p_O - p_R (m)."""
    @property
    def radius(self) -> float:
        """Combined radius (m)."""
    @property
    def horizon(self) -> float:
        """Time horizon (s, inf when untruncated)."""
    @property
    def left_leg(self) -> _F64 | None:
        """Unit direction of the left leg l_MO, or None."""
    @property
    def right_leg(self) -> _F64 | None:
        """Unit direction of the right leg l_NO, or None."""
    @property
    def half_angle(self) -> float | None:
        """asin(r / |p|) (rad), or None."""
    @property
    def cutoff(self) -> tuple[_F64, float] | None:
        """Truncation disc (centre (m/s), radius (m/s)), or None."""
    @property
    def is_overlap(self) -> bool:
        """Whether the discs already overlap."""
    def contains(self, u: _Vec) -> bool:
        """Whether u (m/s) lies strictly inside the cone."""
    def time_to_collision(self, u: _Vec) -> float:
        """Time to collision (s) implied by u, ignoring the horizon."""

@final
class VelocityObstacle:
    """The velocity obstacle of one obstacle: VO (eq. 1), IVO (eq. 2) or HIVO (eq. 3)."""

    def __new__(
        cls,
        kind: Literal["vo", "ivo", "hivo"],
        p: _Vec,
        v_r: _Vec,
        v_o: _Vec,
        r: float,
        horizon: float = ...,
    ) -> VelocityObstacle: ...
    @staticmethod
    def vo(p: _Vec, v_o: _Vec, r: float, horizon: float = ...) -> VelocityObstacle:
        """VO of eq. 1."""
    @staticmethod
    def ivo(p: _Vec, v_r: _Vec, v_o: _Vec, r: float, horizon: float = ...) -> VelocityObstacle:
        """IVO of eq. 2."""
    @staticmethod
    def hivo(p: _Vec, v_r: _Vec, v_o: _Vec, r: float, horizon: float = ...) -> VelocityObstacle:
        """HIVO of eq. 3."""
    @property
    def kind(self) -> Literal["vo", "ivo", "hivo"]:
        """'vo', 'ivo' or 'hivo'."""
    @property
    def vo_cone(self) -> Cone | None:
        """The VO cone (kinds 'vo' and 'hivo')."""
    @property
    def ivo_cone(self) -> Cone | None:
        """The IVO cone (kinds 'ivo' and 'hivo')."""
    @property
    def cones(self) -> tuple[Cone, ...]:
        """(cone,) for 'vo' and 'ivo', (vo, ivo) for 'hivo'."""
    def selected(self, u: _Vec) -> Literal["vo", "ivo"]:
        """The cone eq. 3 tests u against."""
    def contains(self, u: _Vec) -> bool:
        """Whether u (m/s) is forbidden."""
    def time_to_collision(self, u: _Vec) -> float:
        """Time to collision (s) of u under this obstacle's assumption."""

@final
class AdaptiveRadius:
    """The adaptive safety radius of eqs. 6-7 with factors k_df, k_tf (> 0)."""

    def __new__(cls, k_df: float = 1.0, k_tf: float = 1.0) -> AdaptiveRadius: ...
    @property
    def k_df(self) -> float:
        """Distance factor of eq. 7."""
    @property
    def k_tf(self) -> float:
        """Time factor of eq. 7."""
    def radius(self, r_or: float, d_safe: float, d_c: float, t_c: float, t: float) -> float:
        """Radius (m), in [r_or, max(r_or, d_safe)]."""

@final
class Vcs:
    """The velocity change space: an annular sector of reachable velocities."""

    def __new__(
        cls,
        heading: float,
        half_width: float,
        speed_lo: float,
        speed_hi: float,
        center: _Vec = ...,
    ) -> Vcs: ...
    @staticmethod
    def from_limits(
        heading: float,
        speed: float,
        speed_min: float,
        speed_max: float,
        accel_max: float,
        decel_max: float,
        yaw_rate_max: float,
        dt: float,
        current: _Vec = ...,
    ) -> Vcs:
        """The VCS reachable within dt (s) under the vessel's limits."""
    @property
    def center(self) -> _F64:
        """Velocity offset (m/s): the current, over ground."""
    @property
    def heading(self) -> float:
        """Heading of the sector's middle (rad)."""
    @property
    def half_width(self) -> float:
        """Heading half-range (rad, at most pi)."""
    @property
    def speed_lo(self) -> float:
        """Lowest speed (m/s)."""
    @property
    def speed_hi(self) -> float:
        """Highest speed (m/s)."""
    @property
    def is_full_circle(self) -> bool:
        """Whether there is no heading limit."""
    def contains(self, u: _Vec) -> bool:
        """Whether u (m/s) is admissible."""
    def contains_batch(self, u: _F64) -> NDArray[np.bool_]:
        """Row-wise contains over float64 (n, 2)."""
    def project(self, u: _Vec) -> _F64:
        """The admissible velocity nearest u (m/s)."""
    def velocity(self, speed: float, offset: float = 0.0) -> _F64:
        """The velocity at speed (m/s) and heading heading + offset (rad)."""
    def sample(self, source: Any, n: int | None = None) -> _F64:
        """Uniform velocities over the sector from a numpy Generator (n of them, or one) or
        from given uniforms in [0, 1] (a pair or float64 (m, 2))."""
    def boundary(self, n: int = 64) -> _F64:
        """Boundary points, counter-clockwise: float64 (2 max(n, 8), 2)."""
    def grid(self, n_speed: int, n_heading: int) -> _F64:
        """Regular grid covering the sector: float64 (n_speed n_heading, 2)."""

def discrete_action_names() -> list[str]:
    """Names of the discrete manoeuvres, by action index."""

def family_names() -> list[str]:
    """The scenario family names."""

def reward_term_names() -> list[str]:
    """Reward term names, in the order the reward sums them."""

def reward_term_table() -> list[tuple[str, str, float]]:
    """The reward terms in summation order: (name, definition, default weight)."""

def shield_mode_names() -> list[str]:
    """The shield modes an environment accepts (``shield=``), ``off`` included."""

def default_reward_weights() -> dict[str, float]:
    """The default reward weights, by term name."""

def feature_table() -> tuple[list[tuple[str, str, str]], list[tuple[str, str, str]]]:
    """The observation feature tables (own, slot), each a list of (name, meaning, scale)."""

def generate_scenario(family: str, seed: int, params: _Doc = None) -> dict[str, Any]:
    """The scenario a family generates for seed (generator params a FamilyParams dict), as a
    dict."""

def ship_role_names() -> list[str]:
    """Names of the codes of state()["roles"], by code."""

def encounter_names() -> list[str]:
    """Names of the codes of state()["encounters"], by code."""

def audit_encounters(
    t: NDArray[np.float64],
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    heading: NDArray[np.float64],
    speed: NDArray[np.float64],
    lengths: NDArray[np.float64],
    radii: NDArray[np.float64],
    config: _Doc = None,
) -> list[dict[str, Any]]:
    """Audits ship 0's encounters with every other ship (config an AuditConfig dict); the
    verdicts."""

def default_audit_config() -> dict[str, float]:
    """The audit's default thresholds."""

@final
class MultiEnv:
    """K learning ships in one world, each behind its own shield (GIL released while it
    steps); `scenario` a multi-agent family, a scenario dict or JSON text, or a file path."""

    def __new__(
        cls,
        scenario: str | dict[str, Any],
        n_agents: int,
        config: _Doc = None,
        shield: _Doc = None,
    ) -> MultiEnv: ...
    def reset(self, seed: int | None = None) -> NDArray[np.float32]:
        """Starts an episode (None: continue the chain); (n_agents, D) observations."""
    def step(
        self,
        continuous: NDArray[np.float64] | None = None,
        discrete: NDArray[np.int64] | None = None,
    ) -> tuple[
        NDArray[np.float32],
        NDArray[np.float64],
        NDArray[np.bool_],
        NDArray[np.bool_],
        list[dict[str, Any] | None],
    ]:
        """Steps every present agent: (obs, rewards, terminated, truncated, infos)."""
    def present(self) -> NDArray[np.bool_]:
        """Per agent: still in the world."""
    def is_over(self) -> bool:
        """Whether the episode has ended for all (or none has begun)."""
    @property
    def seed(self) -> int | None:
        """Seed of the present episode."""
    @property
    def n_agents(self) -> int:
        """Number of agents."""
    @property
    def observation_len(self) -> int:
        """Length of one agent's observation."""
    @property
    def discrete(self) -> bool:
        """Whether actions are discrete."""

@final
class MultiBatch:
    """W multi-agent worlds of K agents as W x K slots with the black-death convention
    (GIL released while they step)."""

    def __new__(
        cls,
        scenario: str | dict[str, Any],
        n_worlds: int,
        n_agents: int,
        config: _Doc = None,
        shield: _Doc = None,
        threads: int = 2,
    ) -> MultiBatch: ...
    def reset(self, seed: int | None = None) -> NDArray[np.float32]:
        """Resets every world (world w with seed + w); (n_slots, D) observations."""
    def step(
        self, actions: NDArray[Any]
    ) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.bool_], NDArray[np.bool_]]:
        """Steps every world: (obs, rewards, dones, closed per world)."""
    def seed(self, w: int) -> int:
        """Seed of world `w`'s present episode."""
    @property
    def n_slots(self) -> int:
        """Worlds times agents."""
    @property
    def n_worlds(self) -> int:
        """Number of worlds."""
    @property
    def n_agents(self) -> int:
        """Agents per world."""
    @property
    def observation_len(self) -> int:
        """Length of one slot's observation."""
    @property
    def discrete(self) -> bool:
        """Whether actions are discrete."""

@final
class Batch:
    """N shielded environments of one configuration and scenario source stepped together
    (GIL released); autoreset "next_step", "same_step" or "disabled"."""

    def __new__(
        cls,
        num_envs: int,
        config: _Doc = None,
        shield: _Doc = None,
        params: _Doc = None,
        scenario: str | dict[str, Any] = "head_on",
        autoreset: str = "next_step",
        threads: int = 0,
    ) -> Batch: ...
    def reset(self, seeds: list[int | None]) -> NDArray[np.float32]:
        """Resets every environment with its seed (None: continue its chain); (N, D)."""
    def reset_masked(self, mask: NDArray[np.bool_], seeds: list[int | None]) -> NDArray[np.float32]:
        """Resets the environments of `mask`; every observation."""
    def set_scenario(self, scenario: str | dict[str, Any]) -> None:
        """Replaces the scenario source from the next reset."""
    def step(
        self, actions: NDArray[Any]
    ) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        """Steps every environment: (obs, rewards, terminated, truncated)."""
    def step_gym(
        self, actions: NDArray[Any]
    ) -> tuple[
        NDArray[np.float32],
        NDArray[np.float64],
        NDArray[np.bool_],
        NDArray[np.bool_],
        dict[str, Any],
        dict[str, Any] | None,
    ]:
        """One step for Gymnasium: (obs, rewards, terminated, truncated, infos, final_info)."""
    def step_sb3(
        self, actions: NDArray[Any]
    ) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.bool_], list[dict[str, Any]]]:
        """One step for stable-baselines3: (obs, rewards, dones, infos)."""
    def gym_infos(self) -> tuple[dict[str, Any], dict[str, Any] | None]:
        """The last step's infos in Gymnasium's vector layout: (infos, final_info)."""
    def ended(self) -> NDArray[np.bool_]:
        """Which environments ended an episode in the last step."""
    def final_obs(self) -> NDArray[np.float32]:
        """Last observations of the environments that ended in the last step."""
    def sb3_infos(self) -> list[dict[str, Any]]:
        """stable-baselines3's per-environment info list of the last step."""
    def state(self, index: int) -> dict[str, Any]:
        """The true state of environment `index`."""
    def seeds(self) -> list[int]:
        """Episode seed of each environment's present episode."""
    @property
    def num_envs(self) -> int:
        """Number of environments."""
    @property
    def observation_len(self) -> int:
        """Length of one observation."""
    @property
    def discrete(self) -> bool:
        """Whether actions are discrete."""
    @property
    def autoreset(self) -> str:
        """The autoreset mode's name."""
    @property
    def threads(self) -> int:
        """Worker threads used above the work threshold."""
    @property
    def parallel(self) -> bool:
        """Whether steps run on the pool."""
    def sensing_range(self, index: int) -> float:
        """The sensing range of environment `index`'s episode (m)."""
    def _inject_panic(self, index: int) -> None:
        """Test-only (fault-injection builds): the next step of environment `index` panics."""
    def _bench_steps(self, steps: int, seed: int) -> float:
        """Benchmark-only (fault-injection builds): `steps` batch steps with random actions
        drawn in Rust; the seconds."""

@final
class Env:
    """The environment core with the VO safety shield (mode off: unshielded). config, shield
    and params are dicts (EnvConfig, ShieldConfig, FamilyParams; None: the defaults)."""

    def __new__(cls, config: _Doc = None, shield: _Doc = None, params: _Doc = None) -> Env: ...
    def set_scenario(self, scenario: str | dict[str, Any]) -> None:
        """Reads a family name, a scenario dict or JSON text, or a file path now, once, for
        later resets."""
    def reset(
        self, scenario: str | dict[str, Any] | None = None, seed: int | None = None
    ) -> NDArray[np.float32]:
        """Starts an episode with `seed` (None continues the last episode's seed chain); the
        first observation. `scenario` (read once) replaces the present one from this episode
        on; None keeps it."""
    @property
    def seed(self) -> int | None:
        """Seed of the last episode started."""
    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """One decision interval: (obs, reward, terminated, truncated, info)."""
    def state(self) -> dict[str, Any]:
        """The true state of every ship and obstacle as numpy arrays."""
    @property
    def observation_len(self) -> int:
        """Length of the observation."""
    @property
    def discrete(self) -> bool:
        """Whether actions are discrete."""
    @property
    def is_over(self) -> bool:
        """Whether the episode has ended (or none has begun)."""
    @property
    def sensing_range(self) -> float:
        """The sensing range of the present episode (m)."""
    def feature_names(self) -> list[str]:
        """Names of every observation feature, in order."""

@final
class Renderer:
    """Pictures of an environment. view: "follow" (centred on own ship, span metres across
    the shorter side) or "fit" (the scenario's bounds, or everything in it); trail_length:
    positions kept per ship (0: none); panel: whether to draw the velocity inset."""

    def __new__(
        cls,
        width: int = 600,
        height: int = 600,
        view: str = "follow",
        span: float = 1000.0,
        trail_length: int = 200,
        panel: bool = True,
    ) -> Renderer: ...
    def record(self, env: Env) -> None:
        """Appends every ship's present position to its trail (after each reset and step)."""
    def clear(self) -> None:
        """Forgets the trails (a new episode)."""
    def render(
        self, env: Env, commanded: _Vec | None = None, executed: _Vec | None = None
    ) -> NDArray[np.uint8]:
        """The present state of env as a new (height, width, 3) uint8 RGB array; commanded
        and executed (m/s over ground) are drawn in the inset when given."""
    def view_transform(self) -> tuple[tuple[float, float], float, tuple[float, float]]:
        """The last picture's world-to-pixel map: (center (m), scale (px/m), origin (px))."""
    def panel_layout(
        self,
    ) -> tuple[tuple[int, int, int, int], float, tuple[float, float]]:
        """The last picture's inset: (rect (x0, y0, x1, y1) px, scale (px per m/s), origin
        (px of zero velocity))."""
    @property
    def width(self) -> int:
        """Image width (px)."""
    @property
    def height(self) -> int:
        """Image height (px)."""
    @property
    def view(self) -> str:
        """The view: "follow" or "fit"."""
    @property
    def span(self) -> float:
        """Metres across the shorter side in the "follow" view."""
    @property
    def trail_length(self) -> int:
        """Positions kept per ship (0: no trails)."""
    @property
    def panel(self) -> bool:
        """Whether the velocity inset is drawn."""
