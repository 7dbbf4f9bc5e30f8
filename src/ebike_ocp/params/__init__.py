"""Parameter sets: the paper's values with their sources, documented assumptions, TOML loading."""

from ebike_ocp.params.components import (
    RPM_TO_RADPS,
    Battery,
    Bike,
    Drivetrain,
    Environment,
    InitialState,
    Limits,
    Motor,
    Rider,
)
from ebike_ocp.params.parameter_set import (
    PARAMETER_SETS,
    Params,
    get_parameter_set,
    load_params,
    validate,
)
from ebike_ocp.params.toml_export import params_to_toml

__all__ = [
    "PARAMETER_SETS",
    "RPM_TO_RADPS",
    "Battery",
    "Bike",
    "Drivetrain",
    "Environment",
    "InitialState",
    "Limits",
    "Motor",
    "Params",
    "Rider",
    "get_parameter_set",
    "load_params",
    "params_to_toml",
    "validate",
]
