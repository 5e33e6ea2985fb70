"""``python -m searoom``: the ``searoom`` command line."""

from searoom.cli import _entry

_entry()
