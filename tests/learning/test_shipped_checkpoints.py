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
