"""Runs mean what they say and survive faults: splits, resume, sizes, complete configs, Ctrl-C,
killed workers and failed checkpoint writes (toy env, tiny budgets)."""

import csv
import json
import os
import resource
import signal
import subprocess
import sys
import time

import pytest
import yaml

from hacman_drake import REPO_ROOT, cli
from hacman_drake.learning import checkpoint as ckpt
from hacman_drake.learning.collect import InProcessCollector, ProcessCollector
from hacman_drake.learning.configs import apply_overrides, save_config
from hacman_drake.learning.train import RunOptions, Trainer


def _opts(out, steps, **kw):
    return RunOptions(variant="toy-planar", out_dir=out, total_steps=steps, num_workers=2, processes=False,
                      progress=False, tensorboard=False, **kw)


def _steps(csv_path):
    with open(csv_path, newline="") as f:
        return [int(r["step"]) for r in csv.DictReader(f)]


def _train(tmp_path, cfg, *extra):
    save_config(cfg, tmp_path / "tiny.yaml")
    return cli.main(["train", "--variant", "toy-planar", "--steps", "40", "--workers", "2", "--out",
                     str(tmp_path / "run"), "--config", str(tmp_path / "tiny.yaml"), "--in-process", "--no-progress",
                     "--device", "cpu", *extra])


# ---------------------------------------------------------------- results that mean what they say
def test_training_variants_use_the_train_split():
    from hacman_drake.envs import make_env
    from hacman_drake.objects.dataset import load_split

    train = set(load_split()["train"])
    for variant, n in (("all-6d", 32), ("cylindrical-planar", 9), ("cylindrical-6d-fixed-init", 9),
                       ("cylindrical-6d", 9)):
        env = make_env(variant, seed=0)
        names = {o.name for o in env.unwrapped._objects}
        assert len(names) == n and names <= train, variant  # before: all-6d drew from all 44
        env.close()


def test_cylindrical_variants_are_the_papers_three_task_configurations():
    from hacman_drake.envs.pose_alignment import VARIANT_CONFIGS

    tasks = {v: VARIANT_CONFIGS[v]["task"] for v in VARIANT_CONFIGS if v.startswith("cylindrical")}
    assert tasks == {"cylindrical-planar": "planar", "cylindrical-6d-fixed-init": "6d-fixed-init",
                     "cylindrical-6d": "6d"}


def test_eval_split_maps_to_the_variants_object_family():
    from hacman_drake.objects.dataset import object_set_for_split

    assert object_set_for_split("train", "unseen-category") == "unseen-category"
    assert object_set_for_split("cylindrical-train", "unseen-instance") == "cylindrical-unseen-instance"


def test_eval_labels_the_object_set_it_ran_and_writes_under_runs(tmp_path, tiny_cfg, monkeypatch, capsys):
    assert _train(tmp_path, tiny_cfg) == 0
    monkeypatch.chdir(tmp_path)  # the default results folder is runs/ under the working directory
    assert cli.main(["eval", "--checkpoint", str(tmp_path / "run"), "--episodes", "2", "--workers", "1",
                     "--in-process", "--device", "cpu", "--split", "unseen-category"]) == 0
    (folder,) = (tmp_path / "runs").iterdir()
    assert folder.name.endswith("-toy-planar-unseen-category")
    assert json.loads((folder / "results.json").read_text())["split"] == "unseen-category"
    assert not list((tmp_path / "run").glob("**/eval-*"))  # nothing written beside the checkpoint


def test_eval_report_has_the_common_categories_row():
    from hacman_drake.learning.evaluate import add_subset_row, format_table, summarize
    from hacman_drake.objects.dataset import common_categories, load_object_set

    cats = {s: {o.category for o in load_object_set(s)} for s in ("train", "unseen-instance")}
    common = common_categories("train")
    assert common == cats["train"] & cats["unseen-instance"] and common
    assert common_categories("cylindrical-train") <= common_categories("train")
    assert common_categories("unseen-category") is None
    records = [{"success": i % 2 == 0, "goal_distance": 0.01, "return": -1.0, "length": 3,
                "category": c, "object": f"{c}_{i}"} for i, c in enumerate(sorted(cats["train"]))]
    summary = summarize(records)
    add_subset_row(summary, records, common, "train (common categories)")
    row = summary["rows"]["train (common categories)"]
    assert row["episodes"] == len(common) and row["successes"] == sum(
        r["success"] for r in records if r["category"] in common)
    assert "train (common categories)" in format_table(summary)


