"""Shipped checkpoints load with hacman_drake alone (weights_only) and still solve their task."""

from pathlib import Path

import numpy as np
import pytest
import torch

from hacman_drake import MODELS_DIR
from hacman_drake.learning.collect import InProcessCollector
from hacman_drake.learning.evaluate import run_episodes, summarize
from hacman_drake.learning.location_policy import HybridPolicy
from hacman_drake.policy.checkpoint_policy import load_greedy_policy

MODELS = MODELS_DIR / "checkpoints"
TOY = MODELS / "toy-planar"


@pytest.mark.skipif(not (TOY / "weights.pt").exists(), reason="toy checkpoint not shipped in this checkout")
def test_shipped_toy_checkpoint_solves_toy():
    sd = torch.load(TOY / "weights.pt", weights_only=True)
    assert set(sd) == {"actor", "critic"}
    pol = load_greedy_policy(TOY, device="cpu")
    col = InProcessCollector("toy-planar", 5, seed=4242)
    hybrid = HybridPolicy(pol.agent, pol.cfg.network, pol.cfg.algo)
    res = summarize(run_episodes(hybrid, col, pol.cfg.obs, 30, np.random.default_rng(0)))
    assert res["success_rate"] >= 0.8
    obs = col.reset()[0]
    action = pol.decide(obs).action
    assert obs["object_mask"][action["point"]] == 1.0 and action["motion"].shape == (3,)


def test_shipped_checkpoints_have_versioned_plain_configs():
    for folder in Path(MODELS).glob("*/"):
        if (folder / "weights.pt").exists():
            text = (folder / "config.yaml").read_text()
            assert "format_version: 1" in text and "!!python" not in text


RUNS_6D = ["single-6d-fixed-init", "single-6d", "single-6d/from-scratch", "single-planar-cpu", "single-6d-cpu", "all-6d",
           "all-6d/from-scratch", "all-6d/from-scratch-cpu"]


@pytest.mark.slow
@pytest.mark.parametrize("name", RUNS_6D)
def test_committed_6d_run_resumes_from_a_copy(tmp_path, name):
    """A run longer than a session continues from the committed checkpoint (weights, optimiser,
    the filled replay buffer) in a copy of its folder: a few more steps, then a newer checkpoint."""
    import json
    import shutil

    from hacman_drake.cli import main

    shipped = MODELS / name
    if not (shipped / "checkpoints" / "latest.json").exists():
        pytest.skip(f"no committed {name} run in this checkout")
    run = tmp_path / "run"
    shutil.copytree(shipped, run, ignore=shutil.ignore_patterns("eval-*", "*.png", "RESULTS.md", "critic_maps"))
    step = json.loads((run / "checkpoints" / "latest.json").read_text())["step"]
    assert main(["train", "--resume", "--out", str(run), "--steps", str(step + 30), "--no-progress"]) == 0
    assert json.loads((run / "checkpoints" / "latest.json").read_text())["step"] >= step + 30
