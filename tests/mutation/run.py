"""Mutation-test the numerical core with mutmut and print the kill rate per module.

Run from the repository root: python tests/mutation/run.py [--fresh] [names...]
(or ``--summary`` to print the table of the results already in ``mutants/``)

The modules and the test selection are in ``[tool.mutmut]`` of pyproject.toml;
docs/testing.md records the last kill rate and explains every survivor.
``--fresh`` deletes ``mutants/`` first (mutmut otherwise reuses old results);
extra arguments are mutant-name globs passed to ``mutmut run``, e.g.
``"toolkit.control.smc*"``. Needs ``pip install mutmut`` (the ``mutation``
extra). Uses two worker processes.
"""

import json
import os
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: mutmut's exit codes (mutmut/stats.py) by what they mean here.
KILLED = {1, 3, 36, -24, 24, 152, 255, -11, -9}  # test failure, crash, timeout
SURVIVED = {0}
NO_TESTS = {5, 33}


def summarise(root: Path) -> int:
    """Print killed/run per mutated module and list the survivors; return them.

    A mutant not run yet (its exit code is None: a partial run, or a glob
    that left it out) counts in "not run", not in the total.
    """
    rows, survivors = [], []
    for meta in sorted((root / "mutants" / "toolkit").rglob("*.py.meta")):
        codes = json.loads(meta.read_text())["exit_code_by_key"]
        if not codes:
            continue
        c = Counter(
            "not run"
            if v is None
            else "killed"
            if v in KILLED
            else "survived"
            if v in SURVIVED
            else "no tests"
            if v in NO_TESTS
            else "other"
            for v in codes.values()
        )
        module = str(meta.relative_to(root / "mutants"))[: -len(".meta")]
        run = len(codes) - c["not run"]
        rows.append(
            (module, c["killed"], run, c["survived"], c["no tests"], c["not run"])
        )
        survivors += [k for k, v in codes.items() if v in SURVIVED | NO_TESTS]
    width = max((len(r[0]) for r in rows), default=10)
    print(f"\n{'module':<{width}}  killed/run  survived  no tests  not run")
    for module, killed, run, surv, none, left in rows:
        rate = f"{100 * killed / run:5.1f} %" if run else "    -  "
        print(
            f"{module:<{width}}  {killed:>5}/{run:<5} {rate}  {surv:>8}  {none:>8}"
            f"  {left:>7}"
        )
    killed = sum(r[1] for r in rows)
    total = sum(r[2] for r in rows)
    if total:
        rate = f"({100 * killed / total:.1f} %)"
        print(f"{'total':<{width}}  {killed:>5}/{total:<5} {rate}")
    for name in survivors:
        print("survivor:", name)
    return len(survivors)


def main(argv: list[str]) -> int:
    """Run mutmut from the repository root with the tests importing this tree."""
    if argv[:1] == ["--summary"]:  # print the table of the last run only
        summarise(ROOT)
        return 0
    if argv[:1] == ["--fresh"]:
        shutil.rmtree(ROOT / "mutants", ignore_errors=True)
        argv = argv[1:]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    command = [sys.executable, "-m", "mutmut", "run", "--max-children", "2", *argv]
    r = subprocess.run(command, cwd=ROOT, env=env)
    summarise(ROOT)
    return r.returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
