"""Collectors, atomic checkpoints, exact learner resume, CLI train/eval on the toy env."""

import json

import numpy as np
import pytest
import torch

from hacman_drake import cli
from hacman_drake.learning import checkpoint as ckpt
from hacman_drake.learning.collect import InProcessCollector, ProcessCollector
from hacman_drake.learning.train import RunOptions, Trainer, batch_to_tensors


def _first_object_action(obs):
    return {"point": int(np.flatnonzero(obs["object_mask"] > 0.5)[0]), "motion": np.zeros(3, np.float32)}


def test_process_and_inprocess_collectors_agree_and_survive_env_errors():
    inproc = InProcessCollector("toy-planar", 2, seed=5)
    procs = ProcessCollector("toy-planar", 2, seed=5)
    try:
        a, b = inproc.reset(), procs.reset()
        np.testing.assert_array_equal(a[1]["points"], b[1]["points"])
        acts = [_first_object_action(o) for o in a]
        ra, rb = inproc.step(acts), procs.step(acts)
        assert ra[0].reward == rb[0].reward
        bad = [{"point": len(a[0]["valid"]) - 1, "motion": np.zeros(3, np.float32)}, None]  # a background point
        res = procs.step(bad)
        assert res[1] is None and res[0].error and "InvalidActionError" in res[0].error
        assert res[0].reset_obs is not None  # episode restarted, the run goes on
    finally:
        inproc.close()
        procs.close()


def test_checkpoint_errors_are_clear(tmp_path):
    with pytest.raises(ckpt.CheckpointError, match="does not exist"):
        ckpt.load_checkpoint(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ckpt.CheckpointError, match="no checkpoint found"):
        ckpt.load_checkpoint(tmp_path / "empty")


def test_resume_restores_learner_exactly(tmp_path, tiny_cfg):
    opts = RunOptions(variant="toy-planar", out_dir=tmp_path / "run", total_steps=60, num_workers=2,
                      processes=False, progress=False, tensorboard=False)
    tr = Trainer(tiny_cfg, opts)
    tr.run()
    assert (tmp_path / "run" / "progress.csv").exists()
    latest = ckpt.resolve(tmp_path / "run", prefer="latest")
    weights = torch.load(latest / "weights.pt", weights_only=True)  # plain state_dicts
    assert set(weights) == {"actor", "critic"}
    tr2 = Trainer(tiny_cfg, opts, resume=True)
    assert tr2.env_steps == tr.env_steps and tr2.episodes == tr.episodes
    assert tr2.agent.critic_updates == tr.agent.critic_updates > 0
    assert tr2.rng.bit_generator.state == tr.rng.bit_generator.state
    assert len(tr2.buffer) == len(tr.buffer)
    # the same next update from both gives identical weights
    s1 = tr.buffer.sample(8, tr.rng)
    s2 = tr2.buffer.sample(8, tr2.rng)
    np.testing.assert_array_equal(s1["obs"]["points"], s2["obs"]["points"])
    for t in (tr, tr2):
        for _ in range(4):
            t.agent.update(batch_to_tensors(s1, tiny_cfg, torch.device("cpu")))
    for p, q in zip(tr.agent.actor.parameters(), tr2.agent.actor.parameters()):
        torch.testing.assert_close(p, q, rtol=0, atol=0)


def test_cli_train_then_eval(tmp_path, tiny_cfg, capsys):
    from hacman_drake.learning.configs import save_config

    save_config(tiny_cfg, tmp_path / "tiny.yaml")
    out = tmp_path / "run"
    rc = cli.main(["train", "--variant", "toy-planar", "--steps", "50", "--workers", "2", "--out", str(out),
                   "--config", str(tmp_path / "tiny.yaml"), "--in-process", "--no-progress", "--device", "cpu"])
    assert rc == 0
    assert cli.main(["train", "--variant", "toy-planar", "--out", str(out), "--config", "cpu-small"]) == 2
    rc = cli.main(["train", "--variant", "toy-planar", "--steps", "70", "--workers", "2", "--out", str(out),
                   "--resume", "--in-process", "--no-progress", "--device", "cpu"])
    assert rc == 0
    assert json.loads((out / "checkpoints" / "latest.json").read_text())["step"] == 70
    rc = cli.main(["eval", "--checkpoint", str(out), "--episodes", "4", "--workers", "2", "--in-process",
                   "--out", str(tmp_path / "ev"), "--device", "cpu"])
    assert rc == 0
    res = json.loads((tmp_path / "ev" / "results.json").read_text())
    assert res["episodes"] == 4 and 0 <= res["ci95"][0] <= res["success_rate"] <= res["ci95"][1] <= 1
    assert (tmp_path / "ev" / "final_distance_hist.png").stat().st_size > 1000
    assert "box" in res["per_category"]
    assert cli.main(["eval", "--checkpoint", str(tmp_path / "missing")]) == 2


def test_overlapped_collection_with_worker_processes(tmp_path, tiny_cfg):
    from hacman_drake.learning.configs import apply_overrides

    cfg = apply_overrides(tiny_cfg, ["train.overlap_collection=true"])
    opts = RunOptions(variant="toy-planar", out_dir=tmp_path / "run", total_steps=40, num_workers=2,
                      processes=True, progress=False, tensorboard=False)
    tr = Trainer(cfg, opts)
    out = tr.run()
    assert out["env_steps"] == 40 and tr.agent.critic_updates > 0 and len(tr.buffer) == 40
