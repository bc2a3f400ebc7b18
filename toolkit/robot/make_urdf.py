"""Write a planar point-mass arm URDF (the paper's Table 1 arm by default).

Usage::

    python -m toolkit.robot.make_urdf urdf/planar_2dof.urdf \
        toolkit/robot/urdf/planar_2dof.urdf
    python -m toolkit.robot.make_urdf arm3.urdf --lengths 0.25 0.2 0.15 --masses 2 1.5 1

The paper arm is committed twice, byte-equal: in ``urdf/`` (the project's
layout) and in ``toolkit/robot/urdf/`` (shipped in the wheel).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from ..exceptions import ToolkitError
from ..outputs import check_output_file, write_text
from .planar_arm import PAPER_LINK_LENGTHS, PAPER_LINK_MASSES, planar_arm_urdf_string


def main(argv: Sequence[str] | None = None) -> int:
    """Write the paper's Table 1 arm (or another one) to URDF files.

    Returns 0, or 2 after a one-line error (bad lengths or masses, a path
    that cannot be written), checked before anything is written.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", type=Path, nargs="+", help="URDF file(s) to write")
    parser.add_argument(
        "--lengths",
        type=float,
        nargs="+",
        default=PAPER_LINK_LENGTHS,
        help="link lengths [m]",
    )
    parser.add_argument(
        "--masses",
        type=float,
        nargs="+",
        default=PAPER_LINK_MASSES,
        help="link masses [kg]",
    )
    parser.add_argument("--name", default="planar_2dof", help="robot name")
    args = parser.parse_args(argv)
    try:
        outputs = [check_output_file(path, "URDF") for path in args.output]
        text = planar_arm_urdf_string(
            lengths=args.lengths, masses=args.masses, name=args.name
        )
        for output in outputs:
            write_text(output, text)
            print(f"wrote {output}")
    except (ToolkitError, OSError) as err:
        print(f"error: {' '.join(str(err).split())}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
