"""piezogrip: robot-gripper force control with PVDF rate-of-force feedback, from Python.

Transfer functions and classical analysis with python-control's names (``tf``, ``feedback``,
``poles``, ``zeros``, ``dc_gain``, ``step_response``, ``step_info``, ``margins``/``margin``,
``root_locus``, ``routh``), exact step metrics that do not depend on the time grid, and the
gripper of the thesis: the simulated apparatus (``Apparatus``, ``simulate``), the gain tuner
(``tune``, ``sweep``), plant identification (``identify_plant``) and the firmware's controller
(``ForceController``) for co-simulation with your own plant.

Arrays go in as numpy arrays (read without a copy when contiguous float64) or lists; results
come out as numpy arrays. Bad input raises ``ValueError`` naming the parameter; an unstable
loop where a step metric is asked raises ``UnstableError`` (a ``ValueError``). Long calls
release the GIL; ``sweep`` can be interrupted with Ctrl-C.

python-control is optional: ``from_control(sys)`` and ``TransferFunction.to_control()`` convert
when it is installed, and every function also accepts a python-control SISO system.

Units are SI: seconds, rad/s, volts at the adder (22 mV/N), newtons.
"""

from ._piezogrip import (
    Apparatus,
    ControllerOutput,
    ForceController,
    TransferFunction,
    UnstableError,
    __version__,
    closed_loop,
    loop_transfer,
    thesis_plant,
    thesis_rate_sensor,
    dc_gain,
    feedback,
    from_control,
    identify_plant,
    load_apparatus,
    margin,
    margins,
    poles,
    root_locus,
    routh,
    simulate,
    step_info,
    step_response,
    sweep,
    to_control,
    tf,
    tune,
    zeros,
)

__all__ = [
    "Apparatus",
    "ControllerOutput",
    "ForceController",
    "TransferFunction",
    "UnstableError",
    "__version__",
    "closed_loop",
    "loop_transfer",
    "dc_gain",
    "feedback",
    "from_control",
    "identify_plant",
    "load_apparatus",
    "margin",
    "margins",
    "poles",
    "root_locus",
    "routh",
    "simulate",
    "step_info",
    "step_response",
    "sweep",
    "thesis_plant",
    "thesis_rate_sensor",
    "to_control",
    "tf",
    "tune",
    "zeros",
]

