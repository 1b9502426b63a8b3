import pytest
import torch

from hacman_drake.learning.configs import apply_overrides, named_config


@pytest.fixture(autouse=True)
def _one_thread():
    torch.set_num_threads(1)


@pytest.fixture
def tiny_cfg():
    """cpu-small shrunk further so trainer plumbing tests take a second or two."""
    return apply_overrides(named_config("cpu-small"), [
        "obs.num_object_points=16", "obs.num_background_points=16", "algo.batch_size=8",
        "network.backbone.max_neighbors=8", "algo.initial_steps=20", "train.log_every=10",
        "train.eval_every=40", "train.eval_episodes=2", "train.checkpoint_every=40", "train.buffer_size=500",
    ])
