import json

import numpy as np
import pytest

from zoco.gaits import GAITS, Gait
from zoco.plan import NO_CONTACT, ContactPlan, PlanError, segments
from zoco.robots.go2_constants import FEET


def test_trot_preset_alternates_diagonal_pairs_after_the_initial_stance():
    plan = GAITS["trot"].plan(200, 0.01, FEET)
    contact = plan.contact
    assert plan.patch_names == ("floor",)
    assert contact[:20].all()  # 0.2 s initial stance
    np.testing.assert_array_equal(contact[:, 0], contact[:, 3])  # FL with RR
    np.testing.assert_array_equal(contact[:, 1], contact[:, 2])  # FR with RL
    # FL: stance for 60% of a 0.5 s cycle starting at 0.2 s, swing for the rest.
    assert contact[20:50, 0].all() and not contact[50:70, 0].any() and contact[70:100, 0].all()
    # FR is half a cycle later: swing at 0.2 s + 0.05 s, since 0.6 - 0.5 = 0.1 cycle of overlap.
    assert contact[20:25, 1].all() and not contact[25:45, 1].any()


def test_pronk_and_bound_phase_relations():
    pronk = GAITS["pronk"].plan(200, 0.01, FEET).contact
    assert (pronk == pronk[:, :1]).all()
    bound = GAITS["bound"].plan(200, 0.01, FEET).contact
    np.testing.assert_array_equal(bound[:, 0], bound[:, 1])
    np.testing.assert_array_equal(bound[:, 2], bound[:, 3])
    assert not np.array_equal(bound[:, 0], bound[:, 2])


def test_segments_are_the_maximal_runs_of_equal_values():
    assert segments(np.array([2, 2, -1, -1, -1, 0, 2])) == [(2, 0, 2), (-1, 2, 5), (0, 5, 6), (2, 6, 7)]
    assert segments(np.array([True])) == [(1, 0, 1)]


def test_arrival_is_the_last_feet_landing_on_the_patch_it_ends_on():
    s = NO_CONTACT
    patch = np.array([
        # FL: a, swing, b, swing, b (lands on its last patch b at step 2)
        # FR: b throughout; RL: never touches; RR: b, a, swing, b (lands on b again at 3)
        [0, 1, s, 1], [s, 1, s, 0], [1, 1, s, s], [s, 1, s, 1], [1, 1, s, 1],
    ])
    assert ContactPlan(patch, ("a", "b"), end_effectors=FEET).arrival() == 3
    patch[:, 3] = 1  # RR on b throughout: FL's landing is the last
    assert ContactPlan(patch, ("a", "b"), end_effectors=FEET).arrival() == 2
    assert GAITS["trot"].plan(200, 0.01, FEET).arrival() == 0  # one patch: every foot is on it from the start


def test_plan_file_round_trip(tmp_path):
    plan = GAITS["bound"].plan(200, 0.01, FEET)
    for name in ("plan.yaml", "plan.json"):
        plan.save(tmp_path / name)
        again = ContactPlan.load(tmp_path / name)
        np.testing.assert_array_equal(again.patch, plan.patch)
        assert again.patch_names == plan.patch_names and again.dt == plan.dt


def _write(tmp_path, data):
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))
    return path


