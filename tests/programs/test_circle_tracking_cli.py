import json
from pathlib import Path

import pytest

from tests.support.programs import circle_tracking as cli

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "circle_tracking.py"


@pytest.fixture(scope="module")
def all_json(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "out.json"
    proc = cli("--ctrl", "all", "--duration", "3", "--json", str(out))
    return proc, json.loads(out.read_text())


class TestCircleTrackingCLI:
    def test_all_controllers_json(self, all_json):
        """--ctrl all prints the table and writes the documented JSON shape."""
        proc, doc = all_json
        assert proc.returncode == 0, proc.stderr
        assert "RMSE" in proc.stdout and "Max error" in proc.stdout
        assert set(doc["results"]) == {"smc", "ftsmc", "ppsmc"}
        for entry in doc["results"].values():
            for key in ("rmse", "max_error"):
                assert set(entry[key]) == {"x", "y", "q1", "q2"}
                assert all(isinstance(v, float) for v in entry[key].values())
            assert set(entry["peak_torque"]) == {"q1", "q2"}
            assert set(entry["chattering_index"]) == {"q1", "q2"}
            assert isinstance(entry["settling_time_s"], float)
            assert entry["bound_violations"] == 0
            assert entry["diverged"] is False
        assert doc["scenario"]["duration_s"] == 3.0
        assert doc["scenario"]["dt_s"] == 1e-3

    def test_json_matches_printed_table(self, all_json):
        """The table prints the JSON's numbers (PPSMC X RMSE row)."""
        proc, doc = all_json
        value = f"{doc['results']['ppsmc']['rmse']['x']:.2e}"
        row = next(
            line for line in proc.stdout.splitlines() if line.startswith("X (m)")
        )
        assert value in row

    def test_set_override_reaches_gains(self, tmp_path):
        """--set changes the gains the run uses and the JSON reports them."""
        out = tmp_path / "o.json"
        proc = cli(
            "--ctrl",
            "smc",
            "--duration",
            "0.5",
            "--set",
            "smc.k2=4,6",
            "--json",
            str(out),
        )
        assert proc.returncode == 0, proc.stderr
        assert json.loads(out.read_text())["gains"]["smc"]["k2"] == [4.0, 6.0]

    @pytest.mark.slow
    def test_plots(self, tmp_path):
        """--plots writes the PNG figures."""
        proc = cli("--ctrl", "ppsmc", "--duration", "0.5", "--plots", str(tmp_path))
        assert proc.returncode == 0, proc.stderr
        names = sorted(p.name for p in tmp_path.glob("*.png"))
        assert names == [
            "cartesian_error_log.png",
            "cartesian_tracking.png",
            "ee_path.png",
            "joint_tracking.png",
            "normalised_error.png",
            "phase_portrait.png",
            "sliding_variable.png",
            "torques.png",
        ]

    def test_diverged_run_is_reported(self, tmp_path):
        """A PPSMC that leaves its bound is a result: exit 0, marked in JSON."""
        out = tmp_path / "d.json"
        proc = cli(
            "--ctrl",
            "all",
            "--duration",
            "1",
            "--set",
            "ppsmc.mu=200",
            "--json",
            str(out),
        )
        assert proc.returncode == 0, proc.stderr
        doc = json.loads(out.read_text())
        entry = doc["results"]["ppsmc"]
        assert entry["diverged"] is True
        assert entry["rmse"] is None
        assert 0 < entry["diverged_at_s"] < 1
        assert "left its bound" in entry["divergence"]
        assert doc["results"]["smc"]["diverged"] is False
        assert "at " in next(
            line for line in proc.stdout.splitlines() if line.startswith("diverged")
        )

    @pytest.mark.parametrize(
        ("args", "message"),
        [
            (
                ["--duration", "-1"],
                "error: --duration/--dt/--substeps: duration must be positive and "
                "finite, got -1.0",
            ),
            (
                ["--dt", "0"],
                "error: --duration/--dt/--substeps: dt must be positive and finite, "
                "got 0.0",
            ),
            (
                ["--set", "ppsmc.delta=1.5"],
                "error: --set ppsmc.delta=1.5: "
                "PPSMCGains.delta must be in (0, 1), got [1.5]",
            ),
            (
                ["--set", "smc.k2=a,b"],
                "error: --set smc.k2=a,b: expected numbers separated by commas "
                "(finite)",
            ),
            (
                ["--set", "ftsmc.a=4"],
                "error: --set ftsmc.a=4: FTSMCGains.a must be a "
                "positive odd integer, got 4",
            ),
            (
                ["--set", "ppsmc.psi0=0.2"],
                "error: PPSMC initial error of joint q1 is "
                "-0.1820 rad, outside the bound ±delta*psi0 = ±0.1600 rad; use psi0 "
                "above 0.2275 (e.g. ppsmc.psi0=0.284)",
            ),
            (
                ["--set", "scenario.q0=1"],
                "error: scenario.q0 needs 2 values for planar_2dof.urdf, got 1",
            ),
            (["--set", "smc"], "error: --set expects KEY=VALUE, got 'smc'"),
        ],
    )
    def test_bad_input(self, args, message):
        """Bad input exits 2 with one line naming the problem, no traceback."""
        proc = cli(*args)
        assert proc.returncode == 2
        assert proc.stderr.strip() == message

    def test_unknown_key_lists_keys(self):
        """An unknown --set key lists the valid ones."""
        proc = cli("--set", "smc.k9=1")
        assert proc.returncode == 2
        assert proc.stderr.startswith(
            "error: unknown --set key 'smc.k9'; valid keys: "
            "smc.lam, smc.k1, smc.k2, smc.switching, smc.phi, ftsmc.alpha"
        )

    def test_unreachable_circle(self):
        """A circle out of reach names the time and the point."""
        proc = cli("--set", "circle.radius=0.5")
        assert proc.returncode == 2
        assert proc.stderr.startswith(
            "error: reference at t = 0.000 s: target "
            "(0.8000, 0.0000, 0.3000) m is out of reach"
        )
        assert "Traceback" not in proc.stderr

    def test_output_checked_before_the_run(self, tmp_path):
        """An unwritable --json path is refused before anything runs."""
        proc = cli("--json", str(tmp_path))
        assert proc.returncode == 2
        assert proc.stderr.strip() == (
            f"error: cannot write --json: {tmp_path} is a folder, give a file"
        )
        assert "Circle tracking" not in proc.stdout

    def test_old_controller_name_is_an_alias(self, tmp_path):
        """--ctrl nftsmc still runs the NTSMC law."""
        out = tmp_path / "n.json"
        proc = cli("--ctrl", "nftsmc", "--duration", "0.2", "--json", str(out))
        assert proc.returncode == 0, proc.stderr
        doc = json.loads(out.read_text())
        assert set(doc["results"]) == {"nftsmc"}
        assert doc["gains"]["nftsmc"]["p"] == 5

    def test_unknown_controller(self):
        """An unknown controller is refused by the parser with status 2."""
        proc = cli("--ctrl", "pid")
        assert proc.returncode == 2
        assert "invalid choice: 'pid'" in proc.stderr