def test_eval_report_splits_6d_goals_by_whether_they_turn_the_object_over():
    from hacman_drake.learning.evaluate import add_turn_over_rows, format_table, summarize

    turns = [0.0, 0.0, 90.0, 90.0, 180.0, 2.0]
    wins = [True, True, True, False, False, True]
    records = [{"success": w, "goal_distance": 0.01, "return": -1.0, "length": 3, "category": "cube",
                "object": "cube", "goal_turn_deg": t} for w, t in zip(wins, turns)]
    summary = summarize(records)
    add_turn_over_rows(summary, records)
    flat, turned = summary["rows"]["goal on the start face (< 45 deg)"], summary["rows"]["goal turned over (>= 45 deg)"]
    assert (flat["episodes"], flat["successes"], turned["episodes"], turned["successes"]) == (3, 3, 3, 1)
    assert "goal turned over" in format_table(summary)
    planar = summarize(records[:2])
    add_turn_over_rows(planar, records[:2])  # no turned-over goals: no rows
    assert "rows" not in planar


def test_eval_all_6d_reports_the_train_split_with_its_common_categories_row(tmp_path):
    """End to end on Drake objects (1-step episodes): the label, the objects and the Table 3 row agree."""
    from hacman_drake.objects.dataset import common_categories, load_split

    assert cli.main(["eval", "--checkpoint", str(REPO_ROOT / "models/checkpoints/single-planar"), "--variant",
                     "all-6d", "--episodes", "3", "--max-steps", "1", "--workers", "1", "--in-process",
                     "--device", "cpu", "--out", str(tmp_path / "ev")]) == 0
    res = json.loads((tmp_path / "ev" / "results.json").read_text())
    episodes = json.loads((tmp_path / "ev" / "episodes.json").read_text())
    assert res["split"] == "train" and {e["object"].split("@")[0] for e in episodes} <= set(load_split()["train"])
    row = res["rows"]["train (common categories)"]
    assert row["episodes"] == sum(e["category"] in common_categories("train") for e in episodes)


def test_resume_keeps_the_recorded_experiment_and_refuses_conflicts(tmp_path, tiny_cfg, capsys):
    assert _train(tmp_path, tiny_cfg) == 0
    out = tmp_path / "run"
    base = ["train", "--out", str(out), "--resume", "--steps", "60", "--in-process", "--no-progress", "--device", "cpu"]
    for flags, what in ((["--variant", "single-planar"], "--variant"), (["--seed", "3"], "--seed"),
                        (["--env-opt", "max_steps=3"], "--env-opt"), (["--config", "cpu-small"], "--config"),
                        (["--set", "algo.lr=0.1"], "--set"), (["--ablation", "greedy"], "--ablation")):
        capsys.readouterr()
        assert cli.main(base + flags) == 2, flags
        assert what in capsys.readouterr().err
    assert json.loads((out / "checkpoints" / "latest.json").read_text())["step"] == 40  # nothing ran
    assert cli.main(base + ["--variant", "toy-planar"]) == 0  # the same value is no conflict
    meta = json.loads((ckpt.resolve(out, prefer="latest") / "meta.json").read_text())
    assert meta["variant"] == "toy-planar" and meta["step"] == 60


def test_resume_drops_progress_rows_past_the_checkpoint_and_waits_to_checkpoint(tmp_path, tiny_cfg):
    cfg = apply_overrides(tiny_cfg, ["train.checkpoint_every=40"])
    out = tmp_path / "run"
    Trainer(cfg, _opts(out, 60)).run()
    assert _steps(out / "progress.csv") == [10, 20, 30, 40, 50, 60]
    # as if killed at step 60 before its checkpoint: the resume point is ckpt-40
    root = out / "checkpoints"
    import shutil

    shutil.rmtree(root / "ckpt-000000060")
    (root / "latest.json").write_text(json.dumps({"format_version": 1, "path": "ckpt-000000040", "step": 40}))

    saved = []

    class Recording(Trainer):
        def save(self):
            saved.append(self.env_steps)
            return super().save()

    tr = Recording(cfg, _opts(out, 100), resume=True)
    assert tr.env_steps == 40
    tr.run()
    assert _steps(out / "progress.csv") == [10, 20, 30, 40, 50, 60, 70, 80, 90, 100]  # 50, 60 once each
    assert saved == [80, 100]  # before: a checkpoint at 42, the first step after the resume


