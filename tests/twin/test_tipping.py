"""Tipping against the quasi-static reference (twin/tipping.py), in Drake and in the MuJoCo twin.

The scenario's 6 cm cube, mu_g = 0.5, mu_f = 0.545: a level push never tips it (threshold 6.0 cm,
the top edge); a push whose finger slides up the rear face tips it once the contact is above
4.4 cm. Quasi-static pushes (2 cm in 0.4 s) with a stiff wrist, the contact height swept.
"""

from __future__ import annotations

import pytest

from hacman_drake.envs.drake_backend import DrakeBackend
from hacman_drake.objects.dataset import load_object_set
from hacman_drake.perception.point_cloud import PerceptionConfig
from hacman_drake.scenario import Scenario
from hacman_drake.twin.backend import MujocoBackend
from hacman_drake.twin.tipping import controlled_push, quasi_static_setup, scenario_frictions, tip_thresholds

HALF = 0.03
# Motion (1, 0, 0.15): 6 cm into the face while the finger rises 9 mm and slides up the face.
UPWARD_DRAG = (1.0, 0.0, 0.15)


def test_thresholds_of_the_scenario_cube():
    mu_g, mu_f = scenario_frictions(Scenario())
    assert mu_g == pytest.approx(0.5) and mu_f == pytest.approx(2 * 0.5 * 0.6 / 1.1)
    th = tip_thresholds(2 * HALF, mu_g, mu_f)
    assert th.level_push == pytest.approx(0.06)  # the top edge: a level push slides the cube
    assert th.finger_sliding_down == pytest.approx(0.0763, abs=1e-4)
    assert th.finger_sliding_up == pytest.approx(0.0436, abs=1e-4)
    with pytest.raises(ValueError):
        tip_thresholds(0.06, 0.0, 0.5)


@pytest.fixture(scope="module")
def engines():
    sc, prim = quasi_static_setup()
    cube = load_object_set("single-cube")[0]
    out = {}
    for name, cls in (("drake", DrakeBackend), ("mujoco", MujocoBackend)):
        b = cls(sc, PerceptionConfig(), prim, 0.25)
        b.load_object(cube)
        out[name] = b
    return out


@pytest.mark.parametrize("engine", ["drake", "mujoco"])
def test_level_push_slides_the_cube_at_every_height(engines, engine):
    for h in (0.02, 0.04, 0.055):  # all below the 6 cm threshold
        r = controlled_push(engines[engine], HALF, h, (1.0, 0.0, 0.0))
        assert r.executed
        assert r.peak_tilt_deg < 3.0, (engine, h, r)
        assert r.moved_m[0] > 0.04, (engine, h, r)  # it slid


def _tips(engine_backend, h: float) -> float:
    r = controlled_push(engine_backend, HALF, h, UPWARD_DRAG)
    assert r.executed
    return r.peak_tilt_deg


def test_upward_drag_tips_the_cube_above_the_threshold_in_drake(engines):
    # The contact climbs from h0 to h0 + 0.9 cm: below 4.4 cm throughout at h0 = 2 cm (no tip);
    # above it from the start at h0 = 4.5 cm (tips: the peak is the rocking the push leaves room for).
    assert _tips(engines["drake"], 0.02) < 3.0
    assert _tips(engines["drake"], 0.045) > 6.0


@pytest.mark.xfail(strict=True, reason="MuJoCo's soft friction at the finger does not drag the face up at "
                   "~1 cm/s of slip (mean vertical force on the cube -0.17 N per N of push where Coulomb "
                   "gives +0.545), so the twin slides the cube where the quasi-static reference tips it; "
                   "see hacman_drake/twin/README.md, 'Tipping'")
def test_upward_drag_tips_the_cube_above_the_threshold_in_the_twin(engines):
    assert _tips(engines["mujoco"], 0.02) < 3.0
    assert _tips(engines["mujoco"], 0.045) > 6.0
