"""Closed-loop simulator: schemes, controllers, ``simulate(...) -> SimResult``."""

from .controllers import CONTROLLERS as CONTROLLERS
from .controllers import Controller as Controller
from .controllers import from_name as controller_from_name
from .initial import initial_condition as initial_condition
from .initial import shape_values as shape_values
from .run import SimResult as SimResult
from .run import simulate as simulate
from .schemes import SCHEMES as SCHEMES
from .schemes import grid as grid

__all__ = [
    "CONTROLLERS", "Controller", "controller_from_name", "initial_condition", "shape_values",
    "SimResult", "simulate", "SCHEMES", "grid",
]
