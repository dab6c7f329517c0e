"""The library's messages in the user's words: a ParameterError that starts with a setting's
Python name (sigma_c, n_elements) re-raised as a UserError that starts with its option as typed
(--critical-stress, --elements)."""

from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator, Mapping

from ..errors import ParameterError
from ..model.units import UserError

#: the Python names of settings shared by the commands and the options that set them
COMMON_OPTION_NAMES = {"sigma_c": "--critical-stress", "critical_stress": "--critical-stress",
                       "end_distance": "--end-distance", "twist": "--twist",
                       "min_fragment_length": "--min-fragment-length", "n_elements": "--elements",
                       "fracture_model": "--fracture-model", "duration": "--duration", "material": "--material",
                       "cascade_window": "--cascade-window",
                       "criterion": "--criterion", "crack_speed": "--crack-speed",
                       "incubation_time": "--incubation-time", "length": "--length", "radius": "--radius",
                       "density": "--density", "youngs_modulus": "--youngs-modulus",
                       "poisson_ratio": "--poisson-ratio", "twist_damping": "--twist-damping",
                       "dt": "--dt", "sample_interval": "--sample-interval", "seed": "--seed",
                       "strength_disorder": "--strength-disorder", "weibull_modulus": "--weibull-modulus",
                       "shape_disorder": "--shape-disorder", "rod_model": "--rod-model"}


def option_message(text: str, names: Mapping[str, str]) -> str | None:
    """text with its leading Python name replaced by the option (names), None if it starts with none."""
    name = text.split(" ", 1)[0]
    return names[name] + text[len(name):] if name in names else None


@contextmanager
def named_options(names: Mapping[str, str] = COMMON_OPTION_NAMES) -> Iterator[None]:
    """ParameterErrors whose message starts with a name of names re-raised as UserErrors naming the option."""
    try:
        yield
    except ParameterError as err:
        message = option_message(str(err), names)
        if message is None:
            raise
        raise UserError(message) from None