def test_sizes_are_validated_at_the_boundary(tmp_path, tiny_cfg, capsys):
    for argv in (["train", "--steps", "0"], ["train", "--steps", "-5"], ["train", "--workers", "0"],
                 ["eval", "--checkpoint", "x", "--episodes", "0"], ["eval", "--checkpoint", "x", "--workers", "0"]):
        with pytest.raises(SystemExit) as err:
            cli.main(argv + (["--out", str(tmp_path / "r")] if argv[0] == "train" else []))
        assert err.value.code == 2 and "must be >= 1" in capsys.readouterr().err
    save_config(tiny_cfg, tmp_path / "tiny.yaml")
    assert cli.main(["train", "--variant", "toy-planar", "--out", str(tmp_path / "r"), "--config",
                     str(tmp_path / "tiny.yaml"), "--set", "algo.batch_size=0", "--in-process"]) == 2
    assert "algo.batch_size must be >= 1" in capsys.readouterr().err
    with pytest.raises(ValueError, match="total_steps"):  # before: 0 meant the config's 200,000
        Trainer(tiny_cfg, _opts(tmp_path / "t", 0))


def test_out_pointing_at_a_file_is_a_clear_error(tmp_path, capsys):
    f = tmp_path / "a_file"
    f.write_text("x")
    for argv in (["train", "--out", str(f)], ["eval", "--checkpoint", "x", "--out", str(f / "sub")],
                 ["run", "--out", str(f)], ["demo", "--out", str(f)], ["crosscheck", "--out", str(f)],
                 ["experiment", "grid.yaml", "--out", str(f)]):
        with pytest.raises(SystemExit) as err:
            cli.main(argv)
        assert err.value.code == 2 and "is a file" in capsys.readouterr().err


def test_checkpoint_config_must_be_complete(tmp_path, tiny_cfg, capsys):
    assert _train(tmp_path, tiny_cfg) == 0
    folder = ckpt.resolve(tmp_path / "run")
    data = yaml.safe_load((folder / "config.yaml").read_text())
    del data["obs"]["num_object_points"]  # would load as 400 points for a net trained on 16
    (folder / "config.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ckpt.CheckpointError, match=r"missing obs\.num_object_points"):
        ckpt.load_checkpoint(folder)
    assert cli.main(["eval", "--checkpoint", str(folder), "--episodes", "1", "--in-process"]) == 2
    assert "obs.num_object_points" in capsys.readouterr().err


def test_shipped_checkpoints_are_complete_enough():
    for name in ("toy-planar", "single-planar"):
        ckpt.load_checkpoint(REPO_ROOT / "models" / "checkpoints" / name)  # written before overlap_collection


# ---------------------------------------------------------------- faults
class _InterruptAt(InProcessCollector):
    """Sends this process a real SIGINT during its n-th step, as Ctrl-C in a terminal would."""

    def __init__(self, n, *args, **kw):
        super().__init__(*args, **kw)
        self.n, self.calls = n, 0

    def step(self, actions):
        self.calls += 1
        if self.calls == self.n:
            os.kill(os.getpid(), signal.SIGINT)
        return super().step(actions)


def test_sigint_stops_at_a_step_with_a_checkpoint(tmp_path, tiny_cfg):
    factory = lambda v, n, s, o, processes: _InterruptAt(7, v, n, s, o)  # noqa: E731
    tr = Trainer(tiny_cfg, _opts(tmp_path / "run", 1000), collector_factory=factory)
    out = tr.run()
    assert out["interrupted"] and out["env_steps"] == 14  # the 7th step of 2 envs finished, no more
    latest = json.loads((tmp_path / "run" / "checkpoints" / "latest.json").read_text())
    assert latest["step"] == 14
    tr2 = Trainer(tiny_cfg, _opts(tmp_path / "run", 20), resume=True)
    assert tr2.env_steps == 14 and len(tr2.buffer) == len(tr.buffer)


def test_resume_after_an_interrupt_keeps_the_recorded_budget(tmp_path, tiny_cfg):
    factory = lambda v, n, s, o, processes: _InterruptAt(3, v, n, s, o)  # noqa: E731
    out = tmp_path / "run"
    assert Trainer(tiny_cfg, _opts(out, 30), collector_factory=factory).run()["env_steps"] == 6
    # no --steps, no --workers: the run's own 30 steps on 2 envs (the config's total is 200,000)
    assert cli.main(["train", "--out", str(out), "--resume", "--in-process", "--no-progress", "--device", "cpu"]) == 0
    meta = json.loads((ckpt.resolve(out, prefer="latest") / "meta.json").read_text())
    assert meta["step"] == 30 and meta["total_steps"] == 30 and meta["num_workers"] == 2


def test_ctrl_c_in_a_terminal_checkpoints_and_exits_cleanly(tmp_path, tiny_cfg):
    """The whole process group gets SIGINT (env workers too); no traceback, rc 130, resumable."""
    save_config(tiny_cfg, tmp_path / "tiny.yaml")
    out = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT), "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "hacman_drake.cli", "train", "--variant", "toy-planar",
                             "--steps", "100000", "--workers", "2", "--out", str(out), "--config",
                             str(tmp_path / "tiny.yaml"), "--no-progress", "--device", "cpu"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not (out / "progress.csv").exists() or len(_steps(out / "progress.csv")) < 2:
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.2)
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "checkpoint written" in stderr
    summary = json.loads(stdout.strip().splitlines()[-1])
    assert summary["interrupted"] and summary["env_errors"] == 0  # the workers did not die of the SIGINT
    assert json.loads((out / "checkpoints" / "latest.json").read_text())["step"] == summary["env_steps"]


