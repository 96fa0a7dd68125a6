import numpy as np

from zoco.metrics import contact_error_breakdown
from zoco.plan import NO_CONTACT, ContactPlan


def test_contact_errors_are_split_by_kind_and_end_effector():
    # Two feet on patches 0 ("floor") and 1 ("wall"), four steps.
    plan = ContactPlan(np.array([[0, NO_CONTACT], [0, 1], [1, NO_CONTACT], [NO_CONTACT, 1]]),
                       ("floor", "wall"), 0.01, end_effectors=("left", "right"))
    touching = np.zeros((4, 2, 2), bool)
    touching[0, 0, 0] = True                        # left on floor, as planned; right in the air, as planned
    touching[1, 0, 1] = True                        # left planned on floor, touches wall: wrong patch
    touching[1, 1, 1] = touching[1, 1, 0] = True    # right on wall (and floor): as planned
    touching[2, 1, 0] = True                        # left planned on wall touches nothing: missed; right: unplanned
    touching[3, 0, 0] = True                        # left planned in the air, on floor: unplanned; right: missed
    breakdown = contact_error_breakdown(touching, plan)
    assert breakdown == {"contact_error_kinds": {"missed": 2, "wrong_patch": 1, "unplanned": 2},
                         "contact_errors_per_end_effector": {"left": 3, "right": 2}}
