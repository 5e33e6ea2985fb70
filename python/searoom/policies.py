"""Policies for rollouts and evaluation, all batched over the first axis of the observation.

- ``random``: uniform actions, a pure function of (episode seed, step), so an episode is the
  same whether it runs alone or in a batch.
- ``goal``: straight to the goal at the fastest reachable speed, ignoring traffic.
- ``vo``: the classical velocity-obstacle planner with COLREG constraints and no learning,
  as the paper describes it (see `VoPlanner`).
- a saved stable-baselines3 model (``.zip``), deterministic, run with whichever shield the
  environment is given (so "trained unshielded, deployed shielded" is ``--shield hivo``).
  Loading one never unpickles: not its pickled entries (rebuilt from their readable fields)
  and not a ``vecnormalize.pkl`` beside it unless named (``vecnormalize=``).
"""

from __future__ import annotations

import json
import math
import os
import re
import warnings
import zipfile
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any

import numpy as np

from searoom.env import DISCRETE_ACTIONS
from searoom.env import SHIELD_MODES as ENV_SHIELD_MODES
from searoom.exceptions import InvalidArgumentError, MissingFileError

__all__ = [
    "BUILTIN_POLICIES",
    "GoalPolicy",
    "ModelPolicy",
    "Policy",
    "RandomPolicy",
    "VoPlanner",
    "load_policy",
]

BUILTIN_POLICIES = ("random", "goal", "vo")
#: How a policy can be deployed: the environment's shield modes, and ``colreg``, the ``hivo``
#: shield with its COLREG manoeuvre setting (``shield_config={"colreg_manoeuvre": {}}``),
#: which keeps the executed velocity inside the COLREG-admissible set of each encounter.
SHIELD_MODES = (*ENV_SHIELD_MODES, "colreg")


def shield_kwargs(shield: str) -> dict[str, Any]:
    """The environment arguments of a deployment shield of `SHIELD_MODES`."""
    if shield not in SHIELD_MODES:
        raise InvalidArgumentError(f"shield {shield!r}: expected one of {SHIELD_MODES}")
    if shield == "colreg":
        return {
            "shield": "hivo",
            "colreg_constraints": True,
            "shield_config": {"colreg_manoeuvre": {}},
        }
    return {"shield": shield}


# Own-ship observation entries (see the feature table in `SearoomEnv`'s docstring).
_GOAL_SIN, _GOAL_COS, _VCS_MID, _VCS_HALF = 2, 3, 9, 10


class Policy(ABC):
    """Maps a batch of observations to a batch of actions.

    `name` is what logs record; `env_kwargs` are environment arguments the policy needs
    (the shield mode among them), merged over the caller's.
    """

    name: str = "policy"
    env_kwargs: dict[str, Any]
    #: The deployment shield asked for (`SHIELD_MODES`), None for the environment's default.
    shield_name: str | None = None

    def __init__(self, action_type: str = "continuous") -> None:
        self.action_type = action_type
        self.env_kwargs = {"action_type": action_type}

    @abstractmethod
    def act(self, obs: np.ndarray, seeds: np.ndarray, step: int) -> np.ndarray:
        """Actions for `obs` (N, obs_len); `seeds` (N,) are the episodes' seeds, `step` the
        index of the step about to be taken."""


def _splitmix64(x: np.ndarray) -> np.ndarray:
    """A counter-based hash (SplitMix64's finaliser) on uint64 arrays; wraps by design."""
    x = x + np.uint64(0x9E3779B97F4A7C15)
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def _uniform(seeds: np.ndarray, step: int, stream: int) -> np.ndarray:
    """Uniform [0, 1) numbers, one per seed, a function of (seed, step, stream) only."""
    key = seeds.astype(np.uint64) * np.uint64(0x100000001B3) + np.uint64(step * 4 + stream)
    bits = _splitmix64(_splitmix64(key)) >> np.uint64(11)
    return bits.astype(np.float64) / float(1 << 53)


