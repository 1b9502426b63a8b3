import numpy as np
import pytest

from hacman_drake.twin.crosscheck import (
    CrosscheckConfig,
    mean_interval,
    pose_divergence,
    run_crosscheck,
    wilson_interval,
    write_report,
)


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-3) and hi == pytest.approx(0.9433, abs=1e-3)
    lo, hi = wilson_interval(20, 20)
    assert hi == 1.0 and lo == pytest.approx(0.8389, abs=1e-3)
    assert wilson_interval(0, 20)[0] == 0.0


def test_mcnemar_exact_known_values():
    from hacman_drake.twin.crosscheck import mcnemar_exact

    assert mcnemar_exact(0, 0) == 1.0
    assert mcnemar_exact(5, 1) == pytest.approx(0.21875)  # 2 * (1 + 6) / 64
    assert mcnemar_exact(0, 6) == pytest.approx(0.03125)


def test_paired_counts_split_the_pairs_and_test_the_discordant_ones():
    from hacman_drake.task.summary import mcnemar_exact, paired_counts

    c = paired_counts([1, 1, 0, 0, 1, 0], [1, 0, 0, 1, 0, 0])
    assert (c["both"], c["a_only"], c["b_only"], c["neither"]) == (1, 2, 1, 2)
    assert c["mcnemar_p"] == pytest.approx(mcnemar_exact(2, 1))


def test_mean_interval_and_pose_divergence():
    m, lo, hi = mean_interval(np.array([1.0, 2.0, 3.0]))
    assert m == 2.0 and lo == pytest.approx(2.0 - 2.4841, abs=1e-3) and hi == pytest.approx(2.0 + 2.4841, abs=1e-3)
    Xa, Xb = np.eye(4), np.eye(4)
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    Xb[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    Xb[:3, 3] = [0.03, 0.04, 0.0]
    dt, dr = pose_divergence(Xa, Xb)
    assert dt == pytest.approx(5.0) and dr == pytest.approx(30.0)


def test_missing_checkpoint_is_a_clear_cli_error(tmp_path, capsys):
    from hacman_drake.cli import main

    rc = main(["crosscheck", "--checkpoint", str(tmp_path / "nope"), "--episodes", "1", "--out", str(tmp_path / "out")])
    assert rc == 1
    assert "crosscheck:" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_one_episode_crosscheck_writes_table_and_plot(tmp_path):
    result = run_crosscheck(CrosscheckConfig(episodes=1, seed=5), log=lambda s: None)
    d, m = result.episodes["drake"][0], result.episodes["mujoco"][0]
    np.testing.assert_allclose(d.X_WG, m.X_WG)  # same goal from the same seed
    np.testing.assert_allclose(d.X_WO0[:3, :3], m.X_WO0[:3, :3], atol=1e-6)
    modes = {(r.source, r.mode) for r in result.replays}
    assert modes == {(e, m) for e in ("drake", "mujoco") for m in ("command", "resync", "action")}
    cmd = [r for r in result.replays if r.mode == "command" and r.step == 1]
    assert all(r.translation_cm < 2.0 for r in cmd)  # one replayed push lands within 2 cm
    paths = write_report(result, tmp_path, "test")
    text = paths["md"].read_text()
    assert "| drake |" in text and "| mujoco |" in text and "Wilson" in text and "McNemar" in text
    assert paths["png"].stat().st_size > 10_000
