"""The launch-vehicle pitch autopilot study (the crate ``alv-pitch``).

The same scenario, checks, messages and outputs as the command-line tool
``alv-pitch``: :class:`Scenario` (``alv-pitch scenario``), :func:`simulate`
(``simulate``), :func:`design` (``design``), :func:`analyze` and
:func:`frozen_loop` (``analyze``, ``analyze --loop-at``) and
:func:`monte_carlo` (``monte-carlo``, on the same engine, lanes included).
"""

from ._vsc import Scenario
from ._vsc import simulate_study as simulate
from ._vsc import design, analyze, frozen_loop, monte_carlo

__all__ = ["Scenario", "simulate", "design", "analyze", "frozen_loop", "monte_carlo"]
