"""Names a package exports but imports on first use (PEP 562), so that importing the package
(and starting the command line) costs only what is used: scipy, pandas, pint, h5py and numba's
kernels load with the first name that needs them."""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable, Mapping


def lazy_exports(package: str, origins: Mapping[str, str], submodules: Mapping[str, str] | None = None
                 ) -> tuple[Callable[[str], object], Callable[[], list]]:
    """A module __getattr__ and __dir__ for package: each name of origins (name -> module, relative
    to package, e.g. '.rods.der.rod') imported from its module on first use, each name of submodules (name ->
    a module deeper in the package, e.g. 'io' -> '.output.io') that module, and any submodule by its name."""
    namespace = importlib.import_module(package).__dict__
    submodules = dict(submodules or {})

    def __getattr__(name: str):
        if name in origins:
            value = getattr(importlib.import_module(origins[name], package), name)
        elif name in submodules:
            value = importlib.import_module(submodules[name], package)
        elif not name.startswith("__") and importlib.util.find_spec(f"{package}.{name}") is not None:
            value = importlib.import_module(f"{package}.{name}")
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(origins) | set(submodules))

    return __getattr__, __dir__