class RandomPolicy(Policy):
    """Uniform actions: continuous in [-1, 1]^2 or a uniform manoeuvre index."""

    name = "random"

    def act(self, obs: np.ndarray, seeds: np.ndarray, step: int) -> np.ndarray:
        if self.action_type == "discrete":
            u = _uniform(seeds, step, 0)
            return np.minimum(
                (u * len(DISCRETE_ACTIONS)).astype(np.int64), len(DISCRETE_ACTIONS) - 1
            )
        a = np.stack([_uniform(seeds, step, 0), _uniform(seeds, step, 1)], axis=1)
        return (2.0 * a - 1.0).astype(np.float32)


def goal_actions(obs: np.ndarray, action_type: str = "continuous") -> np.ndarray:
    """Head for the goal at the fastest reachable speed: the reachable heading nearest the
    goal's bearing (a proportional map onto the VCS heading sector, +1 its port edge)."""
    bearing = np.arctan2(obs[:, _GOAL_SIN], obs[:, _GOAL_COS])  # goal minus own heading
    mid = obs[:, _VCS_MID] * math.pi
    half = np.maximum(obs[:, _VCS_HALF] * math.pi, 1e-6)
    turn = np.clip((bearing - mid) / half, -1.0, 1.0)
    if action_type == "discrete":
        idx = np.full(len(obs), DISCRETE_ACTIONS.index("faster"), dtype=np.int64)
        for side in ("port", "starboard"):
            sign = 1.0 if side == "port" else -1.0
            idx[sign * turn > 1 / 6] = DISCRETE_ACTIONS.index(f"{side}_small")
            idx[sign * turn > 2 / 3] = DISCRETE_ACTIONS.index(f"{side}_large")
        return idx
    return np.stack([np.ones(len(obs)), turn], axis=1).astype(np.float32)


class GoalPolicy(Policy):
    """Straight to the goal, ignoring traffic (whatever shield the environment has)."""

    name = "goal"

    def act(self, obs: np.ndarray, seeds: np.ndarray, step: int) -> np.ndarray:
        return goal_actions(obs, self.action_type)


class VoPlanner(Policy):
    """The classical velocity-obstacle planner with COLREG constraints, no learning.

    The environment's shield is the paper's planner: it takes the commanded velocity, builds
    a HIVO cone (eq. 3) per sensed ship, inflated by `d_safe` (eq. 4), plus a VO per static
    disc, adds the COLREG passing-side wedges (head-on, give-way, overtaking) and the Rule 17
    stand-on hold, and selects the admissible velocity in the velocity change space outside
    every cone nearest the command. So this planner is the goal-seeking command of
    `GoalPolicy` passed through `shield="hivo"` with `colreg_constraints=True` (or the `vo`
    / `ivo` cones when asked for).
    """

    name = "vo"

    def __init__(self, action_type: str = "continuous", shield: str = "colreg") -> None:
        super().__init__(action_type)
        if shield == "off":
            raise InvalidArgumentError(
                "policy 'vo' is the shield's planner and needs a shield mode (vo, ivo or hivo), "
                "not 'off'; use policy 'goal' for the unshielded goal-seeking command"
            )
        self.shield_name = shield
        self.env_kwargs.update(shield_kwargs("colreg"))
        if shield != "colreg":
            # The planner keeps its COLREG manoeuvre setting over the cones asked for.
            self.env_kwargs["shield"] = shield

    def act(self, obs: np.ndarray, seeds: np.ndarray, step: int) -> np.ndarray:
        return goal_actions(obs, self.action_type)


MAX_MODEL_BYTES = 1 << 30
"""Bound on a model zip's members' declared sizes together (a PPO of two 64-unit layers is
about 150 kB): zipfile never expands a member beyond its declared size, so this bounds what
loading reads."""
MAX_MODEL_MEMBERS = 1000
MAX_TEXT_BYTES = 64 << 20
"""Bound on a model's ``data`` document and a ``vecnormalize.json``."""
# What zipfile can expand; another method would raise NotImplementedError deep in the load.
_ZIP_METHODS = {
    zipfile.ZIP_STORED: "stored",
    zipfile.ZIP_DEFLATED: "deflated",
    zipfile.ZIP_BZIP2: "bzip2",
    zipfile.ZIP_LZMA: "lzma",
}
OBS_NORMALIZATION = "vecnormalize.json"
"""The observation statistics `training/train.py` writes beside ``model.zip`` (format
``searoom.vecnormalize/1``): plain JSON, read by default."""
_VECNORM_FORMAT = "searoom.vecnormalize/1"