def _valid():
    stance = [{"start": 0, "stop": 10, "patch": "floor"}]
    return {"horizon": 10, "patches": ["floor"], "feet": {f: list(stance) for f in ("FL", "FR", "RL", "RR")}}


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["feet"].pop("RR"), r"missing \['RR'\]"),
    (lambda d: d["feet"].update(XX=[]), r"unknown \['XX'\]"),
    (lambda d: d["feet"].update(FL=[{"start": 0, "stop": 10, "patch": "lava"}]), "foot FL, segment 0: patch 'lava'"),
    (lambda d: d["feet"].update(FR=[{"start": 0, "stop": 12, "patch": "floor"}]),
     r"foot FR, segment 0: range \[0, 12\)"),
    (lambda d: d["feet"].update(RL=[{"start": 0, "stop": 6, "patch": "floor"}]), "foot RL: step 6 is not covered"),
    (lambda d: d["feet"].update(RR=[{"start": 0, "stop": 10, "contact": False, "patch": "floor"}]),
     "foot RR, segment 0: patch 'floor' given on a swing"),
    (lambda d: d["feet"].update(FL=[{"start": 0, "stop": 6, "patch": "floor"}, {"start": 4, "stop": 10,
                                                                            "contact": False}]),
     "foot FL, segment 1: overlaps an earlier segment at step 4"),
    (lambda d: d.update(horizon=-3), "horizon must be a positive integer"),
    (lambda d: d["feet"].update(FL=[{"start": 0, "stop": 10, "patch": ["floor"]}]),
     r"foot FL, segment 0: patch must be a patch's name, got \['floor'\]"),
])
def test_invalid_plans_are_rejected_with_the_place_named(tmp_path, mutate, message):
    data = _valid()
    ContactPlan.load(_write(tmp_path, data), FEET)
    mutate(data)
    with pytest.raises(PlanError, match=message):
        ContactPlan.load(_write(tmp_path, data), FEET)


def test_malformed_file_and_scene_mismatch(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("feet: [unclosed")
    with pytest.raises(PlanError, match="not valid YAML"):
        ContactPlan.load(bad)
    with pytest.raises(PlanError, match="cannot read plan file"):
        ContactPlan.load(tmp_path / "missing.yaml")
    plan = ContactPlan(np.array([[0, 1, NO_CONTACT, 0]]), ("floor", "wall"), end_effectors=FEET)
    with pytest.raises(PlanError, match=r"patch\(es\) \['wall'\] that the scene does not have"):
        plan.validate_against(("floor",))
    with pytest.raises(PlanError, match="plan has 1 steps but the solver horizon is 200"):
        plan.validate_against(("floor", "wall"), 200)
    np.testing.assert_array_equal(plan.reindexed(("wall", "floor")).patch, [[1, 0, NO_CONTACT, 1]])


def test_gait_parameters_are_checked():
    with pytest.raises(PlanError, match="duty factor"):
        Gait(period=0.5, duty=1.5, offsets=(0, 0, 0, 0))
    with pytest.raises(PlanError, match="gait needs one phase offset per end-effector, got none"):
        Gait(period=0.5, duty=0.5, offsets=())
    with pytest.raises(PlanError, match=r"gait needs one phase offset per foot \['FL', 'FR', 'RL', 'RR'\], got 2"):
        Gait(period=0.5, duty=0.5, offsets=(0, 0.5)).plan(10, 0.01, FEET)


def test_plans_have_as_many_columns_as_the_robot_has_end_effectors(tmp_path):
    """Nothing in a plan assumes four feet: a two-footed gait, its file, and the robot's names and order."""
    walk = Gait(period=0.4, duty=0.6, offsets=(0.0, 0.5)).plan(40, 0.01, ("left", "right"))
    assert walk.patch.shape == (40, 2) and walk.end_effectors == ("left", "right")
    np.testing.assert_array_equal(walk.contact[:, 0], np.roll(walk.contact[:, 1], 20))  # half a cycle apart
    walk.save(tmp_path / "walk.yaml")
    assert list(ContactPlan.load(tmp_path / "walk.yaml").end_effectors) == ["left", "right"]
    swapped = ContactPlan.load(tmp_path / "walk.yaml", end_effectors=("right", "left"))  # the robot's order
    np.testing.assert_array_equal(swapped.patch, walk.patch[:, ::-1])
    with pytest.raises(PlanError,
                       match=r"feet must be exactly \['FL', 'FR', 'RL', 'RR'\]; unknown \['left', 'right'\]"):
        ContactPlan.load(tmp_path / "walk.yaml", end_effectors=FEET)
    with pytest.raises(PlanError, match=r"plan array must have shape \(T, 2\) for end-effectors \['left', 'right'\]"):
        ContactPlan(np.zeros((3, 4), int), ("floor",), end_effectors=("left", "right"))
