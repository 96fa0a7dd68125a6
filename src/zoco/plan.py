"""Contact plans (the paper's Eq. (2)).

A `ContactPlan` holds, for every step t < T and every end-effector i of the robot (the Go2's
``FL, FR, RL, RR``), the contact status c[t, i] and, where c[t, i] = 1, the patch p[t, i].
Internally it is one integer array `patch (T, n_ee)`: the patch index, or -1 for a swing.

Plan files are YAML (or JSON), one list of segments per end-effector, each segment a half-open
step range ``[start, stop)``::

    horizon: 200
    dt: 0.01
    patches: [floor]
    feet:
      FL:
        - {start: 0, stop: 40, patch: floor}
        - {start: 40, stop: 60, contact: false}
        ...

A segment with ``patch`` is a contact (``contact: true`` may be written, or left out); a swing
segment has ``contact: false`` and no patch. Segments of an end-effector must cover
``[0, horizon)`` without gaps or overlaps. ``feet`` names every end-effector of the robot.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from zoco.errors import PlanError
from zoco.files import read_data_file, short

NO_CONTACT = -1
MAX_HORIZON = 100_000
"""The longest plan (and solver horizon) zoco takes: 1000 s at 0.01 s steps."""


def segments(values: np.ndarray) -> list[tuple[int, int, int]]:
    """Maximal runs of equal values of `values (T,)` as ``(value, start, stop)``, stop exclusive."""
    values = np.asarray(values)
    edges = np.flatnonzero(np.diff(values)) + 1
    starts = np.concatenate([[0], edges])
    stops = np.concatenate([edges, [len(values)]])
    return [(int(values[a]), int(a), int(b)) for a, b in zip(starts, stops)]


@dataclass(frozen=True)
class ContactPlan:
    """Contact status and patch per step and end-effector.

    Attributes:
        patch: `(T, n_ee)` int, patch index into `patch_names`, or `NO_CONTACT` (-1) for swing.
        patch_names: names of the patches the indices refer to.
        dt: duration of one step (s).
        end_effectors: the end-effector of each column (the robot's labels, in its order).
    """

    patch: np.ndarray
    patch_names: tuple[str, ...]
    dt: float = 0.01
    end_effectors: tuple[str, ...] = field(kw_only=True)

    def __post_init__(self) -> None:
        patch = np.asarray(self.patch)
        n_ee = len(self.end_effectors)
        if patch.ndim != 2 or patch.shape[1] != n_ee:
            raise PlanError(f"plan array must have shape (T, {n_ee}) for end-effectors {list(self.end_effectors)}, "
                            f"got {patch.shape}")
        if not np.issubdtype(patch.dtype, np.integer):
            raise PlanError("plan array must hold integer patch indices")
        bad = (patch < NO_CONTACT) | (patch >= len(self.patch_names))
        if bad.any():
            t, i = np.argwhere(bad)[0]
            raise PlanError(f"step {t}, foot {self.end_effectors[i]}: patch index {patch[t, i]} is not one of "
                            f"{len(self.patch_names)} patches {list(self.patch_names)}")
        object.__setattr__(self, "patch", patch.astype(np.int64))
        object.__setattr__(self, "end_effectors", tuple(self.end_effectors))

    @property
    def horizon(self) -> int:
        return self.patch.shape[0]

    @property
    def contact(self) -> np.ndarray:
        """`(T, n_ee)` bool: c[t, i] of Eq. (2)."""
        return self.patch >= 0

    def arrival(self) -> int:
        """The step from which every end-effector has reached the patch it ends on: per
        end-effector, the first step on its last contact's patch after its last contact with any
        other patch; the latest over them (those that never touch are left out). 0 for a plan on
        one patch."""
        steps = []
        for patches in self.patch.T:
            touched = np.flatnonzero(patches >= 0)
            if touched.size == 0:
                continue
            final = patches[touched[-1]]
            elsewhere = np.flatnonzero((patches >= 0) & (patches != final))
            after = elsewhere[-1] + 1 if elsewhere.size else 0
            steps.append(after + int(np.argmax(patches[after:] == final)))
        return max(steps, default=0)

    def validate_against(self, patch_names: Sequence[str], horizon: int | None = None) -> None:
        """Check that every patch the plan uses exists in the scene and that T matches."""
        unknown = sorted({self.patch_names[p] for p in np.unique(self.patch) if p >= 0} - set(patch_names))
        if unknown:
            raise PlanError(f"plan uses patch(es) {unknown} that the scene does not have; "
                            f"scene patches are {list(patch_names)}")
        if horizon is not None and self.horizon != horizon:
            raise PlanError(f"plan has {self.horizon} steps but the solver horizon is {horizon}")

    def reindexed(self, patch_names: Sequence[str]) -> ContactPlan:
        """The same plan with indices into `patch_names` (the scene's patch order)."""
        self.validate_against(patch_names)
        lookup = np.array([list(patch_names).index(n) for n in self.patch_names] + [NO_CONTACT])
        return ContactPlan(lookup[self.patch], tuple(patch_names), self.dt, end_effectors=self.end_effectors)

    # ---- files -------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        feet: dict[str, list[dict[str, Any]]] = {}
        for i, foot in enumerate(self.end_effectors):
            feet[foot] = [
                {"start": a, "stop": b, "patch": self.patch_names[value]} if value >= 0
                else {"start": a, "stop": b, "contact": False}
                for value, a, b in segments(self.patch[:, i])
            ]
        return {"horizon": self.horizon, "dt": self.dt, "patches": list(self.patch_names), "feet": feet}

    def save(self, path: str | Path) -> None:
        path = Path(path)
        data = self.to_dict()
        if path.suffix == ".json":
            path.write_text(json.dumps(data, indent=1))
        else:
            path.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None))

    @classmethod
    def from_dict(cls, data: Any, source: str = "plan", end_effectors: Sequence[str] | None = None) -> ContactPlan:
        """The plan of a plan-file mapping; with `end_effectors` (a robot's labels), ``feet`` must
        name exactly those and the columns follow their order, else the file's order."""
        if not isinstance(data, dict):
            raise PlanError(f"{source}: expected a mapping with keys horizon, patches, feet")
        missing = [k for k in ("horizon", "feet") if k not in data]
        if missing:
            raise PlanError(f"{source}: missing key(s) {missing}")
        extra = sorted(set(data) - {"horizon", "dt", "patches", "feet"})
        if extra:
            raise PlanError(f"{source}: unknown key(s) {extra}")
        horizon = data["horizon"]
        if not isinstance(horizon, int) or isinstance(horizon, bool) or not 0 < horizon <= MAX_HORIZON:
            raise PlanError(f"{source}: horizon must be a positive integer of at most {MAX_HORIZON}, "
                            f"got {short(horizon)}")
        dt = data.get("dt", 0.01)
        if not isinstance(dt, (int, float)) or isinstance(dt, bool) or not (math.isfinite(dt) and dt > 0):
            raise PlanError(f"{source}: dt must be a positive finite number, got {short(dt)}")
        feet = data["feet"]
        names = tuple(end_effectors) if end_effectors is not None else tuple(feet) if isinstance(feet, dict) else ()
        if not isinstance(feet, dict) or not feet:
            raise PlanError(f"{source}: 'feet' must map each end-effector{f' of {list(names)}' if names else ''} "
                            "to a list of segments")
        unknown_feet = sorted(set(feet) - set(names))
        missing_feet = [f for f in names if f not in feet]
        if unknown_feet or missing_feet:
            raise PlanError(f"{source}: feet must be exactly {list(names)}; "
                            f"unknown {unknown_feet}, missing {missing_feet}")
        declared = data.get("patches")
        if declared is not None and not (isinstance(declared, list) and all(isinstance(p, str) for p in declared)):
            raise PlanError(f"{source}: patches must be a list of patch names, got {short(declared)}")
        patch_names: list[str] = list(declared) if declared is not None else []
        patch = np.full((horizon, len(names)), NO_CONTACT, dtype=np.int64)
        for i, foot in enumerate(names):
            patch[:, i] = _foot_column(feet[foot], f"{source}: foot {foot}", horizon, patch_names, declared is not None)
        return cls(patch, tuple(patch_names), float(dt), end_effectors=names)

    @classmethod
    def load(cls, path: str | Path, end_effectors: Sequence[str] | None = None) -> ContactPlan:
        data, _ = read_data_file(path, "plan file", PlanError)
        return cls.from_dict(data, source=str(path), end_effectors=end_effectors)


