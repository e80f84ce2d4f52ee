"""A named, ordered table of interchangeable parts: controllers, QP backends, guidance laws, navigator
modes, mission commands.

Each kind of part has one :class:`Registry`; a new part is one new module plus one ``register`` line.
The order of registration is the part's number where a parameter selects it (CTRL_TYPE, CTRL_BACKEND,
...), so parameters, command lines and benchmarks read their choices from here and never repeat a list.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from typing import Generic, TypeVar

T = TypeVar("T")


class _Lazy:
    """An entry named by ``"package.module:attribute"``, imported when first looked up."""

    def __init__(self, path: str) -> None:
        self.path = path

    def load(self):
        module, _, attribute = self.path.partition(":")
        return getattr(importlib.import_module(module), attribute)


class Registry(Generic[T]):
    """Parts of one ``kind`` by name, in registration order."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, T] = {}

    def register(self, name: str, entry: T) -> T:
        """Add ``entry`` under ``name`` (ValueError if the name is taken); returns ``entry``."""
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = entry
        return entry

    def register_lazy(self, name: str, path: str) -> None:
        """Add the entry ``path`` ("package.module:attribute") under ``name``, importing it only when it
        is first looked up: a command line that only lists the names does not load every solver."""
        self.register(name, _Lazy(path))

    def unregister(self, name: str) -> None:
        """Remove ``name`` (for tests that register a dummy part and must leave the table as found)."""
        del self._entries[name]

    def __getitem__(self, name: str) -> T:
        try:
            entry = self._entries[name]
        except KeyError:
            raise ValueError(f"unknown {self.kind} {name!r} (choose from {', '.join(self.names)})") from None
        if isinstance(entry, _Lazy):
            entry = self._entries[name] = entry.load()
        return entry

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._entries)

    def code(self, name: str) -> int:
        """The number a parameter uses for ``name`` (its registration index)."""
        self[name]
        return self.names.index(name)

    def name_of(self, code: int) -> str:
        """The name registered as number ``code``; ValueError if there is none."""
        if not 0 <= int(code) < len(self._entries):
            raise ValueError(f"{self.kind} number {code} is not registered (0..{len(self._entries) - 1})")
        return self.names[int(code)]

    def describe(self) -> str:
        """'0 name, 1 name, ...' for parameter help texts."""
        return ", ".join(f"{i} {name}" for i, name in enumerate(self.names))