class _KillWorker(ProcessCollector):
    """Kills env worker 0 with SIGKILL before the 3rd step, as the OOM killer would."""

    calls = 0

    def step_async(self, actions):
        self.calls += 1
        if self.calls == 3:
            self.procs[0].kill()
            self.procs[0].join()
        return super().step_async(actions)


def test_a_killed_env_worker_is_restarted_and_training_goes_on(tmp_path, tiny_cfg, capfd):
    factory = lambda v, n, s, o, processes: _KillWorker(v, n, s, o)  # noqa: E731
    out = Trainer(tiny_cfg, RunOptions(variant="toy-planar", out_dir=tmp_path / "run", total_steps=20, num_workers=2,
                                       progress=False, tensorboard=False), collector_factory=factory).run()
    assert out["env_steps"] >= 20 and out["env_errors"] == 1  # before: BrokenPipeError ended the run
    assert "worker 0 died (exit code -9); restarted" in (tmp_path / "run" / "env_errors.log").read_text()
    assert "worker 0 died" in capfd.readouterr().err


class _FileSizeLimit:
    """RLIMIT_FSIZE: writes past `limit` bytes fail with EFBIG, a real I/O error like a full disk."""

    def __init__(self, limit):
        self.limit = limit

    def __enter__(self):
        self.old = resource.getrlimit(resource.RLIMIT_FSIZE)
        self.old_sig = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (self.limit, self.old[1]))

    def __exit__(self, *exc):
        resource.setrlimit(resource.RLIMIT_FSIZE, self.old)
        signal.signal(signal.SIGXFSZ, self.old_sig)


def test_io_error_at_checkpoint_is_clear_and_keeps_the_last_good_one(tmp_path, tiny_cfg):
    tiny_cfg = apply_overrides(tiny_cfg, ["train.eval_every=1000"])  # no best-<step> written first
    out = tmp_path / "run"
    Trainer(tiny_cfg, _opts(out, 40)).run()
    root = out / "checkpoints"
    buffer_bytes = (root / "ckpt-000000040" / "buffer.npz").stat().st_size
    assert buffer_bytes > 5_000  # buffers save only their filled part (40 steps here)
    tr = Trainer(tiny_cfg, _opts(out, 80), resume=True)
    with _FileSizeLimit(buffer_bytes // 2), pytest.raises(ckpt.CheckpointError) as err:
        tr.run()
    msg = str(err.value)
    assert "could not write checkpoint ckpt-000000080" in msg and "ckpt-000000040 stays the latest" in msg
    assert json.loads((root / "latest.json").read_text())["step"] == 40
    assert not [p for p in root.iterdir() if p.name.startswith(".")]  # no .tmp-ckpt-* left
    assert Trainer(tiny_cfg, _opts(out, 80), resume=True).env_steps == 40


def test_stale_temporaries_of_a_killed_writer_are_removed_at_start(tmp_path, tiny_cfg):
    out = tmp_path / "run"
    Trainer(tiny_cfg, _opts(out, 40)).run()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    root = out / "checkpoints"
    (root / f".tmp-ckpt-000000080-{dead.pid}").mkdir()
    (root / f".tmp-ckpt-000000080-{dead.pid}" / "weights.pt").write_bytes(b"half")
    (root / f".latest.json.tmp{dead.pid}").write_text("{")
    (root / f".tmp-ckpt-000000090-{os.getppid()}").mkdir()  # a live writer's: kept
    Trainer(tiny_cfg, _opts(out, 60), resume=True)
    assert sorted(p.name for p in root.iterdir() if p.name.startswith(".")) == [f".tmp-ckpt-000000090-{os.getppid()}"]