def _regular_file(path: Path, what: str) -> None:
    """Rejects a missing path or anything but a regular file (a FIFO would block reading)."""
    if not path.exists():
        raise MissingFileError(f"{what} {str(path)!r}: no such file")
    if not path.is_file():
        raise InvalidArgumentError(f"{what} {str(path)!r}: not a regular file")


def _model_data(path: Path) -> dict[str, Any]:
    """The ``data`` document of a stable-baselines3 zip, after checking the archive's members
    (count, compression methods, declared sizes) so that a hostile file is refused before
    anything is expanded."""

    def bad(why: str) -> InvalidArgumentError:
        return InvalidArgumentError(f"policy {path}: not a stable-baselines3 model file ({why})")

    try:
        with zipfile.ZipFile(path) as z:
            members = z.infolist()
            if len(members) > MAX_MODEL_MEMBERS:
                raise bad(f"{len(members)} members, at most {MAX_MODEL_MEMBERS}")
            for m in members:
                if m.compress_type not in _ZIP_METHODS:
                    raise bad(f"member {m.filename!r} uses compression method {m.compress_type}")
            total = sum(m.file_size for m in members)
            if total > MAX_MODEL_BYTES:
                raise bad(
                    f"its members expand to {total} bytes, more than the bound of {MAX_MODEL_BYTES}"
                )
            try:
                info = z.getinfo("data")
            except KeyError:
                raise bad("no 'data' member") from None
            if info.file_size > MAX_TEXT_BYTES:
                raise bad(f"'data' is {info.file_size} bytes, at most {MAX_TEXT_BYTES}")
            data = json.loads(z.read(info).decode("utf-8"))
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, ValueError) as e:
        # ValueError: bad JSON or UTF-8; BadZipFile also for a bad CRC.
        raise bad(str(e) or type(e).__name__) from None
    except RecursionError:
        raise bad("'data' is nested too deeply") from None
    if not isinstance(data, dict):
        raise bad(f"'data' is a JSON {type(data).__name__}, not an object")
    return data


def _model_algo(path: Path, data: dict[str, Any]) -> str:
    """The algorithm that saved `path`: the run folder's config.yml, else the zip's policy
    (`data`)."""
    config = path.parent / "config.yml"
    if config.is_file() and config.stat().st_size <= MAX_TEXT_BYTES:
        import yaml

        try:
            algo = yaml.safe_load(config.read_text())["algo"]
            if algo in ("ppo", "sac", "dqn"):
                return algo
        except (yaml.YAMLError, KeyError, TypeError, ValueError, RecursionError):
            pass  # not train.py's config: the zip says
    policy_class = data.get("policy_class")
    module = str(policy_class.get("__module__", "")) if isinstance(policy_class, dict) else ""
    for algo in ("sac", "dqn"):
        if f".{algo}." in module:
            return algo
    return "ppo"


_ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "SiLU", "GELU", "Sigmoid", "Mish")
_CLASS_REPR = re.compile(r"^<class '([\w.]+)'>$")


