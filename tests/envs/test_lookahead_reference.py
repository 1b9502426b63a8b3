"""scripts/lookahead_reference.py's search is only as good as its replays: a push run again from the
same reset state must end where it ended, also after the states it led to were observed."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[2] / "scripts"))

from hacman_drake.envs import make_env  # noqa: E402


def test_a_push_replayed_from_the_same_state_ends_in_the_same_place():
    from lookahead_reference import body_points, flow_distance, random_action, try_action

    wrapped = make_env("single-6d", seed=5150)
    env = wrapped.unwrapped
    obs, _ = wrapped.reset(seed=5150)
    X_WO = env.object_pose()
    p_O = body_points(obs, X_WO)
    rng = np.random.default_rng(0)
    pushes = [random_action(obs, rng, 3) for _ in range(3)]
    with env.what_if() as state_obs:
        first = [try_action(env, a, state_obs, X_WO, 7, p_O, 100 + i)[0] for i, a in enumerate(pushes)]
        again, seen = [], []
        for i, a in enumerate(pushes):  # each outcome's observation rendered before the next replay
            again.append(try_action(env, a, state_obs, X_WO, 7, p_O, 200 + i)[0])
            seen.append(env.observe()["flow"])
    np.testing.assert_allclose(again, first, atol=1e-9)
    assert len({round(d, 6) for d in first}) == 3  # the pushes do move the cube differently
    assert not np.allclose(seen[0], obs["flow"])  # what was rendered inside is another state's
    # the real step from there, after what_if, is the same push: its command is built from the
    # state's own observation again, not from the last one rendered inside
    env.backend.reset(X_WO, 7)
    wrapped.step(pushes[2])
    assert abs(flow_distance(p_O, env.object_pose(), env.goal_pose) - first[2]) < 1e-9
    wrapped.close()
