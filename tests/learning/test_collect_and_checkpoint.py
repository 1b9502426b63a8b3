"""Collectors, atomic checkpoints, exact learner resume, CLI train/eval on the toy env."""

import csv
import json

import numpy as np
import pytest
import torch

from hacman_drake import cli
from hacman_drake.learning import checkpoint as ckpt
from hacman_drake.learning.collect import InProcessCollector, ProcessCollector
from hacman_drake.learning.configs import apply_overrides, named_config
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
    assert res["decision_rule"] == {"dense_map": False, "map_subsamples": 1, "map_points": None}
    assert cli.main(["eval", "--checkpoint", str(tmp_path / "missing")]) == 2
    # the same weights at a denser observation (the networks' shapes do not depend on it), and a
    # key that would change them refused
    rc = cli.main(["eval", "--checkpoint", str(out), "--episodes", "2", "--workers", "1", "--in-process",
                   "--out", str(tmp_path / "ev-dense"), "--device", "cpu", "--set", "obs.num_object_points=48"])
    assert rc == 0
    dense = json.loads((tmp_path / "ev-dense" / "results.json").read_text())
    assert dense["observation_overrides"] == ["obs.num_object_points=48"]
    assert cli.main(["eval", "--checkpoint", str(out), "--episodes", "2", "--in-process", "--out",
                     str(tmp_path / "ev-bad"), "--set", "algo.lr=0.1"]) == 2
    assert "only the observation" in capsys.readouterr().err


