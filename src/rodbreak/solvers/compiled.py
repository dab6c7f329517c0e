"""The compiled loop of one rod model and one criteria table, built from solvers.loop_template.

build(model) binds the template's free names (prepare, advance, record_sample, ...) to the model's
kernels (RodModel.kernels) and criterion_0..7 to the table's stress kernels, and compiles each
template function as a function of its own, in a module of its own registered in sys.modules (numba
rebuilds a cached function's environment by importing its module). Each function is cached on disk
like every kernel (jit.kernel), under a name that carries a tag: the model's name and a hash of
the template, the model's kernel sources and the criteria's code, so that a changed model or
criterion is compiled again rather than read from a stale cache, and two models never share one.
"""

from __future__ import annotations

import hashlib
import sys
import types
from pathlib import Path

from ..rods.jit import inner_kernel, kernel
from ..model.criteria import MAX_CRITERIA, criteria
from . import loop_template

#: the built loops: (tag) -> module
_BUILT: dict[str, types.ModuleType] = {}


def _code_digest(function) -> bytes:
    """Bytes that change when a kernel's Python code does (its bytecode, names and constants,
    nested code objects included; no addresses)."""
    def digest(code: types.CodeType) -> bytes:
        parts = [code.co_code, repr(code.co_names).encode()]
        for const in code.co_consts:
            parts.append(digest(const) if isinstance(const, types.CodeType) else repr(const).encode())
        return b"|".join(parts)

    return digest(getattr(function, "py_func", function).__code__)


#: the criteria's stress functions as compiled inner kernels, by function
_CRITERIA_KERNELS: dict = {}


def compiled_criterion(function):
    """A criterion's stress function as an inner kernel (inline="always"), compiled once per
    function (cached on disk beside its source); one compiled already passes through."""
    if hasattr(function, "py_func"):
        return function
    if function not in _CRITERIA_KERNELS:
        _CRITERIA_KERNELS[function] = inner_kernel(inline="always")(function)
    return _CRITERIA_KERNELS[function]


def loop_tag(model) -> str:
    """The tag of a model's loop with the current criteria table: '<model>_<12 hex digits>'."""
    digest = hashlib.sha1(model.name.encode())
    for path in (Path(loop_template.__file__), *model.kernel_sources()):
        digest.update(Path(path).read_bytes())
    for criterion in criteria():
        digest.update(criterion.name.encode())
        digest.update(_code_digest(criterion.stress_squared))
    return f"{model.name}_{digest.hexdigest()[:12]}"


#: the built loops by (model, the criteria table's names and stress functions): the fast path of build
_BY_TABLE: dict[tuple, types.ModuleType] = {}


def build(model) -> types.ModuleType:
    """The module of compiled loop functions (loop_template.COMPILED) of a rod model with the
    current criteria table, built once per process and tag (every call of the loop asks for it:
    a dictionary lookup once built)."""
    key = (type(model), model.name, tuple((c.name, c.stress_squared) for c in criteria()))
    if key in _BY_TABLE:
        return _BY_TABLE[key]
    tag = loop_tag(model)
    if tag in _BUILT:
        _BY_TABLE[key] = _BUILT[tag]
        return _BUILT[tag]
    name = f"{__name__}.loop_{tag}"
    module = types.ModuleType(name, f"The time loop of rod model {model.name!r} (built by {__name__}).")
    namespace = module.__dict__
    namespace.update({k: v for k, v in vars(loop_template).items() if not k.startswith("__")})
    namespace.update(model.kernels())
    sys.modules[name] = module
    for function, (from_python, options) in loop_template.COMPILED.items():
        template = getattr(loop_template, function)
        copy = types.FunctionType(template.__code__, namespace, function, template.__defaults__)
        copy.__qualname__ = f"{function}_{tag}"
        copy.__doc__ = template.__doc__
        copy.__module__ = name
        namespace[function] = (kernel if from_python else inner_kernel)(**options)(copy)
    table = criteria()
    for code in range(MAX_CRITERIA):  # (compiled on first call: every name is bound by then)
        namespace[f"criterion_{code}"] = (compiled_criterion(table[code].stress_squared) if code < len(table)
                                          else namespace["no_criterion"])
    _BUILT[tag] = _BY_TABLE[key] = module
    return module
