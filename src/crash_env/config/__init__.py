"""Parameter schema, YAML loading, named configs, overrides, validation messages, and the rules
between values (the shearing force that follows the collapse-tube force)."""

from .devices import DEFAULT_SHEAR_TUBE_RATIO, shear_force_for
from .loader import FIDELITIES, ConfigError, load_config, parse_overrides, resolve_config, with_fidelity
from .schema import Config

__all__ = ["Config", "ConfigError", "load_config", "resolve_config", "parse_overrides", "with_fidelity",
           "FIDELITIES", "shear_force_for", "DEFAULT_SHEAR_TUBE_RATIO"]
