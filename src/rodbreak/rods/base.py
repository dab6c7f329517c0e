"""The rod-model interface: what a rod model gives the compiled loop, the solvers and the files.

A rod model is a discretisation of a rod's mechanics (the discrete elastic rod, rods.der, is one).
It declares its state once (a StateSchema of Fields, from which its rod object's fields, the
kernel containers' arrays, the HDF5 layout of a stored state are taken) and its samples (the
history fields, from which the HDF5 history and the VTK point data are taken). It gives the
compiled loop (solvers.loop_template) its kernels: one step of its integrator, the state on entry,
a sample, the blow-up check, its joint measures (what the stress criteria of model.criteria read);
and the Python solvers their pieces: the stable time step and automatic resolution, the split at
a crack and the crack's starting moments, the elastic state. docs/rod_models.md says how to add one.
"""

from __future__ import annotations

import types
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import ParameterError

#: where a field lives: per vertex (M, ...) or per link (M - 1, ...)
PLACES = ("vertex", "link")


@dataclass(frozen=True)
class Field:
    """One array of a rod state: name (the rod object's attribute), place ('vertex' or 'link'),
    components (1: a scalar per place, 3: a vector), dtype ('f8' or 'bool'), unit, description;
    container and kernel: the kernel container that takes it and its name there ('' if none);
    stored: written to files (HDF5 /initial, /final); derived: recomputed from the others by the
    model (not a constructor argument)."""

    name: str
    place: str
    components: int
    dtype: str
    unit: str
    description: str
    container: str = ""
    kernel: str = ""
    stored: bool = True
    derived: bool = False

    def shape_text(self) -> str:
        """The shape in words: '(M, 3)', '(M-1,)'."""
        rows = "M" if self.place == "vertex" else "M-1"
        return f"({rows},)" if self.components == 1 else f"({rows}, {self.components})"

    def shape(self, n_vertices: int) -> tuple[int, ...]:
        """The array's shape for a rod of n_vertices."""
        rows = n_vertices if self.place == "vertex" else n_vertices - 1
        return (rows,) if self.components == 1 else (rows, self.components)


@dataclass(frozen=True)
class SampleField:
    """One array of a sampled history: name, unit, place per sample ('time', 'vertex', 'link' or
    'energy'), components per place, description; vtk: its name as VTK point data ('' if not written)."""

    name: str
    unit: str
    place: str
    components: int
    description: str
    vtk: str = ""


@dataclass(frozen=True)
class StateSchema:
    """The fields of a rod model's state, in order."""

    fields: tuple[Field, ...]

    def __post_init__(self) -> None:
        for f in self.fields:
            if f.place not in PLACES or f.components not in (1, 3) or f.dtype not in ("f8", "bool"):
                raise ParameterError(f"field {f.name!r}: place must be one of {PLACES}, components 1 or 3, "
                                     f"dtype 'f8' or 'bool'")

    def names(self, *, stored: bool | None = None, derived: bool | None = None) -> tuple[str, ...]:
        """The field names, those stored (or not) or derived (or not) only where asked."""
        return tuple(f.name for f in self.fields
                     if (stored is None or f.stored == stored) and (derived is None or f.derived == derived))

    def field(self, name: str) -> Field:
        """The Field of a name."""
        for f in self.fields:
            if f.name == name:
                return f
        raise ParameterError(f"no state field {name!r}: the fields are {list(self.names())}")

    def in_container(self, container: str) -> tuple[Field, ...]:
        """The fields a kernel container takes, in order."""
        return tuple(f for f in self.fields if f.container == container)

    def container(self, name: str, container: str, extra: tuple[tuple[str, str], ...], module: str,
                  model: str) -> type:
        """A kernel container: a NamedTuple (class `name` of `module`, where numba's cache finds it) of
        the fields the container takes, by their kernel names, then the arrays the kernels keep with
        them (extra: (name, description)); its docstring lists them with shapes and units."""
        fields = [(f.kernel, f"{f.description} {f.shape_text()}" + (f" [{f.unit}]" if f.unit else ""))
                  for f in self.in_container(container)] + list(extra)
        cls = NamedTuple(name, [(field, np.ndarray) for field, _ in fields])
        cls.__module__ = module
        cls.__doc__ = f"The {container} arrays of the {model} (SI units): " + "; ".join(
            f"{field}: {text}" for field, text in fields) + "."
        return cls

    def annotations(self) -> dict[str, str]:
        """The rod object's dataclass annotations of the non-derived fields (np.ndarray each)."""
        return {name: "np.ndarray" for name in self.names(derived=False)}

    def check(self, arrays: dict[str, np.ndarray], n_vertices: int) -> None:
        """ParameterError naming the first array whose shape or kind is not its field's."""
        for f in self.fields:
            if f.name not in arrays:
                continue
            value = np.asarray(arrays[f.name])
            if value.shape != f.shape(n_vertices) or (f.dtype == "bool") != (value.dtype == np.bool_):
                raise ParameterError(f"{f.name} must be a {f.dtype} array of shape {f.shape(n_vertices)} "
                                     f"for {n_vertices} vertices, got {value.dtype} {value.shape}")


@dataclass(frozen=True)
class StaticsKernels:
    """A model's pieces of the statics solvers: unknowns per vertex (the generalised coordinates
    interleaved per vertex), the Hessian's half bandwidth, and the compiled update_frames(geo),
    internal_forces(geo, stiffness, bc, force, torque, energy) and assemble_hessian(geo, stiffness,
    stage_link, band) of its energy."""

    dofs_per_vertex: int
    bandwidth: int
    update_frames: object
    internal_forces: object
    assemble_hessian: object


