"""Range checks of Drake's config structs (Drake itself throws late, or aborts the process)."""

import math

from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

__all__ = ["PLANT_CHOICES", "check_plant_config", "check_simulator_config"]

#: The valid strings of MultibodyPlantConfig's enum-like fields, as its Drake 1.51
#: documentation lists them (tests/test_errors.py checks them against Drake).
PLANT_CHOICES = {
    "contact_model": ("point", "hydroelastic", "hydroelastic_with_fallback"),
    "discrete_contact_approximation": ("tamsi", "sap", "similar", "lagged"),
    "contact_surface_representation": ("triangle", "polygon"),
}


def _check_number(path: str, value: float, *, positive: bool, unit: str = "") -> None:
    ok = value > 0 if positive else value >= 0
    if not (math.isfinite(value) and ok):
        raise ValueError(f"{path}: must be a finite number {'>' if positive else '>='} 0{unit}; got {value!r}")


def _check_choice(path: str, value: str, choices) -> None:
    if value not in choices:
        raise ValueError(f"{path}: unknown value {value!r}; allowed: {', '.join(choices)}")


def check_plant_config(config: MultibodyPlantConfig, path: str) -> None:
    """Raises ValueError('path.field: problem') for a value Drake would refuse (this project needs a discrete plant)."""
    _check_number(f"{path}.time_step", config.time_step, positive=True, unit=" s")
    _check_number(f"{path}.penetration_allowance", config.penetration_allowance, positive=True, unit=" m")
    _check_number(f"{path}.stiction_tolerance", config.stiction_tolerance, positive=True, unit=" m/s")
    _check_number(f"{path}.sap_near_rigid_threshold", config.sap_near_rigid_threshold, positive=False)
    for name, choices in PLANT_CHOICES.items():
        _check_choice(f"{path}.{name}", getattr(config, name), choices)


def check_simulator_config(config: SimulatorConfig, path: str) -> None:
    """Raises ValueError('path.field: problem') for a value Drake would refuse or a run cannot use."""
    _check_choice(f"{path}.integration_scheme", config.integration_scheme, GetIntegrationSchemes())
    _check_number(f"{path}.max_step_size", config.max_step_size, positive=True, unit=" s")
    _check_number(f"{path}.accuracy", config.accuracy, positive=True)
    _check_number(f"{path}.target_realtime_rate", config.target_realtime_rate, positive=False)
    if config.start_time != 0:
        raise ValueError(f"{path}.start_time: a run starts at t = 0 s; got {config.start_time!r}")