def _overlap_run(path, cfg, processes):
    opts = RunOptions(variant="toy-planar", out_dir=path, total_steps=60, num_workers=2,
                      processes=processes, progress=False, tensorboard=False)
    tr = Trainer(cfg, opts)
    out = tr.run()
    assert out["env_steps"] == 60 and tr.agent.critic_updates > 0 and len(tr.buffer) == 60
    with open(path / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return tr, rows


LEARNING_COLUMNS = ("step", "episodes", "updates", "train_success", "train_return", "q_mean", "critic_loss",
                    "actor_loss", "eval_success")


def test_overlapped_collection_is_the_default_and_reproducible_across_collectors(tmp_path, tiny_cfg):
    """Worker processes stepping beside the updates learn exactly what in-process envs learn: the
    overlap changes when work happens, never what is sampled or stored."""
    assert named_config("cpu").train.overlap_collection and tiny_cfg.train.overlap_collection
    procs, rows_p = _overlap_run(tmp_path / "procs", tiny_cfg, processes=True)
    inproc, rows_i = _overlap_run(tmp_path / "inproc", tiny_cfg, processes=False)
    for a, b in zip(procs.agent.critic.parameters(), inproc.agent.critic.parameters()):
        assert torch.equal(a, b)
    assert [[r[k] for k in LEARNING_COLUMNS] for r in rows_p] == [[r[k] for k in LEARNING_COLUMNS] for r in rows_i]
    # the throughput columns are filled: rates, and each side's wait as a fraction of wall time
    for r in rows_p:
        if r["updates"] and int(r["updates"]) > 0:
            assert float(r["updates_per_s"]) > 0
            assert 0.0 <= float(r["learner_wait_frac"]) <= 1.0 and 0.0 <= float(r["env_wait_frac"]) <= 1.0
    # and sequential collection (updates see the step's own transitions) is a different run
    seq, rows_s = _overlap_run(tmp_path / "seq", apply_overrides(tiny_cfg, ["train.overlap_collection=false"]),
                               processes=False)
    assert any(not torch.equal(a, b) for a, b in zip(seq.agent.critic.parameters(), inproc.agent.critic.parameters()))


def test_checkpoint_configs_written_before_overlap_existed_stay_sequential():
    from hacman_drake.learning.configs import config_from_dict, config_to_dict

    data = config_to_dict(named_config("cpu-small"))
    del data["train"]["overlap_collection"]
    assert config_from_dict(data, complete=True).train.overlap_collection is False  # how it was trained
    assert config_from_dict(data).train.overlap_collection is True  # a user's partial YAML: today's default


def test_a_shipped_folder_evaluates_its_weights_and_resumes_its_run(tmp_path):
    """models/checkpoints/<variant>/ holds weights.pt (what eval loads) beside checkpoints/ (what
    train --resume continues); each command finds its own."""
    ship = tmp_path / "ship"
    (ship / "checkpoints" / "ckpt-000000100").mkdir(parents=True)
    (ship / "checkpoints" / "ckpt-000000100" / "weights.pt").write_bytes(b"")
    (ship / "checkpoints" / "latest.json").write_text(json.dumps({"path": "ckpt-000000100", "step": 100}))
    (ship / "weights.pt").write_bytes(b"")
    assert ckpt.resolve(ship) == ship
    assert ckpt.resolve(ship, prefer="latest") == ship / "checkpoints" / "ckpt-000000100"


CLI_COMMON = ["--workers", "2", "--in-process", "--no-progress", "--device", "cpu"]


def _train_tiny(tmp_path, cfg, name: str, steps: int):
    """`hacman-drake train` of the toy env under `cfg` into tmp_path/name (the run folder)."""
    from hacman_drake.learning.configs import save_config

    save_config(cfg, tmp_path / "tiny.yaml")
    out = tmp_path / name
    assert cli.main(["train", "--variant", "toy-planar", "--steps", str(steps), "--out", str(out),
                     "--config", str(tmp_path / "tiny.yaml"), *CLI_COMMON]) == 0
    return out


def _critic_updates(run, step: int) -> int:
    """Critic updates a run had made by its checkpoint at `step` (the agent's first counter)."""
    return int(ckpt.load_trainer_state(run / "checkpoints" / f"ckpt-{step:09d}")["agent"]["counters"][0])


def test_a_run_keeping_all_points_resumes_without_its_buffer(tmp_path, tiny_cfg):
    """obs point counts 0 (the env's own): the buffer is sized at the first step, so a resume with
    no buffer.npz has none yet and still refills before updating."""
    cfg = apply_overrides(tiny_cfg, ["obs.num_object_points=0", "obs.num_background_points=0", "train.save_buffer=false"])
    run = _train_tiny(tmp_path, cfg, "run", 40)
    assert cli.main(["train", "--resume", "--steps", "60", "--out", str(run), *CLI_COMMON]) == 0
    assert _critic_updates(run, 60) == _critic_updates(run, 40)  # 20 transitions: below the refill target


def test_a_new_run_starts_from_another_runs_networks_optimiser_and_buffer(tmp_path, tiny_cfg, capsys):
    """`train --init-from A --init-buffer`: run B begins with A's weights, optimiser moments and
    transitions, counts its own steps from 0 and records where it came from; bad pairings fail clearly."""
    a = _train_tiny(tmp_path, tiny_cfg, "a", 50)
    state_a = torch.load(a / "checkpoints" / "ckpt-000000050" / "trainer_state.pt", weights_only=True)

    opts = RunOptions(variant="toy-planar", out_dir=tmp_path / "b0", total_steps=10, num_workers=2,
                      processes=False, progress=False, tensorboard=False, init_from=a, init_buffer=True)
    tr = Trainer(tiny_cfg, opts)
    for name, t in tr.agent.state_dict()["critic"].items():
        torch.testing.assert_close(t, state_a["agent"]["critic"][name], rtol=0, atol=0)
    exp_avg = next(iter(tr.agent.critic_opt.state_dict()["state"].values()))["exp_avg"]
    torch.testing.assert_close(exp_avg, next(iter(state_a["agent"]["critic_opt"]["state"].values()))["exp_avg"])
    assert len(tr.buffer) == 50 and tr.env_steps == 0

    b = tmp_path / "b"
    assert cli.main(["train", "--variant", "toy-planar", "--steps", "20", "--out", str(b), "--init-from", str(a),
                     "--init-buffer", "--set", "algo.initial_steps=0", *CLI_COMMON]) == 0
    meta = json.loads((b / "checkpoints" / "ckpt-000000020" / "meta.json").read_text())
    assert meta["init_from"]["step"] == 50 and meta["init_from"]["buffer_transitions"] == 50
    assert meta["init_from"]["optimiser"] is True
    # resuming B keeps the record
    assert cli.main(["train", "--resume", "--steps", "30", "--out", str(b), *CLI_COMMON]) == 0
    meta = json.loads((b / "checkpoints" / "ckpt-000000030" / "meta.json").read_text())
    assert meta["init_from"]["step"] == 50
    capsys.readouterr()
    # networks of another size, a buffer without --init-from, --init-from on a resume: one-line errors
    assert cli.main(["train", "--variant", "toy-planar", "--steps", "20", "--out", str(tmp_path / "c"),
                     "--init-from", str(a), "--set", "network.backbone.sa1_mlp=[8,32]", *CLI_COMMON]) == 2
    assert "network.backbone.sa1_mlp" in capsys.readouterr().err
    assert cli.main(["train", "--variant", "toy-planar", "--out", str(tmp_path / "d"), "--init-buffer", *CLI_COMMON]) == 2
    assert cli.main(["train", "--resume", "--out", str(b), "--init-from", str(a), *CLI_COMMON]) == 2


def test_a_new_run_starts_from_an_evaluation_checkpoint_with_fresh_optimisers(tmp_path, tiny_cfg):
    """An --init-from folder with weights.pt but no trainer_state.pt (an evaluation checkpoint)
    gives its networks, fresh optimisers and an empty buffer, and says so in the record."""
    a = _train_tiny(tmp_path, tiny_cfg, "a", 40)
    folder = a / "checkpoints" / "ckpt-000000040"
    (folder / "trainer_state.pt").unlink()
    weights = torch.load(folder / "weights.pt", weights_only=True)
    opts = RunOptions(variant="toy-planar", out_dir=tmp_path / "b", total_steps=10, num_workers=2,
                      processes=False, progress=False, tensorboard=False, init_from=folder)
    tr = Trainer(tiny_cfg, opts)
    for name, t in tr.agent.state_dict()["actor"].items():
        torch.testing.assert_close(t, weights["actor"][name], rtol=0, atol=0)
    assert tr.agent.critic_opt.state_dict()["state"] == {}
    assert tr.init_record["optimiser"] is False and len(tr.buffer) == 0


def test_a_run_fine_tunes_another_runs_networks_at_a_denser_observation(tmp_path, tiny_cfg, capsys):
    """`train --init-from A --set obs.num_object_points=...`: the parameters are shaped by the widths,
    not by the point count or the sampling plan, so A's weights start B at a denser observation; A's
    buffer (observations and FPS plans of A's size) cannot follow, and that fails in one line."""
    a = _train_tiny(tmp_path, tiny_cfg, "a", 40)
    state_a = torch.load(a / "checkpoints" / "ckpt-000000040" / "trainer_state.pt", weights_only=True)
    n_obj = tiny_cfg.obs.num_object_points
    denser = ["--set", f"obs.num_object_points={2 * n_obj}", "--set", "network.backbone.sa1_ratio=0.5",
              "--set", "network.precision=bf16"]
    opts = RunOptions(variant="toy-planar", out_dir=tmp_path / "b0", total_steps=10, num_workers=2,
                      processes=False, progress=False, tensorboard=False, init_from=a)
    tr = Trainer(apply_overrides(tiny_cfg, denser[1::2]), opts)
    for name, t in tr.agent.state_dict()["actor"].items():
        torch.testing.assert_close(t, state_a["agent"]["actor"][name], rtol=0, atol=0)
    assert len(tr.buffer) == 0
    # it learns at the new size: steps with updates run, checkpoint and resume
    b = tmp_path / "b"
    assert cli.main(["train", "--variant", "toy-planar", "--steps", "30", "--out", str(b), "--init-from", str(a),
                     "--set", "algo.initial_steps=0", *denser, *CLI_COMMON]) == 0
    meta = json.loads((b / "checkpoints" / "ckpt-000000030" / "meta.json").read_text())
    assert meta["init_from"]["changed"]["obs.num_object_points"] == [n_obj, 2 * n_obj]
    assert set(meta["init_from"]["changed"]) == {"obs.num_object_points", "network.backbone.sa1_ratio",
                                                 "network.precision"}
    assert cli.main(["train", "--resume", "--steps", "40", "--out", str(b), *CLI_COMMON]) == 0
    capsys.readouterr()
    assert cli.main(["train", "--variant", "toy-planar", "--steps", "10", "--out", str(tmp_path / "c"),
                     "--init-from", str(a), "--init-buffer", *denser, *CLI_COMMON]) == 2
    assert "buffer of learner subsamples cannot be reused" in capsys.readouterr().err


def test_resume_may_change_how_a_run_uses_the_machine_but_not_what_it_learns(tmp_path, tiny_cfg, capsys):
    from hacman_drake.learning.configs import load_config

    out = _train_tiny(tmp_path, tiny_cfg, "run", 40)
    assert cli.main(["train", "--resume", "--steps", "60", "--out", str(out), "--set", "train.torch_threads=2",
                     *CLI_COMMON]) == 0
    assert json.loads((out / "checkpoints" / "latest.json").read_text())["step"] == 60
    assert load_config(out / "config.yaml", complete=True).train.torch_threads == 2  # kept for later resumes
    # a run goes on in another precision, e.g. in fp32 on a machine without native bf16
    assert cli.main(["train", "--resume", "--steps", "70", "--out", str(out), "--set", "network.precision=auto",
                     *CLI_COMMON]) == 0
    assert load_config(out / "config.yaml", complete=True).network.precision == "auto"
    capsys.readouterr()
    assert cli.main(["train", "--resume", "--steps", "80", "--out", str(out), "--set", "algo.lr=0.01", *CLI_COMMON]) == 2
    assert "train.torch_threads" in capsys.readouterr().err


def test_ship_writes_a_run_to_commit_that_evaluates_and_resumes_without_its_buffer(tmp_path, tiny_cfg, capsys):
    import shutil

    run = _train_tiny(tmp_path, tiny_cfg, "run", 40)
    assert (run / "checkpoints" / "ckpt-000000040" / "buffer.npz").exists()
    shipped = tmp_path / "models" / "toy"
    assert cli.main(["ship", "--run", str(run), "--out", str(shipped)]) == 0
    assert not list(shipped.rglob("buffer.npz"))
    assert json.loads((shipped / "meta.json").read_text())["buffer_saved"] is False
    assert json.loads((shipped / "checkpoints" / "ckpt-000000040" / "meta.json").read_text())["buffer_saved"] is False
    assert ckpt.resolve(shipped) == shipped and ckpt.resolve(shipped, prefer="latest").name == "ckpt-000000040"
    agent, cfg, meta = ckpt.load_policy(shipped)
    assert meta["step"] == 40 and cfg == tiny_cfg
    # a copy resumes, with an empty buffer that refills
    x = tmp_path / "x"
    shutil.copytree(shipped, x)
    assert cli.main(["train", "--resume", "--steps", "60", "--out", str(x), *CLI_COMMON]) == 0
    assert json.loads((x / "checkpoints" / "latest.json").read_text())["step"] == 60
    assert len(list(csv.DictReader(open(x / "progress.csv")))) > len(list(csv.DictReader(open(shipped / "progress.csv"))))
    # ... and no updates until it holds train.refill_transitions (capped at the 500-transition buffer):
    # the loaded policy collects first, so the critic does not over-fit a few transitions
    assert _critic_updates(x, 60) == _critic_updates(shipped, 40)
    y = tmp_path / "y"
    shutil.copytree(shipped, y)
    assert cli.main(["train", "--resume", "--steps", "60", "--out", str(y), "--set", "train.refill_transitions=10",
                     *CLI_COMMON]) == 0
    assert _critic_updates(y, 60) > _critic_updates(shipped, 40)
    capsys.readouterr()
    assert cli.main(["ship", "--run", str(run), "--out", str(shipped)]) == 2
    assert "already holds" in capsys.readouterr().err
    assert cli.main(["ship", "--run", str(run), "--out", str(tmp_path / "y"), "--step", "7"]) == 2
