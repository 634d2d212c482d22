"""One registry type: named things a user or another package adds (tasks, sensors,
environment generators, learners, variable catalogs, fusion methods).

A :class:`Registry` maps names to items of one kind. ``register`` adds one (a name
taken already is an error, naming both origins), ``get`` looks one up (an unknown name
is an error that suggests the nearest name), ``names`` lists them, ``unregister``
removes one. Each registry may read an entry-point group (``fuzzyevo.tasks``,
``fuzzyevo.sensors``, ...), once, on its first lookup, so another package adds its
items by declaring them in its metadata::

    [project.entry-points."fuzzyevo.sensors"]
    proximity = "mypackage.sensors:proximity"

Two kinds of entry point, chosen by the registry:

* *named* (``provider`` is None): the entry point's name is the item's name and its
  object is the item; it is loaded when that name is first asked for (listing the
  names loads nothing).
* *providing* (``provider`` given): every entry point of the group is loaded on the
  first lookup, and ``provider(entry_point_name, loaded_object)`` says which
  ``(name, item)`` pairs it brings (a callable returning tasks, a module that
  registers on import, ...).

``shipped`` entry points ("module:attribute") are loaded as if the package's metadata
listed them, when it does not (a source tree that is not installed).

Tests register temporarily with :meth:`Registry.temporarily` (one item, removed on
exit) or :meth:`Registry.restoring` (whatever the block registers is undone)::

    with tasks.REGISTRY.temporarily("crowded", Task(...)):
        ...

This module imports nothing of fuzzyevo but its errors, so any layer can hold a
registry.
"""

from __future__ import annotations

import difflib
import functools
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from importlib import import_module
from importlib.metadata import EntryPoint, entry_points
from typing import Any, Generic, TypeVar

from fuzzyevo.errors import FuzzyevoError

T = TypeVar("T")

__all__ = ["Registry", "RegistryError", "did_you_mean", "nearest_name"]


class RegistryError(FuzzyevoError):
    """An unknown name, a name registered twice, or an entry point that cannot load."""


def nearest_name(name: str, names: Iterable[str]) -> str | None:
    """The name in ``names`` closest to ``name`` (difflib's ratio of at least 0.6)."""
    found = difflib.get_close_matches(name, list(names), n=1, cutoff=0.6)
    return found[0] if found else None


