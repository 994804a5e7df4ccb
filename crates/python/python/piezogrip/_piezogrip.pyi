"""Type stubs for the native module piezogrip._piezogrip (re-exported by piezogrip)."""

from os import PathLike
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[npt.ArrayLike, Sequence[float], float]
FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]
System = Union["TransferFunction", str, float, Any]  # Any: a python-control SISO system
Loop = Literal["fig1", "fig23"]

class UnstableError(ValueError):
    """The system (or closed loop) is unstable, so the requested step metric does not exist."""

class TransferFunction:
    """A continuous-time SISO transfer function num(s)/den(s), descending coefficients."""

    @overload
    def __init__(self, num: str) -> None: ...
    @overload
    def __init__(self, num: ArrayLike, den: ArrayLike) -> None: ...
    @property
    def num(self) -> FloatArray: ...
    @property
    def den(self) -> FloatArray: ...
    @property
    def order(self) -> int: ...
    def poles(self) -> ComplexArray: ...
    def zeros(self) -> ComplexArray: ...
    def dc_gain(self) -> float: ...
    def feedback(self, other: Optional[System] = None, sign: int = -1) -> TransferFunction: ...
    def to_control(self) -> Any: ...
    def __call__(self, s: complex) -> complex: ...
    def __add__(self, other: System) -> TransferFunction: ...
    def __radd__(self, other: System) -> TransferFunction: ...
    def __sub__(self, other: System) -> TransferFunction: ...
    def __rsub__(self, other: System) -> TransferFunction: ...
    def __mul__(self, other: System) -> TransferFunction: ...
    def __rmul__(self, other: System) -> TransferFunction: ...
    def __truediv__(self, other: System) -> TransferFunction: ...
    def __rtruediv__(self, other: System) -> TransferFunction: ...
    def __neg__(self) -> TransferFunction: ...
    def __pow__(self, n: int, modulo: None = None) -> TransferFunction: ...

@overload
def tf(num: str) -> TransferFunction: ...
@overload
def tf(num: ArrayLike, den: ArrayLike) -> TransferFunction: ...
@overload
def tf(num: Any) -> TransferFunction: ...
def from_control(sys: Any) -> TransferFunction: ...
def to_control(sys: System) -> Any: ...
def feedback(sys1: System, sys2: Optional[System] = None, sign: int = -1) -> TransferFunction: ...
def poles(sys: System) -> ComplexArray: ...
def zeros(sys: System) -> ComplexArray: ...
def dc_gain(sys: System) -> float: ...
def step_response(
    sys: System,
    T: Optional[ArrayLike] = None,
    *,
    t: Optional[ArrayLike] = None,
    T_num: Optional[int] = None,
) -> Tuple[FloatArray, FloatArray]: ...
def step_info(
    sysdata: Union[System, ArrayLike],
    T: Optional[ArrayLike] = None,
    T_num: Optional[int] = None,
    yfinal: Optional[float] = None,
    SettlingTimeThreshold: float = 0.02,
    RiseTimeLimits: Tuple[float, float] = (0.1, 0.9),
) -> Dict[str, float]: ...
def margins(sys: System) -> Dict[str, Any]: ...
def margin(sys: System) -> Tuple[float, float, float, float]: ...
def root_locus(
    sys: System, gains: Optional[ArrayLike] = None
) -> Tuple[ComplexArray, FloatArray]: ...
def routh(p: Union[System, ArrayLike]) -> Dict[str, Any]: ...
def thesis_plant() -> TransferFunction: ...
def thesis_rate_sensor() -> TransferFunction: ...
def closed_loop(
    gain: float,
    rate_gain: float = 0.0,
    plant: Optional[System] = None,
    rate_sensor: Optional[System] = None,
    *,
    loop: Loop = "fig1",
) -> TransferFunction: ...
def loop_transfer(
    gain: float,
    rate_gain: float = 0.0,
    plant: Optional[System] = None,
    rate_sensor: Optional[System] = None,
    *,
    loop: Loop = "fig1",
) -> TransferFunction: ...

