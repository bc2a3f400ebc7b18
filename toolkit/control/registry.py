"""Controllers by command-line name."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from ..exceptions import InvalidParameter
from .computed_torque import ComputedTorque
from .controller import Controller
from .ftsmc import FTSMC
from .ntsmc import NTSMC
from .ppsmc import PPSMC
from .robust_ppsmc import RobustPPSMC
from .smc import SMC

#: Every controller class by its name.
CONTROLLERS: Mapping[str, type[Controller]] = MappingProxyType(
    {cls.name: cls for cls in (SMC, FTSMC, PPSMC, NTSMC, RobustPPSMC, ComputedTorque)}
)

#: The paper's three controllers (``--ctrl all``).
PAPER_CONTROLLERS = ("smc", "ftsmc", "ppsmc")

#: Other names accepted for a controller (old names).
ALIASES: Mapping[str, str] = MappingProxyType({"nftsmc": "ntsmc"})


def controller_class(name: str) -> type[Controller]:
    """The controller class of a name or alias.

    Raises:
        InvalidParameter: for an unknown name, listing the known ones.
    """
    cls = CONTROLLERS.get(ALIASES.get(name, name))
    if cls is None:
        raise InvalidParameter(
            f"unknown controller '{name}'; known: {', '.join(CONTROLLERS)}"
        )
    return cls