def _model_objects(path: Path, data: dict[str, Any], algo: str) -> dict[str, Any]:
    """Stand-ins for every pickled entry of a model's `data`, so that stable-baselines3 loads
    it without unpickling anything (cloudpickle would run whatever code an entry names).

    The stand-ins are built from the readable fields stable-baselines3 writes beside each
    pickle and from what a searoom model can be: a Box(-1, 1) observation, a Box(-1, 1, (2,))
    or Discrete action, an MLP policy of the algorithm, a whitelisted activation. Schedules
    and rollout state are training-only and replaced by constants. An entry of any other kind
    is refused."""
    from gymnasium import spaces
    from stable_baselines3.common import buffers, policies
    from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
    from stable_baselines3.dqn.policies import DQNPolicy
    from stable_baselines3.sac.policies import SACPolicy
    from torch import nn

    def refuse(key: str, why: str) -> InvalidArgumentError:
        return InvalidArgumentError(
            f"policy {path}: the model's {key!r} is a pickled {why}, which searoom does not "
            "unpickle (unpickling runs code); searoom loads MLP models of its own spaces"
        )

    def zero_schedule(_: float) -> float:
        return 0.0

    policy_classes = {
        "ppo": ("ActorCriticPolicy", policies.ActorCriticPolicy),
        "sac": ("SACPolicy", SACPolicy),
        "dqn": ("DQNPolicy", DQNPolicy),
    }
    objects: dict[str, Any] = {}
    for key, entry in data.items():
        if not (isinstance(entry, dict) and ":serialized:" in entry):
            continue
        kind = str(entry.get(":type:", ""))
        if key == "policy_class":
            name, cls = policy_classes[algo]
            if f"<function {name}.__init__ " not in str(entry.get("__init__", "")):
                raise refuse(key, f"class other than {name}")
            objects[key] = cls
        elif key == "policy_kwargs":
            kwargs = {k: v for k, v in entry.items() if not k.startswith(":")}
            for k, v in kwargs.items():
                m = _CLASS_REPR.match(v) if isinstance(v, str) else None
                if k == "activation_fn" and m and m.group(1).rsplit(".", 1)[-1] in _ACTIVATIONS:
                    kwargs[k] = getattr(nn, m.group(1).rsplit(".", 1)[-1])
                elif isinstance(v, str) and v.startswith("<"):
                    raise refuse(key, f"{k} ({v})")
            objects[key] = kwargs
        elif key == "observation_space" or key == "action_space":
            shape = entry.get("_shape")
            if "spaces.box.Box" in kind and isinstance(shape, list):
                if entry.get("dtype") != "float32" or not all(
                    isinstance(d, int) and 0 < d <= 1 << 20 for d in shape
                ):
                    raise refuse(key, f"Box of shape {shape} and dtype {entry.get('dtype')}")
                objects[key] = spaces.Box(-1.0, 1.0, tuple(shape), np.float32)
            elif "spaces.discrete.Discrete" in kind:
                # numpy integers are written as their str().
                n, start = str(entry.get("n")), str(entry.get("start", "0"))
                if not (n.isdigit() and 0 < int(n) <= 1 << 20 and start.lstrip("-").isdigit()):
                    raise refuse(key, f"Discrete of n={n!r}, start={start!r}")
                objects[key] = spaces.Discrete(int(n), start=int(start))
            else:
                raise refuse(key, kind or "object")
        elif key in ("learning_rate", "lr_schedule", "clip_range", "clip_range_vf"):
            objects[key] = zero_schedule
        elif key == "exploration_schedule":
            objects[key] = zero_schedule
        elif key == "train_freq":
            objects[key] = TrainFreq(1, TrainFrequencyUnit.STEP)  # training only
        elif key in ("rollout_buffer_class", "replay_buffer_class"):
            cls_name = "RolloutBuffer" if key == "rollout_buffer_class" else "ReplayBuffer"
            if f"<function {cls_name}.__init__ " not in str(entry.get("__init__", "")):
                raise refuse(key, f"class other than {cls_name}")
            objects[key] = getattr(buffers, cls_name)
        elif key in (
            "_last_obs",
            "_last_episode_starts",
            "_last_original_obs",
            "ep_info_buffer",
            "ep_success_buffer",
            "action_noise",
        ):
            objects[key] = None  # training state
        else:
            raise refuse(key, kind or "object")
    return objects


class ObsNormalization:
    """Observation statistics of training (`VecNormalize`): ``clip((obs - mean) /
    sqrt(var + epsilon), -clip, clip)``."""

    def __init__(self, mean: Any, var: Any, clip: Any, epsilon: Any, source: str) -> None:
        def bad(why: str) -> InvalidArgumentError:
            return InvalidArgumentError(f"vecnormalize file {source}: {why}")

        try:
            self.mean = np.asarray(mean, dtype=np.float64)
            self.var = np.asarray(var, dtype=np.float64)
            self.clip = float(clip)
            self.epsilon = float(epsilon)
        except (TypeError, ValueError):
            raise bad("the statistics are not numbers") from None
        if self.mean.ndim != 1 or self.mean.shape != self.var.shape:
            raise bad(f"mean {self.mean.shape} and var {self.var.shape}: two equal 1-d shapes")
        if not (np.isfinite(self.mean).all() and np.isfinite(self.var).all()):
            raise bad("the mean or var is not finite")
        if (self.var < 0).any():
            raise bad("a variance is negative")
        if not (math.isfinite(self.clip) and self.clip > 0):
            raise bad(f"clip_obs={self.clip}: must be finite and > 0")
        if not (math.isfinite(self.epsilon) and self.epsilon > 0):
            raise bad(f"epsilon={self.epsilon}: must be finite and > 0")
        self.source = source

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.clip((obs - self.mean) / np.sqrt(self.var + self.epsilon), -self.clip, self.clip)


