"""The inputs file: an ``[inputs]`` table on its own, written in the vehicle file's frame."""

from __future__ import annotations

from dataclasses import dataclass

from agv_mj.formats.declare import decl
from agv_mj.formats.signals import Schedule


@dataclass(frozen=True, kw_only=True)
class InputsFile:
    """An inputs file."""

    inputs: Schedule = decl(doc="The input schedule, as in a vehicle file.")
