"""The Gymnasium environment: a thin layer over the Rust core (``searoom._native.Env``)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from searoom import _native
from searoom._env_doc import fill_env_doc
from searoom.exceptions import InvalidArgumentError, ResetNeededError
from searoom.render import HumanWindow, native_renderer, require_display

__all__ = ["DISCRETE_ACTIONS", "FAMILIES", "SHIELD_MODES", "SearoomEnv", "generate_scenario"]

FAMILIES: tuple[str, ...] = tuple(_native.family_names())
"""Scenario family names (each also with the suffix ``_rough``)."""

DISCRETE_ACTIONS: tuple[str, ...] = tuple(_native.discrete_action_names())
"""Names of the discrete manoeuvres, by action index."""

SHIELD_MODES: tuple[str, ...] = tuple(_native.shield_mode_names())
"""The shield modes of ``shield=`` (``off`` for none), as the native module names them."""

_ACTION_TYPES = ("continuous", "discrete")
_INFLATIONS = ("d_safe", "adaptive", "none", "tracked")
_RENDER_MODES = ("human", "rgb_array")


class SearoomEnv(gym.Env, EzPickle):
    """
    ## Description

    An unmanned surface vehicle (own ship) must reach a goal among maritime traffic and static
    obstacles while following the COLREGs. Every command of the policy passes through a
    velocity-obstacle (VO) safety shield (modes `vo`, `ivo`, `hivo` of eqs. 1-3, radius
    inflated by `d_safe` of eq. 4 plus each contact track's confidence bound, or the adaptive
    rule of eqs. 6-7, optional COLREG side rules
    and the Rule 17 stand-on hold), which moves the commanded velocity to the nearest safe
    admissible one. The simulation (vessel dynamics, traffic behaviours, sensing, shield,
    observation and reward) runs in Rust; this class only converts.

    Frame: x east, y north, headings counter-clockwise from east; "port" is counter-clockwise
    (left), "starboard" clockwise (right).

    ## Action Space

    `action_type="continuous"` (default): `Box(-1, 1, (2,), float32)`, `[a_speed, a_heading]`
    inside the velocity change space (VCS, the velocities reachable in one decision interval):

    - `a_speed`: -1 the slowest reachable speed through the water, +1 the fastest, linear in
      between;
    - `a_heading`: +1 the **port** edge of the reachable headings (turn left), -1 the
      **starboard** edge (turn right), 0 the middle of the sector.

    Actions must be float32 or float64 arrays of shape (2,) with finite values in [-1, 1];
    anything else raises `InvalidArgumentError` (nothing is clipped).

    `action_type="discrete"`: `Discrete({n_discrete})`, manoeuvres relative to holding the
    present speed and heading ("small" a third of the reachable turn, "large" the whole of
    it; "faster"/"slower" the fastest/slowest reachable speed), each clamped into the VCS:

    {discrete_table}

    ## Observation Space

    `Box(-1, 1, (12 + 15 K,), float32)` with `K = k_obstacles` (default 8): 12 own-ship
    features, then K obstacle slots of 15 features each, the most dangerous first (collision
    course by TTC, then the COLREG risk gate by TCPA, then by gap), zero-padded (mask 0).
    Every feature is divided by its scale and clamped into [-1, 1]. "Own frame": forward along
    own heading, port 90 degrees counter-clockwise of it. `speed_max` and `yaw_rate_max` are
    own ship's, `sensing_range` the episode's (default: the scenario's COLREG release range),
    `t_max` the scenario's COLREG risk horizon. Names of every entry:
    `env.unwrapped.feature_names`.

    Own ship:

    {own_table}

    Each obstacle slot (ships sensed within the sensing range; static obstacles as their most
    dangerous shield disc, at most one per obstacle):

    {slot_table}

    ## Rewards

    `reward = sum(weight * term)`; each weighted term is in `info["reward_terms"]` (they sum
    to the reward), the unweighted ones in `info["reward_terms_raw"]`. Weights are set with
    `reward_weights={{name: weight}}` (finite, >= 0; unnamed terms keep their defaults).

    {reward_table}

    `info["cost"]` (safety-gymnasium convention) is 1 on a step with a collision, a near miss
    or a rule violation (`info["violations"]`: `rule14` a port turn head-on, `rule15`
    crossing ahead, `rule16` a port turn as give-way in a crossing, `rule17` not keeping
    course and speed as stand-on), else 0.

    ## Starting State

    A scenario drawn from the family (or read from the scenario given) with the episode's
    seed: own ship at its start with its initial velocity, targets placed so that the designed
    encounter is at risk (TCPA = T, DCPA within the risk gate), the goal on own ship's course.

    ## Episode End

    - Termination: a collision (unless `terminate_on_collision=False`), the goal reached, or
      own ship out of the scenario's bounds.
    - Truncation: the scenario's time limit (4 T for the encounter families), done by the
      environment itself (the registered ids add no `TimeLimit`).

    ## Info

    `reward_terms`, `reward_terms_raw`, `cost`, `violations`; `shield`: `intervened`,
    `commanded`, `executed` (velocities over ground, m/s), `correction` (m/s), `infeasible`,
    `rules_relaxed`, `stand_on_held`, `min_ttc_before`, `min_ttc_after` (s), `n_cones`,
    `n_rules`, `max_inflation` (m: the largest confidence bound the `tracked` inflation
    added to a cone, 0 for exact contacts and the other inflations); events: `collision`,
    `collisions`, `near_miss`, `near_misses`, `goal_reached`, `out_of_bounds`, `time_limit`,
    `goal_distance` (m), `step`, `time` (s);
    `min_clearance` (m): the smallest surface gap to any target ship at the end of the step
    (centre distance minus both collision radii, negative on overlap, inf without targets);
    `min_dcpa` (m): the smallest DCPA over the targets still approaching (tcpa > 0, inf when
    none).

    ## Rendering

    `render_mode="rgb_array"`: `render()` returns the present state as a new
    `(height, width, 3)` uint8 RGB array, drawn in Rust (`searoom-render`, about a
    millisecond at 600 x 600): water, the scenario's box, static obstacles, every ship as an
    oriented hull to scale with its collision disc (hulls of small craft are drawn at least
    12 px long), a velocity line, a trail of its last `render_trail` positions, own ship's
    goal, own ship's encounter role with each ship (head-on, give-way, stand-on, overtaking,
    overtaken), a scale bar and the time. North is up. The inset (top right, `render_panel`)
    is the velocity space of the paper's figure 2: own ship's VCS for the coming interval
    (green), the cones of the sensed contacts (the shield's kind and horizon, VO when the
    shield is off; combined hull radius without the shield's inflation, and the full horizon
    where a stand-on hold truncates a cone earlier; VO parts red, IVO parts orange), own
    present velocity (dot), and the last step's commanded (blue ring) and executed (magenta
    dot) velocities.

    `render_mode="human"`: the same picture in a pygame window, updated on every `reset` and
    `step` at most `metadata["render_fps"]` times per second; `render()` returns None.
    Without a display (no `DISPLAY`/`WAYLAND_DISPLAY` on Linux, or SDL's `dummy` driver) the
    constructor raises `InvalidArgumentError` saying so.

    Trails are recorded on every step while a render mode is set, so a video shows them
    whenever `render()` is called. Rendering reads the state only: an episode is the same
    with and without it. Videos: `gymnasium.wrappers.RecordVideo` (at
    `metadata["render_fps"]` = {render_fps} frames per second), or
    `searoom.render.write_video(frames, "episode.mp4")` (MP4 or GIF by the suffix).

    ## Arguments

    ```python
    import gymnasium as gym
    import searoom
    env = gym.make("searoom/HeadOn-v0", shield="hivo", action_type="continuous")
    ```

    - `scenario`: a family name ({families}, each also with `_rough`), a scenario dict, or
      a path to a JSON/TOML scenario or a trafficgen situation file (a regular file; read
      once, here: later edits of the file do not change the episodes). `reset(options=
      {{"scenario": ...}})` takes the same for one episode and onwards (a file read then).
    - `shield="hivo"`: `"vo"`, `"ivo"`, `"hivo"` or `"off"` (unshielded; the TTCs are still
      reported).
    - `action_type="continuous"` or `"discrete"`.
    - `k_obstacles=8`: obstacle slots K; `sensing_range=None` (m; default the scenario's
      COLREG release range).
    - `n_ships=8`: target ships of `multi_ship`; `family_params`: further generator
      parameters (`behaviour`, `rough`, `imazu_case`, `own_preset`).
    - `terminate_on_collision=True`.
    - `reward_weights`: a dict of term weights; `colreg_rewards`: thresholds of the COLREG
      terms (`clear_turn_deg`, `early_fraction`, `port_tolerance_deg`, `keep_heading_deg`,
      `keep_speed_fraction`, `stand_on_act_tcpa`); `audit_config`: the thresholds of the
      encounter audit that the `encounter` term judges by (the keys of
      `searoom.colregs.AUDIT_DEFAULTS`, its defaults).
    - `shield_horizon=120` (s), `inflation="tracked"` (`d_safe` plus a confidence bound of
      each contact's track, so `d_safe` itself on exact sensing; see docs/safety.md), or
      `"d_safe"`, `"adaptive"`, `"none"`,
      `colreg_constraints=True`; `shield_config`: any other shield field (e.g.
      `tracked_confidence`, `tracked_lookahead`).
    - `render_mode=None`: `"rgb_array"` or `"human"` (see Rendering).
    - `render_size=(600, 600)`: `(width, height)` of the picture (px, each 1 to 16384).
    - `render_view="follow"`: centred on own ship, `render_span` metres across the
      picture's shorter side; `"fit"`: the scenario's bounds (or everything in it).
    - `render_span=1000` (m), `render_trail=200` (positions per ship; 0: no trails),
      `render_panel=True` (the velocity inset).

    Unknown arguments raise `TypeError` listing the valid ones; bad values raise
    `InvalidArgumentError` naming the field.

    ## Vectorized environment

    `gymnasium.make_vec(id, num_envs=N)` builds `searoom.vector.SearoomVectorEnv`: N
    environments stepped together in Rust (in parallel, GIL released), NEXT_STEP autoreset
    by default (with a `render_mode`, a `SyncVectorEnv` of rendering environments instead).
    For stable-baselines3, `searoom.vector.make_sb3_vec_env(id, N, seed)` builds
    the native `SearoomVecEnv`. Environment i of a batch reset with `seed` runs the episodes
    of this class reset with `seed + i` (and then without a seed). The environment also
    pickles (it rebuilds itself from its arguments), so `SubprocVecEnv` works too.

    ## Version History

    - v0: initial version; render modes `rgb_array` and `human`.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": list(_RENDER_MODES), "render_fps": 10}

    _ARGS: ClassVar[tuple[str, ...]] = (
        "scenario",
        "shield",
        "action_type",
        "k_obstacles",
        "sensing_range",
        "n_ships",
        "family_params",
        "terminate_on_collision",
        "reward_weights",
        "colreg_rewards",
        "audit_config",
        "shield_horizon",
        "inflation",
        "colreg_constraints",
        "shield_config",
        "render_mode",
        "render_size",
        "render_view",
        "render_span",
        "render_trail",
        "render_panel",
    )

    def __init__(
        self,
        scenario: str | os.PathLike[str] | Mapping[str, Any] = "head_on",
        *,
        shield: str = "hivo",
        action_type: str = "continuous",
        k_obstacles: int = 8,
        sensing_range: float | None = None,
        n_ships: int = 8,
        family_params: Mapping[str, Any] | None = None,
        terminate_on_collision: bool = True,
        reward_weights: Mapping[str, float] | None = None,
        colreg_rewards: Mapping[str, Any] | None = None,
        audit_config: Mapping[str, float] | None = None,
        shield_horizon: float = 120.0,
        inflation: str = "tracked",
        colreg_constraints: bool = True,
        shield_config: Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (600, 600),
        render_view: str = "follow",
        render_span: float = 1000.0,
        render_trail: int = 200,
        render_panel: bool = True,
        **unknown: Any,
    ) -> None:
        if unknown:
            raise TypeError(
                f"SearoomEnv got unknown argument(s) {sorted(unknown)}; valid: {list(self._ARGS)}"
            )
        if render_mode is not None and render_mode not in _RENDER_MODES:
            raise InvalidArgumentError(
                f"render_mode={render_mode!r}: expected None or one of {_RENDER_MODES}"
            )
        self._renderer = native_renderer(
            render_size, render_view, render_span, render_trail, render_panel
        )
        # Pickled as these arguments (the native object does not pickle): a copy rebuilds
        # itself from them, with the scenario as given (a file is read again).
        given = {name: value for name, value in locals().items() if name in self._ARGS}
        EzPickle.__init__(self, **given)
        # The native environment's configuration: every argument but the scenario (set
        # below) and the render arguments (the renderer's).
        config = {n: v for n, v in given.items() if n != "scenario" and not n.startswith("render_")}
        self._native = _native.Env(*native_config(**config))
        # Read once, here (a file too): resets use what was read, as a vector env does.
        self._native.set_scenario(_scenario_source(scenario))
        self.render_mode = render_mode
        # The last step's (commanded, executed) velocities, for the inset.
        self._velocities: tuple[Any, Any] | None = None
        self._window: Any = None
        if render_mode == "human":
            require_display()
        self.observation_space, self.action_space = spaces_for(
            self._native.observation_len, action_type
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an episode. `options={"scenario": ...}` (a family name, a scenario dict or a
        file path) replaces the scenario for this and later episodes. `seed` (an int in
        [0, 2**64)) is the episode seed itself; a reset without one continues a fixed chain
        from the last episode's seed (the first unseeded reset draws from `np_random`), so one
        seed fixes every later episode too, as in a batch (`searoom.vector`)."""
        if seed is not None:
            seed = episode_seed(seed)
        super().reset(seed=seed)
        options = _mapping("options", options, nesting=False)
        unknown = set(options) - {"scenario"}
        if unknown:
            raise InvalidArgumentError(
                f"unknown reset option(s) {sorted(unknown)}; valid: ['scenario']"
            )
        scenario = None
        if "scenario" in options:
            scenario = _scenario_source(options["scenario"])
        if seed is not None:
            native_seed: int | None = seed
        elif self._native.seed is None:
            native_seed = int(self.np_random.integers(0, 2**63 - 1))
        else:
            native_seed = None  # continues this environment's seed chain
        obs = self._native.reset(scenario, native_seed)
        if self.render_mode is not None:
            self._velocities = None
            self._renderer.clear()
            self._renderer.record(self._native)
            if self.render_mode == "human":
                self.render()
        return obs, {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One decision interval; raises `ResetNeededError` before `reset` or after the end."""
        out = self._native.step(unmasked("action", action))
        if self.render_mode is not None:
            shield = out[4]["shield"]
            self._velocities = (shield["commanded"], shield["executed"])
            self._renderer.record(self._native)
            if self.render_mode == "human":
                self.render()
        return out

    def state(self) -> dict[str, Any]:
        """The true state as numpy arrays. Ships (own ship first): `ids` (uint32), `roles`
        (uint8 codes of `ship_role_names()`), `encounters` (uint8, own ship's held role with
        each ship, codes of `encounter_names()`), `x`, `y` (m), `headings` (rad, ENU),
        `speeds` (m/s through the water), `yaw_rates` (rad/s), `vx`, `vy` (m/s over ground),
        `lengths`, `beams`, `collision_radii` (m). Obstacles: outline discs `disc_obstacles`,
        `disc_x`, `disc_y`, `disc_radii`; polygons `polygon_obstacles`, `polygon_starts`
        (vertex offsets, one more than polygons), `polygon_x`, `polygon_y`. Also `time` (s),
        `goal` (x, y) and `goal_radius` (m)."""
        return self._native.state()

    @property
    def feature_names(self) -> list[str]:
        """Names of every observation entry."""
        return self._native.feature_names()

    @property
    def sensing_range(self) -> float:
        """The sensing range of the present episode (m); raises `ResetNeededError` before
        the first `reset` (the range is the episode's)."""
        if self._native.seed is None:
            raise ResetNeededError("sensing_range: call reset first; the range is the episode's")
        return self._native.sensing_range

    def render(self) -> np.ndarray | None:
        """The present state as an `(H, W, 3)` uint8 array (`render_mode="rgb_array"`), shown
        in the window (`"human"`, returns None), or None without a render mode. Raises
        `ResetNeededError` before the first `reset`."""
        if self.render_mode is None:
            gym.logger.warn(
                "SearoomEnv.render() without a render mode; pass render_mode='rgb_array' or "
                "'human' to the constructor"
            )
            return None
        commanded, executed = self._velocities or (None, None)
        frame = self._renderer.render(self._native, commanded, executed)
        if self.render_mode == "rgb_array":
            return frame
        if self._window is None:
            r = self._renderer
            self._window = HumanWindow(r.width, r.height, self.metadata["render_fps"])
        self._window.show(frame)
        return None

    def close(self) -> None:
        """Closes the window of `render_mode="human"`, if one is open."""
        if self._window is not None:
            self._window.close()
            self._window = None
        super().close()


SearoomEnv.__doc__ = fill_env_doc(
    SearoomEnv.__doc__ or "", render_fps=SearoomEnv.metadata["render_fps"]
)


MAX_NESTING = 64
"""Deepest nesting of dicts and lists in an argument (a scenario is about 5 deep); deeper
input is refused before anything recurses through it."""


def _field_error(path: str, message: str) -> InvalidArgumentError:
    """InvalidArgumentError with `path` as its field path (as the native errors have)."""
    error = InvalidArgumentError(message)
    error.path = path
    return error


def _check_nesting(name: str, value: Any) -> None:
    """InvalidArgumentError naming `name` if `value` nests dicts/lists beyond MAX_NESTING
    (walked without recursion, so any depth is answered, a cycle too)."""
    stack = [(value, 0)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, Mapping):
            children: Any = item.values()
        elif isinstance(item, list | tuple):
            children = item
        else:
            continue
        if depth >= MAX_NESTING:
            raise _field_error(name, f"{name}: nested more than {MAX_NESTING} levels deep")
        stack.extend((child, depth + 1) for child in children)


def _mapping(name: str, value: Any, nesting: bool = True) -> dict[str, Any]:
    """`value` (None or a mapping) as a dict, else InvalidArgumentError naming `name`;
    `nesting` checks its depth too (options leave that to each option's own check)."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise _field_error(
            name, f"{name}={value!r:.80}: expected a dict (or None), got {type(value).__name__}"
        )
    if nesting:
        _check_nesting(name, value)
    return dict(value)


def unmasked(name: str, action: Any) -> Any:
    """`action` with a numpy masked array taken as its data when nothing is masked; one with
    masked entries is rejected (their hidden values are no action)."""
    if isinstance(action, np.ma.MaskedArray):
        if np.ma.is_masked(action):
            raise InvalidArgumentError(
                f"{name} is a masked array with {int(np.ma.count_masked(action))} masked "
                "entries; pass plain values"
            )
        return action.data
    return action


def _scenario_source(scenario: Any) -> str | dict[str, Any]:
    """The native reset's scenario argument: a family name, a scenario dict, JSON text or a
    file path."""
    if isinstance(scenario, Mapping):
        _check_nesting("scenario", scenario)
        return dict(scenario)
    if isinstance(scenario, os.PathLike):
        return os.fspath(scenario)
    if isinstance(scenario, str):
        return scenario
    raise InvalidArgumentError(
        "scenario must be a family name, a scenario dict or a file path, got "
        f"{type(scenario).__name__}"
    )


def native_config(
    *,
    shield: str,
    action_type: str,
    k_obstacles: int,
    sensing_range: float | None,
    n_ships: int,
    family_params: Mapping[str, Any] | None,
    terminate_on_collision: bool,
    reward_weights: Mapping[str, float] | None,
    colreg_rewards: Mapping[str, Any] | None,
    audit_config: Mapping[str, float] | None,
    shield_horizon: float,
    inflation: str,
    colreg_constraints: bool,
    shield_config: Mapping[str, Any] | None,
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """The native (config, shield, params) dicts of the environment arguments, with the string
    choices checked here (the Rust side checks every value, and names the field)."""
    if shield not in SHIELD_MODES:
        raise InvalidArgumentError(f"shield={shield!r}: expected one of {SHIELD_MODES}")
    if action_type not in _ACTION_TYPES:
        raise InvalidArgumentError(f"action_type={action_type!r}: expected one of {_ACTION_TYPES}")
    if inflation not in _INFLATIONS:
        raise InvalidArgumentError(f"inflation={inflation!r}: expected one of {_INFLATIONS}")
    config = {
        "k_obstacles": k_obstacles,
        "sensing_range": sensing_range,
        "action": action_type,
        "terminate_on_collision": terminate_on_collision,
        "rewards": _mapping("reward_weights", reward_weights),
        "colreg_rewards": _mapping("colreg_rewards", colreg_rewards),
        "audit": _mapping("audit_config", audit_config),
    }
    shield_cfg = _mapping("shield_config", shield_config)
    params = _mapping("family_params", family_params)
    # A field with an argument of its own would be overridden by that argument: refused, so
    # that no value given is silently dropped.
    for given, field, argument in (
        (shield_cfg, "mode", "shield"),
        (shield_cfg, "horizon", "shield_horizon"),
        (shield_cfg, "inflation", "inflation"),
        (shield_cfg, "colreg", "colreg_constraints"),
        (params, "n_ships", "n_ships"),
    ):
        if field in given:
            name = "shield_config" if given is shield_cfg else "family_params"
            raise _field_error(
                f"{name}.{field}",
                f"{name}[{field!r}]: set it with the argument {argument}= instead",
            )
    shield_cfg.update(
        mode=shield, horizon=shield_horizon, inflation=inflation, colreg=colreg_constraints
    )
    params["n_ships"] = n_ships
    return config, shield_cfg, params


def spaces_for(obs_len: int, action_type: str) -> tuple[spaces.Box, spaces.Space[Any]]:
    """The observation and action spaces of one environment."""
    observation_space = spaces.Box(-1.0, 1.0, (obs_len,), np.float32)
    if action_type == "discrete":
        return observation_space, spaces.Discrete(len(DISCRETE_ACTIONS))
    return observation_space, spaces.Box(-1.0, 1.0, (2,), np.float32)


def episode_seed(seed: Any) -> int:
    """`seed` checked as an episode seed: an int in [0, 2**64)."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise InvalidArgumentError(f"seed must be an int, got {type(seed).__name__}")
    if not 0 <= int(seed) < 2**64:
        raise InvalidArgumentError(f"seed={seed} is outside [0, 2**64)")
    return int(seed)


def generate_scenario(family: str, seed: int, **params: Any) -> dict[str, Any]:
    """The scenario `family` generates for `seed` (with generator `params` such as `n_ships`),
    as a dict that `SearoomEnv(scenario=...)` and `reset(options={"scenario": ...})` accept."""
    return _native.generate_scenario(family, seed, params)
