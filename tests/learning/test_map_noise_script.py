"""scripts/map_noise.py measures what it says on a shipped checkpoint (a tiny run of it)."""

import sys
from pathlib import Path

REPO = Path(__file__).parents[2]
sys.path.insert(0, str(REPO / "scripts"))


def test_map_noise_reports_the_one_map_picks_against_the_mean_map():
    from map_noise import map_noise

    r = map_noise(str(REPO / "models/checkpoints/single-6d-fixed-init/checkpoints/ckpt-000015928"),
                  observations=2, subsamples=4, seed=3)
    assert r["observations"] == 2 and r["subsamples"] == 4
    assert 0.0 <= r["one_map_pick_is_mean_argmax"] <= 1.0
    assert 0.0 <= r["points_ranked_above_one_map_pick"] < 1.0
    assert r["mean_q_given_up"] >= 0.0  # the mean map's argmax is at least as good by its own measure
    assert r["q_spread_across_subsamples_over_across_points"] > 0.0  # the subsample does move the map