def write_obs_normalization(vecnormalize: Any, path: str | os.PathLike[str]) -> None:
    """Writes a stable-baselines3 `VecNormalize`'s statistics as plain JSON (format
    ``searoom.vecnormalize/1``), which `load_policy` reads without unpickling anything."""
    doc: dict[str, Any] = {
        "format": _VECNORM_FORMAT,
        "norm_obs": bool(vecnormalize.norm_obs),
        "norm_reward": bool(vecnormalize.norm_reward),
        "clip_obs": float(vecnormalize.clip_obs),
        "clip_reward": float(vecnormalize.clip_reward),
        "gamma": float(vecnormalize.gamma),
        "epsilon": float(vecnormalize.epsilon),
        "ret_mean": float(vecnormalize.ret_rms.mean),
        "ret_var": float(vecnormalize.ret_rms.var),
    }
    if vecnormalize.norm_obs:
        doc["obs_mean"] = np.asarray(vecnormalize.obs_rms.mean, dtype=float).tolist()
        doc["obs_var"] = np.asarray(vecnormalize.obs_rms.var, dtype=float).tolist()
        doc["obs_count"] = float(vecnormalize.obs_rms.count)
    Path(path).write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n")


def _read_obs_json(path: Path) -> ObsNormalization | None:
    _regular_file(path, "vecnormalize file")
    if path.stat().st_size > MAX_TEXT_BYTES:
        raise InvalidArgumentError(f"vecnormalize file {path}: larger than {MAX_TEXT_BYTES} bytes")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, RecursionError) as e:
        raise InvalidArgumentError(f"vecnormalize file {path}: not JSON ({e})") from None
    if not isinstance(doc, dict) or doc.get("format") != _VECNORM_FORMAT:
        raise InvalidArgumentError(
            f"vecnormalize file {path}: not a {_VECNORM_FORMAT} document (training/train.py "
            "writes one)"
        )
    if doc.get("norm_obs") is False:
        return None
    for key in ("obs_mean", "obs_var", "clip_obs", "epsilon"):
        if key not in doc:
            raise InvalidArgumentError(f"vecnormalize file {path}: no {key!r}")
    return ObsNormalization(
        doc["obs_mean"], doc["obs_var"], doc["clip_obs"], doc["epsilon"], str(path)
    )


def _read_obs_pickle(path: Path) -> ObsNormalization | None:
    """A stable-baselines3 ``vecnormalize.pkl``, only ever on explicit request: unpickling runs
    whatever code the file names."""
    import pickle

    _regular_file(path, "vecnormalize file")
    try:
        with open(path, "rb") as f:
            vecnorm = pickle.load(f)
        norm_obs = bool(vecnorm.norm_obs)
        if not norm_obs:
            return None
        stats = (vecnorm.obs_rms.mean, vecnorm.obs_rms.var, vecnorm.clip_obs, vecnorm.epsilon)
    except Exception as e:  # a foreign pickle can raise anything at all
        raise InvalidArgumentError(
            f"vecnormalize file {path}: not a stable-baselines3 VecNormalize pickle "
            f"({type(e).__name__}: {e})"
        ) from None
    return ObsNormalization(*stats, str(path))


def read_obs_normalization(path: str | os.PathLike[str]) -> ObsNormalization | None:
    """The observation statistics of `path`: a ``searoom.vecnormalize/1`` JSON file, or (by
    its ``.pkl`` suffix) a stable-baselines3 VecNormalize pickle, which runs code when loaded:
    pass only one you trust. None when the file says observations were not normalised."""
    path = Path(path)
    if path.suffix == ".pkl":
        return _read_obs_pickle(path)
    return _read_obs_json(path)


