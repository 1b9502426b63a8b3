"""The commands as a user runs them (headless, small)."""

import json

from hacman_drake.cli import main


def test_demo_writes_recording_and_pictures(tmp_path, capsys):
    assert main(["demo", "--episodes", "1", "--policy", "scripted", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "episode 0: steps" in out and "final goal distance" in out
    html = (tmp_path / "recording.html").read_text()
    assert "meshcat" in html.lower() and len(html) > 10_000
    assert (tmp_path / "episode0_initial_cloud.png").stat().st_size > 10_000


def test_run_closes_the_loop_in_one_simulator(tmp_path, capsys):
    assert main(["run", "--policy", "scripted", "--episodes", "2", "--out", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "run_results.json").read_text())
    assert res["episodes"] == 2 and res["success_rate"] == 1.0
    assert "success 2/2" in capsys.readouterr().out