def did_you_mean(name: str, names: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the nearest name, or ``""``."""
    near = nearest_name(name, names)
    return f" (did you mean {near!r}?)" if near is not None else ""


def _load_value(value: str) -> Any:
    """What an entry point's value names ("module" or "module:attribute.attribute")."""
    module, _, attributes = value.partition(":")
    loaded: Any = import_module(module.strip())
    for attribute in filter(None, attributes.strip().split(".")):
        loaded = getattr(loaded, attribute)
    return loaded


class Registry(Generic[T]):
    """Named items of one kind, with one entry-point discovery.

    kind: what an item is, for messages ("task", "sensor", ...).
    plural: the same in the plural (default: kind + "s").
    group: the entry-point group read on the first lookup (None: none).
    check: ``check(name, item) -> item``, raising on an item that is not of the kind
        (called for every registration, entry points' too).
    provider: see the module's documentation (None: named entry points).
    shipped: "module:attribute" entry points loaded when the metadata lacks them.
    builtin: the items that ship with the registry (:meth:`unregister` refuses them).
    changed: called after every change (caches built from the items).
    error: the exception type raised (a :class:`~fuzzyevo.errors.FuzzyevoError`).
    """

    def __init__(
        self,
        kind: str,
        group: str | None = None,
        *,
        plural: str | None = None,
        check: Callable[[str, Any], T] | None = None,
        provider: Callable[[str, Any], Iterable[tuple[str, T]]] | None = None,
        shipped: tuple[str, ...] = (),
        builtin: Mapping[str, T] | None = None,
        changed: Callable[[], None] | None = None,
        error: type[FuzzyevoError] = RegistryError,
    ) -> None:
        self.kind = kind
        self.plural = plural or f"{kind}s"
        self.group = group
        self._check = check
        self._provider = provider
        self._shipped = shipped
        self._protected = frozenset(builtin or ())
        self._changed = changed
        self._error = error
        self._items: dict[str, T] = {}
        self._origins: dict[str, str] = {}
        self._pending: dict[str, EntryPoint] = {}  # named entry points not loaded yet
        self._discovered = group is None and not shipped
        for name, item in (builtin or {}).items():
            self._add(name, item, "fuzzyevo")

    # ------------------------------------------------------------ discovery

    def discover(self) -> None:
        """Read the entry-point group (once; every lookup calls this first)."""
        if self._discovered:
            return
        self._discovered = True  # first: a provider may look items up while loading
        found = list(entry_points(group=self.group)) if self.group else []
        values = {point.value for point in found}
        for value in self._shipped:
            if value not in values:
                self._provide(value, value, functools.partial(_load_value, value))
        for point in found:
            if self._provider is None:
                self._refuse_taken(point.name, f"entry point {point.value} ({self.group})")
                self._pending[point.name] = point
            else:
                self._provide(point.name, point.value, point.load)

    def _provide(self, name: str, origin: str, load: Callable[[], Any]) -> None:
        try:
            loaded = load()
        except Exception as error:  # a broken plug-in names itself
            raise self._error(
                f"the {self.kind} entry point {origin} ({self.group}) cannot be loaded: "
                f"{type(error).__name__}: {error}"
            ) from None
        if self._provider is None:
            self._add(name, loaded, origin)
            return
        for item_name, item in self._provider(name, loaded):
            self._add(item_name, item, origin)

    def _load_pending(self, name: str) -> T:
        point = self._pending[name]
        try:
            loaded = point.load()
        except Exception as error:  # any failure of a third-party import: say which
            raise self._error(
                f"the {self.kind} {name!r} ({point.value}) cannot be loaded: "
                f"{type(error).__name__}: {error}"
            ) from None
        del self._pending[name]
        return self._add(name, loaded, f"entry point {point.value} ({self.group})")

    # ------------------------------------------------------------ changes

    def _refuse_taken(self, name: str, origin: str) -> None:
        if name in self._items or name in self._pending:
            before = self._origins.get(name) or f"entry point {self._pending[name].value}"
            raise self._error(
                f"the {self.kind} {name!r} is registered twice (by {before} and by {origin})"
            )

    def _add(self, name: str, item: Any, origin: str) -> T:
        checked = self._check(name, item) if self._check is not None else item
        self._refuse_taken(name, origin)
        self._items[name] = checked
        self._origins[name] = origin
        if self._changed is not None:
            self._changed()
        return checked

    def register(self, name: str, item: T, origin: str = "register") -> T:
        """Add ``item`` as ``name``; a name taken already is an error."""
        self.discover()
        return self._add(name, item, origin)

    def unregister(self, name: str) -> None:
        """Remove ``name`` (not a shipped item)."""
        self.discover()
        if name in self._protected:
            raise self._error(f"the shipped {self.kind} {name!r} cannot be removed")
        if name not in self._items and name not in self._pending:
            raise self._error(
                f"no {self.kind} {name!r} is registered{did_you_mean(name, self.names())}"
            )
        self._items.pop(name, None)
        self._origins.pop(name, None)
        self._pending.pop(name, None)
        if self._changed is not None:
            self._changed()

    # ------------------------------------------------------------ lookups

    def get(self, name: str) -> T:
        """The item called ``name``; an unknown name suggests the nearest one."""
        self.discover()
        if name in self._items:
            return self._items[name]
        if name in self._pending:
            return self._load_pending(name)
        known = self.names()
        listed = ", ".join(known) or "none"
        raise self._error(
            f"unknown {self.kind} {name!r}{did_you_mean(name, known)} ({self.plural}: {listed})"
        )

    def names(self) -> tuple[str, ...]:
        """Every name, in registration order (named entry points last, not loaded)."""
        self.discover()
        return (*self._items, *self._pending)

    def items(self) -> tuple[tuple[str, T], ...]:
        """Every (name, item), in registration order (every entry point loaded)."""
        self.discover()
        for name in list(self._pending):
            self._load_pending(name)
        return tuple(self._items.items())

    def values(self) -> tuple[T, ...]:
        return tuple(item for _, item in self.items())

    def origin(self, name: str) -> str:
        """Who registered ``name`` (a function, or an entry point's value)."""
        self.get(name)
        return self._origins[name]

    def __contains__(self, name: object) -> bool:
        self.discover()
        return name in self._items or name in self._pending

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, group={self.group!r})"

    # ------------------------------------------------------------ for tests

    @contextmanager
    def temporarily(self, name: str, item: T, origin: str = "temporarily") -> Iterator[T]:
        """Register ``item`` as ``name`` for the block, and remove it after."""
        registered = self.register(name, item, origin)
        try:
            yield registered
        finally:
            if name in self._items:
                self._items.pop(name)
                self._origins.pop(name, None)
                if self._changed is not None:
                    self._changed()

    @contextmanager
    def restoring(self, rediscover: bool = False) -> Iterator[Registry[T]]:
        """Undo, on exit, whatever the block registers or removes. ``rediscover``: the
        block starts with the entry points not read yet (to test a discovery)."""
        before = (
            dict(self._items),
            dict(self._origins),
            dict(self._pending),
            self._discovered,
        )
        if rediscover:
            for name in [n for n, o in self._origins.items() if o.startswith("entry point")]:
                del self._items[name], self._origins[name]
            self._pending.clear()
            self._discovered = self.group is None and not self._shipped
        try:
            yield self
        finally:
            self._items, self._origins, self._pending, self._discovered = before
            if self._changed is not None:
                self._changed()
