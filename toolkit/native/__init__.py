"""The compiled closed loop (``loop.cpp``), if it was built and fits this pin.

The laws are written once in ``laws.hpp``; the closed loop runs them, and so
does ``CycleLaw`` (``cycle_law.hpp``), one control cycle at a time, for the
real-time runner (:mod:`toolkit.sim.native_law`).

The extension ``toolkit.native._native`` is compiled at install time against
the headers and ``libpinocchio_default`` of the pin wheel (CMakeLists.txt);
it records the pin version it was built against and is refused under
another one (its Model layout and library are that version's). Without it
every run uses the Python loop, which is the specification the native loop
follows (:mod:`toolkit.sim.native`).

:func:`extension` is the module or None; :func:`unavailable` says why not.
This module imports nothing else of the toolkit (it sits below every layer).
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import warnings
from types import ModuleType

#: Codes of the laws and switching laws, as loop.cpp numbers them.
LAWS = {
    "smc": 0,
    "ftsmc": 1,
    "ppsmc": 2,
    "ct": 3,
    "ntsmc": 4,
    "rppsmc": 5,
    "sta": 6,
    "asmc": 7,
    "ismc": 8,
}
SWITCHING = {"sign": 0, "sat": 1, "tanh": 2}
#: Why a run stopped, as loop.cpp reports it.
STOP_NONE, STOP_NONFINITE, STOP_BOUND, STOP_TOO_FAST = 0, 1, 2, 3


class NativeLoopWarning(UserWarning):
    """The native loop cannot be used here (not built, or another pin)."""


def _load() -> tuple[ModuleType | None, str | None]:
    """The extension and None, or None and why it is not usable."""
    if importlib.util.find_spec(f"{__name__}._native") is None:
        return None, "the native loop is not built (no C++ compiler at install time?)"
    try:
        # Pinocchio first: its libpinocchio_default (and Boost's serialization)
        # are then loaded, so the extension finds them by name even when pin
        # lies in another site-packages than the toolkit (its RUNPATH points
        # to the cmeel.prefix beside it).
        import pinocchio  # noqa: F401

        from . import _native  # type: ignore[attr-defined]
    except ImportError as err:
        return None, f"the native loop does not import ({err})"
    try:
        pin_version = importlib.metadata.version("pin")
    except importlib.metadata.PackageNotFoundError:
        pin_version = "unknown"
    if _native.PIN_VERSION != pin_version:
        return None, (
            f"the native loop was built against pin {_native.PIN_VERSION} but "
            f'pin {pin_version} is installed (pip install -e ".[dev]" rebuilds it)'
        )
    return _native, None


_EXTENSION, _REASON = _load()
_warned = False


def extension() -> ModuleType | None:
    """The compiled module, or None when it is absent or refused."""
    return _EXTENSION


def unavailable() -> str | None:
    """Why the native loop cannot run at all (one line), or None."""
    return _REASON


def warn_once() -> None:
    """Say once per process, as a :class:`NativeLoopWarning`, why it is absent."""
    global _warned
    if _REASON is not None and not _warned:
        _warned = True
        warnings.warn(
            f"{_REASON}; runs use the Python loop", NativeLoopWarning, stacklevel=4
        )
