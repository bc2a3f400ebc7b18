"""The options of the example loops (``own_loop.py``, ``realtime_loop.py``), checked."""

from __future__ import annotations

from ..exceptions import InvalidParameter

#: Highest loop rate [Hz] the examples take (a real arm's bus: 1 kHz for a
#: Panda, a few kHz at most; ``run_loop`` itself refuses above its MAX_RATE).
MAX_RATE = 10_000.0


def check_timing(rate: float, duration: float, length: float) -> None:
    """Refuse a rate outside (0, MAX_RATE] Hz or a duration outside (0, length] s.

    Raises:
        InvalidParameter: naming the option and a value that is taken.
    """
    if not 0 < rate <= MAX_RATE:
        raise InvalidParameter(
            f"--rate must be in (0, {MAX_RATE:g}] Hz, got {rate:g} (use --rate 1000)"
        )
    if not 0 < duration <= length:
        raise InvalidParameter(
            f"--duration must be in (0, {length:g}] s, the reference's length, got "
            f"{duration:g} (use --duration {length:g})"
        )
