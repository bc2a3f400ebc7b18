"""Print each file's size in MB (10^6 bytes): python docs/checks/size.py FILE..."""

from __future__ import annotations

import sys
from pathlib import Path

if __name__ == "__main__":
    for name in sys.argv[1:]:
        print(f"{name}: {Path(name).stat().st_size / 1e6:.2f} MB")