class ModelPolicy(Policy):
    """A saved stable-baselines3 model (PPO, SAC or DQN), deterministic actions, loaded
    without unpickling anything (see `_model_objects`).

    Observation statistics from training are applied from `vecnormalize` (a path, see
    `read_obs_normalization`), else from a ``vecnormalize.json`` beside the model. A
    ``vecnormalize.pkl`` beside it is never loaded by itself (a pickle runs code): name it in
    `vecnormalize` to use it.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        shield: str | None = None,
        vecnormalize: str | os.PathLike[str] | None = None,
    ) -> None:
        path = Path(path)
        data = _model_data(path)
        algo = _model_algo(path, data)
        import stable_baselines3 as sb3

        if vecnormalize is not None:
            self.obs_normalization = read_obs_normalization(vecnormalize)
        elif (path.parent / OBS_NORMALIZATION).exists():
            self.obs_normalization = read_obs_normalization(path.parent / OBS_NORMALIZATION)
        else:
            self.obs_normalization = None
            if (path.parent / "vecnormalize.pkl").exists():
                warnings.warn(
                    f"{path.parent / 'vecnormalize.pkl'} is not loaded: a pickle runs code "
                    "when loaded; pass --vecnormalize (vecnormalize= of load_policy) with it "
                    "if you trust it",
                    stacklevel=2,
                )
        cls = {"ppo": sb3.PPO, "sac": sb3.SAC, "dqn": sb3.DQN}[algo]
        objects = _model_objects(path, data, algo)
        try:
            self.model = cls.load(path, device="cpu", custom_objects=objects)
        except Exception as e:  # SB3 raises many kinds for a broken or foreign file
            raise InvalidArgumentError(
                f"policy {path}: cannot load the {algo} model ({type(e).__name__}: {e})"
            ) from None
        from gymnasium import spaces

        discrete = isinstance(self.model.action_space, spaces.Discrete)
        super().__init__("discrete" if discrete else "continuous")
        if shield is not None:
            self.env_kwargs.update(shield_kwargs(shield))
            self.shield_name = shield
        self.name = str(path)
        obs_shape = getattr(self.model.observation_space, "shape", None)
        norm = self.obs_normalization
        if norm is not None and obs_shape is not None and norm.mean.shape != tuple(obs_shape):
            raise InvalidArgumentError(
                f"vecnormalize file {norm.source}: statistics of {norm.mean.shape[0]} "
                f"observation entries, the model takes {tuple(obs_shape)}"
            )

    def act(self, obs: np.ndarray, seeds: np.ndarray, step: int) -> np.ndarray:
        if self.obs_normalization is not None:
            obs = self.obs_normalization(obs)
        actions, _ = self.model.predict(obs.astype(np.float32), deterministic=True)
        return actions


def load_policy(
    spec: str,
    shield: str | None = None,
    action_type: str = "continuous",
    vecnormalize: str | os.PathLike[str] | None = None,
) -> Policy:
    """`spec`: ``random``, ``goal``, ``vo`` or the path of a saved model (``.zip``). `shield`
    (``off``, ``vo``, ``ivo``, ``hivo``; None for the environment's default, ``hivo``).
    `vecnormalize`: a model's observation statistics (see `ModelPolicy`; a ``.pkl`` runs code
    when loaded)."""
    if shield is not None and shield not in SHIELD_MODES:
        raise InvalidArgumentError(f"shield {shield!r}: expected one of {SHIELD_MODES}")
    if vecnormalize is not None and spec in BUILTIN_POLICIES:
        raise InvalidArgumentError(
            f"--vecnormalize {vecnormalize}: observation statistics are a model's; policy "
            f"{spec!r} takes none"
        )
    if spec == "vo":
        return VoPlanner(action_type, shield or "colreg")
    if spec in ("random", "goal"):
        policy: Policy = RandomPolicy(action_type) if spec == "random" else GoalPolicy(action_type)
        if shield is not None:
            policy.env_kwargs.update(shield_kwargs(shield))
            policy.shield_name = shield
        return policy
    path = Path(spec)
    if not path.exists():
        raise MissingFileError(
            f"policy {spec!r}: not one of {BUILTIN_POLICIES} and no such model file"
        )
    _regular_file(path, "policy")
    return ModelPolicy(path, shield, vecnormalize)
