"""The commands as a user runs them (headless, small)."""

import json

from test_meshcat_scene import check_bin_framed, check_ghost

from hacman_drake.cli import main
from hacman_drake.scenario import Scenario
from hacman_drake.viz.meshcat_scene import static_html_commands


def test_demo_writes_recording_and_pictures(tmp_path, capsys):
    assert main(["demo", "--episodes", "1", "--policy", "scripted", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "episode 0: steps" in out and "final goal distance" in out
    html = (tmp_path / "recording.html").read_text()
    assert "meshcat" in html.lower() and len(html) > 10_000
    assert (tmp_path / "recording_episode0.html").read_text() == html
    commands = static_html_commands(html)
    check_bin_framed(commands, Scenario().bin_bounds)  # not the default far-away view
    check_ghost(commands, bounds=Scenario().bin_bounds)  # the goal pose, translucent, in the bin
    assert any(c.get("type") == "set_animation" for c in commands)  # the episode's replay
    assert (tmp_path / "episode0_initial_cloud.png").stat().st_size > 10_000


def test_run_closes_the_loop_in_one_simulator(tmp_path, capsys):
    assert main(["run", "--policy", "scripted", "--episodes", "2", "--out", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "run_results.json").read_text())
    assert res["episodes"] == 2 and res["success_rate"] == 1.0
    assert "success 2/2" in capsys.readouterr().out
    assert (tmp_path / "critic_map_ep0_step0.png").exists() is False  # the scripted push has no critic map
    assert all(len(e["tilt_deg"]) == e["length"] for e in res["episodes_detail"])


def test_run_pictures_tilt_says_when_no_push_tipped_the_object(tmp_path, capsys):
    assert main(["run", "--policy", "scripted", "--episodes", "1", "--pictures", "tilt", "--out", str(tmp_path)]) == 0
    assert "no episode tilted the object" in capsys.readouterr().out


def test_run_and_crosscheck_take_the_checkpoints_variant_and_its_object_set(tmp_path, capsys):
    """A new user runs a 6D checkpoint with no --variant: the episodes have 6D goals on the
    variant's objects (it used to run single-planar on the cube whatever the checkpoint was)."""
    from hacman_drake.learning.checkpoint import checkpoint_variant
    from hacman_drake.twin.crosscheck import CrosscheckConfig

    ckpt = "models/checkpoints/single-6d"
    assert checkpoint_variant(ckpt) == "single-6d"
    assert checkpoint_variant(tmp_path) is None  # no checkpoint there: the caller's default applies
    assert main(["run", "--checkpoint", ckpt, "--episodes", "1", "--max-steps", "1", "--out", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "run_results.json").read_text())
    assert (res["variant"], res["object_set"]) == ("single-6d", "single-cube")
    assert "variant single-6d" in capsys.readouterr().out
    cc = CrosscheckConfig(policy="checkpoint", checkpoint=ckpt)
    assert (cc.variant, cc.object_set) == ("single-6d", "single-cube")
    assert CrosscheckConfig(variant="all-6d").object_set == "train"
