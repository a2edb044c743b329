"""Type stubs of the native module ``vsc._vsc`` (see the docstrings)."""

from os import PathLike
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Matrix = npt.NDArray[np.float64]
Abcd = Tuple[Matrix, Matrix, Matrix, Matrix]
Columns = Dict[str, Union[npt.NDArray[Any], List[str]]]

class InputError(ValueError): ...

class FieldError(InputError):
    field: str
    value: str
    allowed: str

class OptionError(InputError):
    option: str

class ParseError(InputError):
    origin: str
    line: Optional[int]
    column: Optional[int]

class DesignError(InputError): ...
class LinearizeError(InputError): ...
class VscError(RuntimeError): ...
class RelayWarning(RuntimeWarning): ...

# --- the study (vsc.alv) ---------------------------------------------------

class Scenario:
    def __init__(self) -> None: ...
    @staticmethod
    def from_toml(text: str, origin: str = "text") -> "Scenario": ...
    @staticmethod
    def from_file(path: Union[str, "PathLike[str]"]) -> "Scenario": ...
    @staticmethod
    def default_toml() -> str: ...
    def set(self, path: str, value: Union[float, int, bool, str, Sequence[Any]]) -> None: ...
    def get(self, path: str) -> Any: ...
    def to_toml(self) -> str: ...
    def __eq__(self, other: object) -> bool: ...
    def __copy__(self) -> "Scenario": ...
    def __deepcopy__(self, memo: Any) -> "Scenario": ...
    def __reduce__(self) -> Tuple[Callable[[str], "Scenario"], Tuple[str]]: ...

def simulate_study(scenario: Scenario, law: str, every: int = 10) -> Tuple[Dict[str, Any], Dict[str, Matrix]]: ...
def design(scenario: Scenario, t: float, wn: Optional[float] = None) -> Dict[str, Any]: ...
def analyze(
    scenario: Scenario,
    law: str,
    at: Union[None, float, Sequence[float]] = None,
    every: Optional[float] = None,
    jacobians: str = "differences",
) -> Columns: ...
def frozen_loop(scenario: Scenario, law: str, t: float) -> Abcd: ...
def monte_carlo(
    scenario: Scenario,
    law: str,
    runs: int,
    seed: int = 1,
    threads: Optional[int] = None,
    lanes: Optional[int] = None,
    progress: Optional[Callable[[int], Any]] = None,
    shard: Optional[Tuple[int, int]] = None,
) -> "Table": ...
def merge(shards: Sequence["Table"]) -> "Table": ...
def monte_carlo_margins(
    scenario: Scenario,
    law: str,
    runs: int,
    seed: int = 1,
    every: float = 5.0,
    threads: Optional[int] = None,
    shard: Optional[Tuple[int, int]] = None,
    progress: Optional[Callable[[int], Any]] = None,
) -> Columns: ...

class Table(Dict[str, Union[npt.NDArray[Any], List[str]]]):
    campaign: Dict[str, Any]

# --- the framework ---------------------------------------------------------

class Pulse:
    def at(self, t: float) -> float: ...

def step(value: float, start: float, end: float = ...) -> Pulse: ...
def gust(peak: float, start: float, duration: float) -> Pulse: ...
def sine(amplitude: float, start: float, period: float, end: float = ...) -> Pulse: ...

class Sampled:
    def __init__(self, t0: float, dt: float, values: ArrayLike) -> None: ...
    @property
    def channels(self) -> int: ...

Disturbance = Union[float, Pulse, Sequence[Pulse], Sampled, Sequence[Union[float, Pulse, Sequence[Pulse], Sampled]]]

class RegularPlant:
    def __init__(
        self,
        a11: ArrayLike,
        a12: ArrayLike,
        a21: ArrayLike,
        a22: ArrayLike,
        b2: ArrayLike,
        f1: Optional[Disturbance] = None,
        f2: Optional[Disturbance] = None,
    ) -> None: ...
    @staticmethod
    def from_statespace(sys: Any, f1: Optional[Disturbance] = None, f2: Optional[Disturbance] = None) -> "RegularPlant": ...
    @staticmethod
    def scheduled(
        t: Sequence[float],
        plants: Sequence["RegularPlant"],
        f1: Optional[Disturbance] = None,
        f2: Optional[Disturbance] = None,
    ) -> "RegularPlant": ...
    @property
    def n1(self) -> int: ...
    @property
    def is_scheduled(self) -> bool: ...
    def matrices(self, t: float) -> Tuple[Matrix, Matrix]: ...
    @property
    def A(self) -> Matrix: ...
    @property
    def B(self) -> Matrix: ...
    def disturbance(self, t: float) -> Tuple[List[float], float]: ...

