"""Tipping against the quasi-static reference (twin/tipping.py), in Drake and in the MuJoCo twin.

The scenario's 6 cm cube, mu_g = 0.5, mu_f = 0.545: a level push never tips it (threshold 6.0 cm,
the top edge); a push whose finger slides up the rear face tips it once the contact is above
4.4 cm. Quasi-static pushes (2 cm in 0.4 s) with a stiff wrist, the contact height swept.
"""

from __future__ import annotations

import pytest

from hacman_drake.control.primitive import PrimitiveConfig
from hacman_drake.envs.drake_backend import DrakeBackend
from hacman_drake.objects.dataset import load_object_set
from hacman_drake.perception.point_cloud import PerceptionConfig
from hacman_drake.scenario import Scenario
from hacman_drake.twin.backend import MujocoBackend
from hacman_drake.twin.tipping import controlled_push, quasi_static_setup, scenario_frictions, tip_thresholds, top_face_drag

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


def onset_height(backend, heights, motion=UPWARD_DRAG, tipped_deg: float = 5.0) -> float:
    """The lowest starting contact height whose push rocks the cube by >= tipped_deg (inf: none)."""
    for h in heights:
        r = controlled_push(backend, HALF, h, motion)
        assert r.executed
        if r.peak_tilt_deg >= tipped_deg:
            return h
    return float("inf")


HEIGHTS = [0.02 + 0.005 * k for k in range(8)]  # 2.0 .. 5.5 cm
RISE = 3 * 0.02 * UPWARD_DRAG[2]  # the finger climbs 9 mm during the push


@pytest.mark.parametrize("engine, tolerance", [("drake", 0.0), ("mujoco", 0.01)])
def test_upward_drag_tips_the_cube_where_the_contact_passes_the_threshold(engines, engine, tolerance):
    # Tipping starts once the climbing contact passes 4.4 cm, so the lowest starting height that
    # tips lies in [4.4 - 0.9, 4.4] cm. Drake lands in that band; the twin (MuJoCo's soft friction
    # drags the face up at about half of mu_f, see twin/README.md 'Tipping') within 1 cm above it.
    mu_g, mu_f = scenario_frictions(Scenario())
    threshold = tip_thresholds(2 * HALF, mu_g, mu_f).finger_sliding_up
    h0 = onset_height(engines[engine], HEIGHTS)
    assert threshold - RISE - 0.005 <= h0 <= threshold + tolerance, (engine, h0)


def test_a_soft_cube_springs_over_its_edge_where_a_hard_cube_and_the_twin_fall_back():
    """The top-face drag that tilts the cube to ~30 deg as the finger leaves. Drake's default cube
    (hydroelastic modulus 1e7 Pa) sinks its edge ~0.7 mm into the table under the press and, as the
    edge springs back, goes over; at 1e9 Pa (a hard cube, 2 ms step) its edge sinks < 0.2 mm and it
    falls back, as the twin's does."""
    cube = load_object_set("single-cube")[0]
    prim = PrimitiveConfig()
    results = {}
    for name, modulus in (("soft", None), ("hard", 1e9)):
        sc = Scenario(object_hydroelastic_modulus=modulus)
        sc.plant_config.time_step = 0.002
        b = DrakeBackend(sc, PerceptionConfig(), prim, 0.25)
        b.load_object(cube)
        results[name] = top_face_drag(b, HALF, 0.005, -0.75)
    twin = MujocoBackend(Scenario(), PerceptionConfig(), prim, 0.25)
    twin.load_object(cube)
    results["twin"] = top_face_drag(twin, HALF, 0.005, -0.75)
    for r in results.values():
        assert r.executed and r.peak_tilt_deg > 25.0  # every engine tilts it well up
    assert results["soft"].final_tilt_deg > 80.0 and results["soft"].edge_sink_m > 5e-4
    assert results["hard"].final_tilt_deg < 5.0 and results["hard"].edge_sink_m < 2e-4
    assert results["twin"].final_tilt_deg < 5.0
