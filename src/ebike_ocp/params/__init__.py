"""Parameter sets: the paper's values with their sources, documented assumptions, TOML loading."""

from ebike_ocp.params.components import MOTOR_PARAMETER_CLASSES as MOTOR_PARAMETER_CLASSES
from ebike_ocp.params.components import RIDER_FATIGUE_FIELDS as RIDER_FATIGUE_FIELDS
from ebike_ocp.params.components import RIDER_PARAMETER_CLASSES as RIDER_PARAMETER_CLASSES
from ebike_ocp.params.components import RPM_TO_RADPS as RPM_TO_RADPS
from ebike_ocp.params.components import Battery as Battery
from ebike_ocp.params.components import Bike as Bike
from ebike_ocp.params.components import Drivetrain as Drivetrain
from ebike_ocp.params.components import Environment as Environment
from ebike_ocp.params.components import InitialState as InitialState
from ebike_ocp.params.components import Limits as Limits
from ebike_ocp.params.components import Motor as Motor
from ebike_ocp.params.components import MotorParameters as MotorParameters
from ebike_ocp.params.components import Rider as Rider
from ebike_ocp.params.components import RiderParameters as RiderParameters
from ebike_ocp.params.components import register_motor_parameters as register_motor_parameters
from ebike_ocp.params.components import register_rider_parameters as register_rider_parameters
from ebike_ocp.params.components import scaled_rider as scaled_rider
from ebike_ocp.params.cp_rider import CpRider as CpRider  # registers model = "critical-power"
from ebike_ocp.params.ebike import EBIKE_CLASSES as EBIKE_CLASSES
from ebike_ocp.params.ebike import EbikeClass as EbikeClass
from ebike_ocp.params.ebike import describe_ebike as describe_ebike
from ebike_ocp.params.ebike import ebike_summary as ebike_summary
from ebike_ocp.params.ebike import get_ebike_class as get_ebike_class
from ebike_ocp.params.ebike import load_ebike as load_ebike
from ebike_ocp.params.ebike import with_ebike as with_ebike
from ebike_ocp.params.parameter_set import FOLLOWABLE_LIMITS as FOLLOWABLE_LIMITS
from ebike_ocp.params.parameter_set import PARAMETER_SETS as PARAMETER_SETS
from ebike_ocp.params.parameter_set import Params as Params
from ebike_ocp.params.parameter_set import get_parameter_set as get_parameter_set
from ebike_ocp.params.parameter_set import load_params as load_params
from ebike_ocp.params.parameter_set import validate as validate
from ebike_ocp.params.parameter_set import with_followable_limits as with_followable_limits
from ebike_ocp.params.toml_export import params_to_toml as params_to_toml

__all__ = [
    "EBIKE_CLASSES",
    "FOLLOWABLE_LIMITS",
    "MOTOR_PARAMETER_CLASSES",
    "PARAMETER_SETS",
    "RIDER_FATIGUE_FIELDS",
    "RIDER_PARAMETER_CLASSES",
    "RPM_TO_RADPS",
    "Battery",
    "Bike",
    "CpRider",
    "Drivetrain",
    "EbikeClass",
    "Environment",
    "InitialState",
    "Limits",
    "Motor",
    "MotorParameters",
    "Params",
    "Rider",
    "RiderParameters",
    "describe_ebike",
    "ebike_summary",
    "get_ebike_class",
    "get_parameter_set",
    "load_ebike",
    "load_params",
    "params_to_toml",
    "register_motor_parameters",
    "register_rider_parameters",
    "scaled_rider",
    "validate",
    "with_ebike",
    "with_followable_limits",
]