class ConventionalManifold:
    def __init__(self, s1: ArrayLike) -> None: ...

class DynamicManifold:
    def __init__(
        self,
        output: ArrayLike,
        wn: float,
        prototype: str = "itae",
        poles: Optional[Sequence[complex]] = None,
        max_cond: float = 1e8,
    ) -> None: ...

class ReachingLaw:
    @staticmethod
    def sign(rho: float) -> "ReachingLaw": ...
    @staticmethod
    def saturation(rho: float, eps: float) -> "ReachingLaw": ...
    @staticmethod
    def smooth(rho: float, eps: float) -> "ReachingLaw": ...
    @staticmethod
    def constant_proportional(rho: float, k: float) -> "ReachingLaw": ...
    @staticmethod
    def exponential(k: float, d0: float, a: float, p: float) -> "ReachingLaw": ...
    @staticmethod
    def power_rate(k: float, alpha: float) -> "ReachingLaw": ...
    @staticmethod
    def super_twisting(k1: float, k2: float) -> "ReachingLaw": ...
    @staticmethod
    def twisting(r1: float, r2: float) -> "ReachingLaw": ...
    def rate(self, sigma: float) -> float: ...

class Controller:
    def __init__(
        self,
        manifold: Union[ConventionalManifold, DynamicManifold],
        law: ReachingLaw,
        model: Optional[RegularPlant] = None,
    ) -> None: ...

class Servo:
    def __init__(self, tau: float, rate_limit: float = ..., position_limit: float = ...) -> None: ...

class Gyro:
    def __init__(self, wn: float, zeta: float, channel: int) -> None: ...

def simulate(
    plant: RegularPlant,
    controller: Controller,
    x0: ArrayLike,
    t_end: float,
    dt: float,
    servo: Optional[Servo] = None,
    gyro: Optional[Gyro] = None,
    every: int = 1,
    reference: Union[None, Dict[str, ArrayLike], Callable[[Matrix], Any]] = None,
    z0: Optional[ArrayLike] = None,
) -> Dict[str, Matrix]: ...
def monte_carlo_loop(
    plant: RegularPlant,
    controller: Controller,
    x0: ArrayLike,
    t_end: float,
    dt: float,
    runs: Optional[int] = None,
    a: Optional[ArrayLike] = None,
    b2: Optional[ArrayLike] = None,
    disperse: Optional[Dict[str, Tuple[str, float, float]]] = None,
    seed: int = 0,
    at: Optional[Sequence[float]] = None,
    lost: Optional[Dict[str, float]] = None,
    servo: Optional[Servo] = None,
    gyro: Optional[Gyro] = None,
    threads: Optional[int] = None,
    shard: Optional[Tuple[int, int]] = None,
    reference: Union[None, Dict[str, ArrayLike], Callable[[Matrix], Any]] = None,
    z0: Optional[ArrayLike] = None,
) -> Dict[str, Union[npt.NDArray[Any], List[str], List[int]]]: ...
def linearize_loop(
    plant: RegularPlant,
    controller: Controller,
    t: float,
    x0: ArrayLike,
    servo: Optional[Servo] = None,
    gyro: Optional[Gyro] = None,
    dt: float = 1e-3,
    reference: Union[None, Dict[str, ArrayLike], Callable[[Matrix], Any]] = None,
    z0: Optional[ArrayLike] = None,
) -> Abcd: ...
def margins(
    plant: RegularPlant,
    controller: Controller,
    t: float,
    x0: ArrayLike,
    servo: Optional[Servo] = None,
    gyro: Optional[Gyro] = None,
    dt: float = 1e-3,
    reference: Union[None, Dict[str, ArrayLike], Callable[[Matrix], Any]] = None,
    z0: Optional[ArrayLike] = None,
) -> Dict[str, Union[float, bool]]: ...