class Apparatus:
    """The simulated apparatus (Rhino XR-1 by default)."""

    def __init__(self) -> None: ...
    @staticmethod
    def rhino_xr1() -> Apparatus: ...
    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> Apparatus: ...
    @staticmethod
    def from_toml(text: str) -> Apparatus: ...
    def to_toml(self) -> str: ...
    def linearized(self) -> Apparatus: ...
    def to_dict(self) -> Dict[str, Any]: ...

def load_apparatus(path: Union[str, PathLike[str]]) -> Apparatus: ...
def simulate(
    scenario: Literal["dc-response", "open-loop-step", "force-step", "impact"],
    apparatus: Optional[Union[Apparatus, str, PathLike[str]]] = None,
    *,
    gain: Optional[float] = None,
    rate_gain: Optional[float] = None,
    power_stage: Optional[Literal["pwm", "linear"]] = None,
    t_end: Optional[float] = None,
    seed: int = 0,
    voltage: Optional[float] = None,
    gap: Optional[float] = None,
    setpoint: Optional[float] = None,
    controller: Literal["analog", "digital"] = "analog",
    law: Loop = "fig1",
    sample_rate: Optional[float] = None,
) -> Dict[str, Any]: ...
def tune(
    plant: Optional[System] = None,
    rate_sensor: Optional[System] = None,
    *,
    loop: Loop = "fig1",
    objective: Literal["rise_time", "settling_time", "iae"] = "rise_time",
    max_overshoot: Optional[float] = 0.0,
    monotonic: bool = False,
    gain: Tuple[float, float] = (50.0, 1200.0),
    rate_gain: Tuple[float, float] = (0.0, 80.0),
    max_effort: Optional[float] = None,
    effort_step: float = 0.0495,
    min_gain_margin: Optional[float] = None,
    min_phase_margin: Optional[float] = None,
    RiseTimeLimits: Tuple[float, float] = (0.1, 0.9),
    SettlingTimeThreshold: float = 0.02,
) -> Dict[str, Any]: ...
def sweep(
    gains: ArrayLike,
    rate_gains: ArrayLike,
    plant: Optional[System] = None,
    rate_sensor: Optional[System] = None,
    *,
    loop: Loop = "fig1",
    as_frame: bool = False,
    RiseTimeLimits: Tuple[float, float] = (0.1, 0.9),
    SettlingTimeThreshold: float = 0.02,
) -> Any: ...
def identify_plant(
    t: ArrayLike,
    u: Optional[ArrayLike],
    y: ArrayLike,
    *,
    zeros: int = 1,
    poles: int = 4,
    method: Literal["lsq", "thesis"] = "lsq",
    critical_gain: Optional[float] = None,
    until_saturation: bool = False,
    amplitude: Optional[float] = None,
    trigger_time: Optional[float] = None,
    remove_offset: bool = True,
) -> Dict[str, Any]: ...

class ControllerOutput:
    duty: float
    direction: int
    control: float
    force: float
    force_signal: float
    rate: float
    setpoint: float
    fault: Optional[str]
    fault_code: Optional[int]

class ForceController:
    """The firmware's digital PD force controller."""

    def __init__(
        self,
        *,
        sample_period: float = 1e-3,
        law: Loop = "fig1",
        gain: float = 300.0,
        rate_gain: float = 25.0,
        rate_source: Literal["pvdf", "derivative"] = "pvdf",
        derivative_lowpass: Optional[float] = None,
        setpoint_ramp: Optional[float] = None,
        force_limit: Optional[float] = None,
        allow_negative_rate_gain: bool = False,
        setpoint: Optional[float] = None,
    ) -> None: ...
    def update(
        self, strain_gauge: float, pvdf: Optional[float] = None, now_us: int = 0
    ) -> ControllerOutput: ...
    def set_setpoint(self, newtons: float) -> None: ...
    def set_gains(self, gain: float, rate_gain: float, law: Loop = "fig1") -> None: ...
    def tare(self, reading: float) -> None: ...
    def reset(self) -> None: ...
    @property
    def setpoint(self) -> float: ...
    @property
    def fault(self) -> Optional[str]: ...
    @property
    def sample_period(self) -> float: ...
