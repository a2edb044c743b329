"""Sliding-mode control from Python at Rust speed.

``vsc`` reaches the Rust workspace directly: numpy in, numpy out, no Python
callback per integration step, and the GIL released while a loop flies.

- :mod:`vsc.alv` is the launch-vehicle pitch study of the paper, with the
  command-line tool's checks, messages and outputs.
- The top level is the framework for a plant of your own:
  :class:`RegularPlant` (from numpy matrices or a python-control
  ``StateSpace``), :class:`ConventionalManifold`, :class:`DynamicManifold`,
  :class:`ReachingLaw`, :class:`Controller`, :class:`Servo`, :class:`Gyro`,
  the disturbances (:func:`step`, :func:`gust`, :func:`sine`,
  :class:`Sampled`), and :func:`simulate`, :func:`linearize_loop`,
  :func:`margins`, and :func:`monte_carlo` (a dispersion campaign of
  :func:`simulate` flights on the framework's engine).

Bad input raises :class:`InputError` (a ``ValueError``) or one of its
subclasses, naming the field.
"""

from ._vsc import (
    __version__,
    InputError,
    FieldError,
    OptionError,
    ParseError,
    DesignError,
    LinearizeError,
    VscError,
    RelayWarning,
    Pulse,
    Sampled,
    RegularPlant,
    ConventionalManifold,
    DynamicManifold,
    ReachingLaw,
    Controller,
    Servo,
    Gyro,
    step,
    gust,
    sine,
    simulate,
    margins,
)
from ._vsc import linearize_loop as linearize
from ._vsc import monte_carlo_loop as monte_carlo
from . import alv

__all__ = [
    "InputError",
    "FieldError",
    "OptionError",
    "ParseError",
    "DesignError",
    "LinearizeError",
    "VscError",
    "RelayWarning",
    "Pulse",
    "Sampled",
    "RegularPlant",
    "ConventionalManifold",
    "DynamicManifold",
    "ReachingLaw",
    "Controller",
    "Servo",
    "Gyro",
    "step",
    "gust",
    "sine",
    "simulate",
    "linearize",
    "margins",
    "monte_carlo",
    "alv",
]
