"""Put one mutant into a source file, run the test meant to catch it, restore."""

import subprocess
import sys


def caught(path: str, old: str, new: str, test: str) -> tuple[bool, str]:
    """Whether ``test`` fails with ``old`` replaced once by ``new`` in ``path``.

    Returns the verdict and pytest's last line; the file is restored whatever
    happens.
    """
    src = open(path, encoding="utf-8").read()
    assert old in src, (path, old)
    open(path, "w", encoding="utf-8").write(src.replace(old, new, 1))
    try:
        command = [sys.executable, "-m", "pytest", "-q", "-x", "-p",
                   "no:cacheprovider", "-n", "0", test]  # fmt: skip
        r = subprocess.run(command, capture_output=True, text=True)
    finally:
        open(path, "w", encoding="utf-8").write(src)
    return r.returncode != 0, (r.stdout.strip().splitlines() or ["(no output)"])[-1]
