"""The launch-vehicle pitch autopilot study (the crate ``alv-pitch``).

The same scenario, checks, messages and outputs as the command-line tool
``alv-pitch``: :class:`Scenario` (``alv-pitch scenario``), :func:`simulate`
(``simulate``), :func:`design` (``design``), :func:`analyze` and
:func:`frozen_loop` (``analyze``, ``analyze --loop-at``),
:func:`monte_carlo` (``monte-carlo``, on the same engine, lanes and shards
included), :func:`merge` (``merge``: shards joined, with its checks) and
:func:`monte_carlo_margins` (``monte-carlo-margins``: the margins of every
dispersed run).
"""

from ._vsc import Scenario
from ._vsc import simulate_study as simulate
from ._vsc import design, analyze, frozen_loop, monte_carlo, merge, monte_carlo_margins


class Table(dict):
    """A campaign's table (what :func:`monte_carlo` and :func:`merge`
    return): ``runs.csv`` by column, a dict of str to numpy arrays (a text
    column is a list of str), as ``pandas.DataFrame(table)`` takes it.

    Attributes
    ----------
    campaign : dict
        What the table is: ``laws``, ``runs`` (of the whole campaign),
        ``seed``, ``shard`` (``(k, n)``; ``(1, 1)`` for a whole campaign),
        ``scenario`` (the SHA-256 of the scenario's canonical TOML, as a
        shard directory's ``campaign.json`` has it) and ``sha256`` (of all
        that and the columns, which :func:`merge` checks). Two calls of the
        same campaign give equal ``campaign`` dicts.

    A table pickles with its ``campaign``: it can come back from another
    process (a Dask worker) and be merged there.
    """

    def __init__(self, columns, campaign):
        super().__init__(columns)
        self.campaign = campaign


__all__ = [
    "Scenario",
    "Table",
    "simulate",
    "design",
    "analyze",
    "frozen_loop",
    "monte_carlo",
    "merge",
    "monte_carlo_margins",
]
