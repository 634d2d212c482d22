"""numba's ``njit`` for fuzzyevo's kernels, with an on-disk cache that knows their
dependencies.

numba caches a compiled function keyed on its own source file only. A kernel that
inlines a helper from another module (the simulator inlines the fuzzy kernels, which
inline the quadrature) keeps running the *old* helper after that module changes,
silently: after a ``git pull`` that touched ``fuzzy/compiled.py`` but not
``world/simulator.py``, the simulator would compute with stale membership code. So for
fuzzyevo's own files the cache's source stamp also carries a fingerprint of every
kernel module of the package, and of the modules whose values kernels compile in as
constants (their contents, not their times): any change to any of them recompiles
every kernel once.

Every kernel module decorates with :func:`njit` from here (which installs the stamp
before the first decoration creates a cache).
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba as nb
from numba.core import caching

PACKAGE = Path(__file__).resolve().parent


#: Modules without kernels whose values kernels compile in as constants: the sensor
#: table gives the columns ``world/step.py``'s ``sense`` writes.
CONSTANT_MODULES = ("world/sensors.py",)


def kernel_modules() -> list[Path]:
    """Every module of the package that compiles kernels or gives them constants."""
    return [
        path
        for path in sorted(PACKAGE.rglob("*.py"))
        if path.relative_to(PACKAGE).as_posix() in CONSTANT_MODULES or b"njit(" in path.read_bytes()
    ]


@functools.cache
def kernel_fingerprint() -> str:
    """SHA-256 over the contents of every :func:`kernel_modules` module."""
    digest = hashlib.sha256()
    for path in kernel_modules():
        digest.update(path.relative_to(PACKAGE).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


class _PackageStamp:
    """Mixed into numba's file-backed cache locators, for fuzzyevo's files only."""

    def get_source_stamp(self) -> Any:
        return (super().get_source_stamp(), kernel_fingerprint())  # type: ignore[misc]

    @classmethod
    def from_function(cls, py_func: Callable, py_file: str) -> Any:
        if not Path(py_file).resolve().is_relative_to(PACKAGE):
            return None
        return super().from_function(py_func, py_file)  # type: ignore[misc]


def _install() -> None:
    implementation = getattr(caching, "CacheImpl", None)
    if implementation is None:
        # older numba names it _CacheImpl; mypy only knows the installed numba's name
        implementation = caching._CacheImpl  # type: ignore[attr-defined]
    names = ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")
    ours = [
        type(f"Fuzzyevo{name}", (_PackageStamp, base), {})
        for name in names
        if (base := getattr(caching, name, None) or getattr(caching, f"_{name}", None))
    ]
    if not any(c.__name__.startswith("Fuzzyevo") for c in implementation._locator_classes):
        implementation._locator_classes[:0] = ours


_install()


def njit(**options: Any) -> Callable:
    """``numba.njit(cache=True, error_model="numpy", **options)``, cached with the
    package fingerprint.

    ``error_model="numpy"``: a float division is IEEE division, with no zero test that
    raises ``ZeroDivisionError``. The raising path is an out-of-line call, and one in
    an inlined helper made the per-state fuzzy kernel six times slower (measured:
    3.1M to 0.55M inferences/s for one division per input column). The kernels never
    divide by zero on purpose; the results of every other division are the same.
    """
    return nb.njit(cache=True, **{"error_model": "numpy", **options})
