"""The exceptions searoom raises.

They are created by the native module, so ``except`` clauses here catch exactly what it raises:

- ``SearoomError``: base of all of them (an ``Exception``).
- ``InvalidArgumentError(SearoomError, ValueError)``: an argument was rejected (NaN or inf, a
  negative radius or horizon, an inverted range, a wrong shape or dtype). Its ``path`` names
  the rejected field of a configuration or scenario (``"shield.rule17.tcpa"``,
  ``"config.rewards.goal"``, ``"scenario.targets[0].ship.length"``), or is None.
- ``MissingFileError(InvalidArgumentError, FileNotFoundError)``: a scenario or model file
  named as an argument does not exist (``except`` clauses of either kind catch it).
- ``ResetNeededError(SearoomError, RuntimeError)``: an environment was stepped before
  ``reset`` or after its episode ended.
- ``InternalError(SearoomError, RuntimeError)``: a bug inside searoom; a Rust panic was caught
  before it could take the interpreter down.
"""

from searoom._native import (
    InternalError,
    InvalidArgumentError,
    MissingFileError,
    ResetNeededError,
    SearoomError,
)

__all__ = [
    "InternalError",
    "InvalidArgumentError",
    "MissingFileError",
    "ResetNeededError",
    "SearoomError",
]