class RodModel(ABC):
    """A rod model: its state schema and samples, its compiled kernels, and what the solvers ask of it.

    The compiled kernels (kernels()) bind the names the loop template leaves free (see
    solvers.loop_template): prepare, advance, state_is_bad, force_buffers, kinetic_energy,
    joint_curvatures, joint_measures and
    joint_measures_at; compiled() is the model's loop built from them (solvers.compiled.build).
    """

    #: the model's name (rod_model="...", --rod-model)
    name: str = ""
    #: one line on what it is, for summaries and help
    description: str = ""
    #: its state
    state: StateSchema
    #: its samples
    samples: tuple[SampleField, ...]
    #: the joint measures its criteria see, in the order joint_measures_at returns them
    measures: tuple[str, ...] = ("curvature_squared", "twist_density")
    #: whether the model solves its own equilibria (statics() gives its kernels)
    has_statics: bool = True

    @abstractmethod
    def kernels(self) -> dict[str, object]:
        """The compiled kernels bound into the loop template, by the template's names."""

    @abstractmethod
    def kernel_sources(self) -> tuple[Path, ...]:
        """The source files of the kernels (what a change of invalidates the compiled loop)."""

    def compiled(self) -> types.ModuleType:
        """The model's compiled loop with the current criteria table (solvers.compiled.build)."""
        from ..solvers.compiled import build

        return build(self)

    @abstractmethod
    def containers(self, rod) -> tuple:
        """(state, motion, constants): the kernel containers of a rod, its own arrays (not copies)."""

    def require_statics(self, what: str) -> None:
        """ParameterError naming rod_model where `what` needs the model's own equilibria and it has none
        (its loaded states are another model's, taken over: a fracture point found in statics would be
        that model's, not this one's)."""
        if not self.has_statics:
            raise ParameterError(f"rod_model {self.name!r} has no statics of its own yet, and {what} needs the "
                                 f"fracture point in its own equilibria: use rod_model 'kirchhoff' there")

    def adopt(self, rod, boundary):
        """The rod as this model's rod, in equilibrium under the boundary conditions where it was in
        another model's (a model that can take another's state overrides this); this model's own
        rods pass through."""
        if rod.model is self:
            return rod
        raise ParameterError(f"rod_model {self.name!r} cannot take the state of a {rod.model.name!r} rod")

    @abstractmethod
    def stable_time_step(self, rod) -> float:
        """The largest stable time step of the model's integrator for this rod [s]."""

    @abstractmethod
    def stability_limit(self, material, n_elements: int) -> float:
        """The stable time step [s] of a rod of material in n_elements equal elements."""

    @abstractmethod
    def resolve(self, material, min_fragment_length: float, n_elements="auto", dt: float | None = None,
                fracture_model=None, warn: bool = True):
        """The automatic (or checked) mesh and time step of a cascade run (a resolution.Resolution)."""

    @abstractmethod
    def statics(self) -> "StaticsKernels":
        """What the statics solvers (Newton on the discrete energy) take from the model."""

    @abstractmethod
    def split(self, rod, vertex: int):
        """A copy of the rod broken at a joint (the crack through)."""

    @abstractmethod
    def crack_start(self, rod, vertex: int) -> np.ndarray:
        """The starting moments of a crack at a joint: an Openings.start row without its time."""

    @abstractmethod
    def joint_energy(self, rod, vertex: int) -> float:
        """The elastic energy a joint holds [J] (what a crack there releases)."""

    def history_fields(self) -> dict[str, str]:
        """Sample name -> unit."""
        return {f.name: f.unit for f in self.samples}

    def vtk_fields(self) -> dict[str, str]:
        """The samples written as VTK point data: sample name -> VTK name."""
        return {f.name: f.vtk for f in self.samples if f.vtk}


#: the rod models by name
_MODELS: dict[str, RodModel] = {}


def register_rod_model(model: RodModel) -> RodModel:
    """Add a rod model to the registry (ParameterError if its name is taken by another); returns it."""
    if not isinstance(model, RodModel) or not model.name:
        raise ParameterError("a rod model must be a named rodbreak RodModel instance")
    known = _MODELS.get(model.name)
    if known is not None and type(known) is not type(model):
        raise ParameterError(f"rod model {model.name!r} is registered already")
    _MODELS[model.name] = model
    return model


#: the rod models of the package, by name: the module that registers each (imported on first use)
BUILT_IN = {"kirchhoff": "rodbreak.rods.der.model", "cosserat": "rodbreak.rods.cosserat.model"}


def rod_models() -> tuple[str, ...]:
    """The rod models' names: the package's and those registered since."""
    return tuple(dict.fromkeys([*BUILT_IN, *_MODELS]))


def check_rod_model(name: "str | RodModel | None") -> str:
    """The name of a rod model (None: 'kirchhoff'), ParameterError naming rod_model unless it is one
    (without importing any model's kernels: cheap enough for a check before any work)."""
    if isinstance(name, RodModel):
        return name.name
    key = "kirchhoff" if name is None else name
    if key not in rod_models():
        raise ParameterError(f"rod_model must be one of {list(rod_models())}, got {name!r}")
    return key


def rod_model(name: "str | RodModel | None" = None) -> RodModel:
    """The RodModel of a name (None: the default, the discrete elastic rod 'kirchhoff')."""
    if isinstance(name, RodModel):
        return name
    key = check_rod_model(name)
    if key not in _MODELS:
        import importlib

        importlib.import_module(BUILT_IN[key])
    return _MODELS[key]
