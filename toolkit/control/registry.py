"""Controllers by command-line name, and how to add one.

A new law is one module (its gains, its :class:`Controller` subclass with a
``name`` and an ``info``) plus one line: either add the class to
``_BUILT_IN`` below or call :func:`register` (as a decorator) where the law
is defined. Everything that reads :data:`CONTROLLERS` (the command lines,
sweeps, figures, the viewer) then knows it (docs/own_law.md).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from types import MappingProxyType
from typing import TypeVar

from ..exceptions import InvalidParameter
from .asmc import ASMC
from .computed_torque import ComputedTorque
from .controller import Controller
from .description import ControllerInfo, resolved
from .ftsmc import FTSMC
from .ismc import ISMC
from .ntsmc import NTSMC
from .observer import SUFFIX, with_observer
from .ppsmc import PPSMC
from .robust_ppsmc import RobustPPSMC
from .smc import SMC
from .sta import STA

_BUILT_IN: tuple[type[Controller], ...] = (
    SMC,
    FTSMC,
    PPSMC,
    NTSMC,
    RobustPPSMC,
    ComputedTorque,
    STA,
    ASMC,
    ISMC,
)
_REGISTRY: dict[str, type[Controller]] = {cls.name: cls for cls in _BUILT_IN}

#: Every controller class by its name (a read-only view of the registry).
CONTROLLERS: Mapping[str, type[Controller]] = MappingProxyType(_REGISTRY)

#: The paper's three controllers (``--ctrl all``).
PAPER_CONTROLLERS = ("smc", "ftsmc", "ppsmc")

#: Other names accepted for a controller (old names).
ALIASES: Mapping[str, str] = MappingProxyType({"nftsmc": "ntsmc"})

C = TypeVar("C", bound=type[Controller])

#: What a law's name may be: it is typed in ``--ctrl a,b`` lists, ``--set
#: name.key=value`` keys, ``name+dob`` and file names.
NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_-]*")


def check_name(name: object) -> str:
    """``name`` if it can name a law, else the error saying why.

    Raises:
        InvalidParameter: not a string, empty, ending in ``+dob``, or with
            a character other than letters, digits, ``_`` and ``-`` (inner).
    """
    if not isinstance(name, str):
        raise InvalidParameter(
            f"a controller's name must be a string, got {name!r} "
            f"({type(name).__name__})"
        )
    if name.endswith(SUFFIX):
        raise InvalidParameter(
            f"controller name '{name}' ends in '{SUFFIX}', which names the law "
            f"'{name.removesuffix(SUFFIX)}' with the disturbance observer; register "
            f"'{name.removesuffix(SUFFIX)}' and run it as '{name}'"
        )
    if NAME.fullmatch(name) is None:
        raise InvalidParameter(
            f"controller name {name!r} must be letters, digits, '_' or '-' (not "
            "empty, no spaces, commas, dots or '+'): it is typed in --ctrl lists, "
            "--set keys and file names"
        )
    return name


def register(cls: C) -> C:
    """Add a controller class to :data:`CONTROLLERS` under ``cls.name``.

    Usable as a class decorator. Registering the same class twice is a
    no-op. Runs in worker processes (``--workers N``) need the module that
    registers the law imported there too (as the built-in laws are).

    Raises:
        InvalidParameter: not a Controller subclass, a name that cannot name
            a law (:func:`check_name`: not a string, empty, ``+dob`` at the
            end, spaces, commas...) or one that is taken by another class or
            an alias.
    """
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise InvalidParameter(f"register takes a Controller subclass, got {cls!r}")
    check_name(cls.name)
    taken = _REGISTRY.get(cls.name)
    if (taken is not None and taken is not cls) or cls.name in ALIASES:
        raise InvalidParameter(
            f"controller name '{cls.name}' is taken; give {cls.__name__} another name"
        )
    _REGISTRY[cls.name] = cls
    return cls


def unregister(name: str) -> None:
    """Remove a law added by :func:`register` (the built-in laws stay).

    Raises:
        InvalidParameter: a built-in or unknown name.
    """
    if name not in _REGISTRY or any(cls.name == name for cls in _BUILT_IN):
        raise InvalidParameter(f"'{name}' is not a registered user controller")
    del _REGISTRY[name]


def controller_class(name: str) -> type[Controller]:
    """The controller class of a name or alias (``smc+dob``: SMC observed).

    Raises:
        InvalidParameter: for an unknown name, listing the known ones.
    """
    if name.endswith(SUFFIX):  # a law with the disturbance observer
        return with_observer(controller_class(name.removesuffix(SUFFIX)))
    cls = CONTROLLERS.get(ALIASES.get(name, name))
    if cls is None:
        raise InvalidParameter(
            f"unknown controller '{name}'; known: {', '.join(CONTROLLERS)}"
        )
    return cls


def describe(name: str) -> ControllerInfo:
    """The description of the law a name (or a label "smc sat φ=0.05") starts with.

    Unknown names (a run labelled by the user) get the defaults: the name in
    upper case and a spare colour, so figures never fail on a label.
    """
    head = name.partition(" ")[0]
    try:
        return controller_class(head).description()
    except InvalidParameter:
        return resolved(ControllerInfo(), head)


def colors() -> dict[str, str]:
    """Colour ``#rrggbb`` of every registered law and alias, by name."""
    table = {name: cls.description().color for name, cls in CONTROLLERS.items()}
    table.update({alias: table[target] for alias, target in ALIASES.items()})
    return table
