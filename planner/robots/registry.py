"""The robots the planner knows by name: each declared once, here.

An entry says which model file the name loads, which controller the export writes for
(a kind naming a `planner.export.controllers.Controller`, as a string, so that robots does
not import export), the controller's J2/J3 convention, and the default export formats.
Everything that accepts a robot name reads this registry: the show schema and loader
(valid names, "did you mean"), ``planner check``, the model-file loader
(`planner.robots.load`), the export conventions and ``planner build``.

    >>> from planner.robots import registry
    >>> registry.get("fanuc_lrmate200ic").controller
    'fanuc'
    >>> registry.register(registry.RobotEntry(name="my_lrmate", model_file=
    ...     "fanuc_lrmate200ic.urdf", controller="fanuc", j3_from_horizontal=True))

A test may register a robot and remove it again (`register`, `unregister`).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass

from planner.errors import InputError


@dataclass(frozen=True, kw_only=True)
class RobotEntry:
    """One named robot.

    Attributes:
        name: the name show files and ``planner.robots.load`` use.
        model_file: the URDF/SDF file: a file name in the shipped models (the package
            ``planner.robots.models``, or the checkout's ``robots/`` folder) or an absolute
            path.
        controller: the export controller's kind (``"fanuc"``, ``"abb"``), or ``None``
            (no program: data files only).
        j3_from_horizontal: the controller's J3 is measured from the horizontal,
            J3 = q3 − q2 (FANUC); otherwise the controller's joints are the model's q.
        formats: the export formats written by default, or ``None`` for the controller's
            (its program, ``xml``, ``joints``).
        limits: limits a model file cannot carry, ``{"acceleration": (6 values, rad/s²)}``
            (and/or ``"torque"``, N·m, when the model file has no effort limits), used by
            `planner.robots.Limits.of` when the caller gives none; ``None``: none (no
            acceleration or torque limits are published for the shipped robots). Position
            and speed limits always come from the model file.
    """

    name: str
    model_file: str
    controller: str | None
    j3_from_horizontal: bool = False
    formats: tuple[str, ...] | None = None
    limits: Mapping[str, tuple[float, ...]] | None = None


_ROBOTS: dict[str, RobotEntry] = {}

#: The limit kinds a registry entry may declare (`RobotEntry.limits`).
REGISTRY_LIMITS = ("acceleration", "torque")


def register(entry: RobotEntry) -> RobotEntry:
    """Add (or replace) a named robot; returns it."""
    if not isinstance(entry, RobotEntry) or not entry.name:
        raise InputError("must be a RobotEntry with a name", name="entry", value=entry)
    unknown = sorted(set(entry.limits or {}) - set(REGISTRY_LIMITS))
    if unknown:
        raise InputError("limits the registry cannot declare (positions and speeds come "
                         "from the model file)", name=f"{entry.name}.limits", value=unknown,
                         valid=", ".join(REGISTRY_LIMITS))
    _ROBOTS[entry.name] = entry
    return entry


def unregister(name: str) -> None:
    """Remove a named robot (no error when it is not registered)."""
    _ROBOTS.pop(name, None)


def names() -> tuple[str, ...]:
    """The registered names, in registration order (the shipped robots first)."""
    return tuple(_ROBOTS)


def find(name) -> RobotEntry | None:
    """The entry of ``name``, or ``None`` (a path, an unknown name)."""
    try:
        return _ROBOTS.get(name)
    except TypeError:
        return None


def get(name) -> RobotEntry:
    """The entry of ``name``, or an `InputError` listing the registered names."""
    entry = find(name)
    if entry is None:
        raise InputError("not a registered robot", name="robot", value=name,
                         valid=", ".join(names()))
    return entry


class _ModelFiles(Mapping):
    """name → model file of the registered robots, a live view of the registry."""

    def __getitem__(self, name):
        entry = find(name)
        if entry is None:
            raise KeyError(name)
        return entry.model_file

    def __iter__(self) -> Iterator[str]:
        return iter(names())

    def __len__(self) -> int:
        return len(_ROBOTS)

    def __repr__(self) -> str:
        return repr(dict(self))


#: name → model file of every registered robot (a read-only live view).
MODEL_FILES: Mapping[str, str] = _ModelFiles()

register(RobotEntry(name="fanuc_lrmate200ic", model_file="fanuc_lrmate200ic.urdf",
                    controller="fanuc", j3_from_horizontal=True))
register(RobotEntry(name="abb_irb120", model_file="abb_irb120.urdf", controller="abb"))

__all__ = ["MODEL_FILES", "REGISTRY_LIMITS", "RobotEntry", "find", "get", "names", "register",
           "unregister"]