def _foot_column(segment_list: Any, where: str, horizon: int, patch_names: list[str], declared: bool) -> np.ndarray:
    """One end-effector's `(T,)` patch indices from its segments; patches not yet in `patch_names`
    are appended unless the file `declared` its patches."""
    if not isinstance(segment_list, list):
        raise PlanError(f"{where}: expected a list of segments")
    column = np.full(horizon, NO_CONTACT, dtype=np.int64)
    covered = np.zeros(horizon, dtype=bool)
    for k, seg in enumerate(segment_list):
        at = f"{where}, segment {k}"
        if not isinstance(seg, dict):
            raise PlanError(f"{at}: expected a mapping with start, stop and patch or contact")
        extra = sorted(set(seg) - {"start", "stop", "patch", "contact"})
        if extra:
            raise PlanError(f"{at}: unknown key(s) {extra}")
        start, stop = seg.get("start"), seg.get("stop")
        if not (isinstance(start, int) and isinstance(stop, int)):
            raise PlanError(f"{at}: start and stop must be integers")
        if not 0 <= start < stop <= horizon:
            raise PlanError(f"{at}: range [{start}, {stop}) must satisfy 0 <= start < stop <= horizon ({horizon})")
        contact = seg.get("contact", "patch" in seg)
        if not isinstance(contact, bool):
            raise PlanError(f"{at}: contact must be true or false")
        name = seg.get("patch")
        if contact and name is None:
            raise PlanError(f"{at}: a contact segment needs a patch")
        if contact and not isinstance(name, str):
            raise PlanError(f"{at}: patch must be a patch's name, got {short(name)}")
        if not contact and name is not None:
            raise PlanError(f"{at}: patch {short(name)} given on a swing (contact: false) segment")
        if covered[start:stop].any():
            raise PlanError(f"{at}: overlaps an earlier segment at step {start + int(np.argmax(covered[start:stop]))}")
        covered[start:stop] = True
        if contact:
            if name not in patch_names:
                if declared:
                    raise PlanError(f"{at}: patch {name!r} is not in the plan's patches {patch_names}")
                patch_names.append(name)
            column[start:stop] = patch_names.index(name)
    if not covered.all():
        raise PlanError(f"{where}: step {int(np.argmin(covered))} is not covered by any segment")
    return column
