"""The rod models: each a discretisation of the rod's mechanics behind one interface (base.RodModel),
registered by name. der is the discrete elastic rod (Kirchhoff: inextensible in the limit,
unshearable, no rotary inertia of bending), the paper's model and the default."""

from .base import (Field, RodModel, SampleField, StateSchema, check_rod_model, register_rod_model, rod_model,
                   rod_models)

__all__ = ["Field", "RodModel", "SampleField", "StateSchema", "check_rod_model", "register_rod_model", "rod_model",
           "rod_models"]
