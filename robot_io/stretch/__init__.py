"""The real Stretch over Hello Robot's stretch_body (the ``stretch`` extra).

Importing this package does not import stretch_body; :meth:`StretchBodyDriver.open` does.
"""

from .driver import Clock, MonotonicClock, StretchBodyConfig, StretchBodyDriver
from .efforts import (
    LegacyForceModel,
    authors_efforts,
    default_legacy_models,
    legacy_force_n,
    legacy_forces,
    status_efforts,
)
from .fleet import FLEET_FILES, fleet_directory
from .guard import StretchBodyError, call_stretch_body
from .status import MODEL_NAMES, model_from_params

__all__ = [
    "Clock",
    "FLEET_FILES",
    "LegacyForceModel",
    "MODEL_NAMES",
    "MonotonicClock",
    "StretchBodyConfig",
    "StretchBodyDriver",
    "StretchBodyError",
    "authors_efforts",
    "call_stretch_body",
    "default_legacy_models",
    "fleet_directory",
    "legacy_force_n",
    "legacy_forces",
    "model_from_params",
    "status_efforts",
]
