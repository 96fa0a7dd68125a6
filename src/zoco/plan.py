"""Contact plans (the paper's Eq. (2)) and gaits.

A `ContactPlan` holds, for every step t < T and every end-effector i (``FL, FR, RL, RR``), the
contact status c[t, i] and, where c[t, i] = 1, the patch p[t, i]. Internally it is one integer
array `patch (T, n_ee)`: the patch index, or -1 for a swing foot.

Plan files are YAML (or JSON), one list of segments per foot, each segment a half-open step
range ``[start, stop)``::

    horizon: 200
    dt: 0.01
    patches: [floor]
    feet:
      FL:
        - {start: 0, stop: 40, patch: floor}
        - {start: 40, stop: 60, contact: false}
        ...

A segment with ``patch`` is a contact (``contact: true`` may be written, or left out); a swing
segment has ``contact: false`` and no patch. Segments of a foot must cover ``[0, horizon)``
without gaps or overlaps.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import yaml

from zoco.files import read_data_file
from zoco.robot import FEET

NO_CONTACT = -1


class PlanError(ValueError):
    """An invalid contact plan or plan file; the message says what and where."""


def segments(values: np.ndarray) -> list[tuple[int, int, int]]:
    """Maximal runs of equal values of `values (T,)` as ``(value, start, stop)``, stop exclusive."""
    values = np.asarray(values)
    edges = np.flatnonzero(np.diff(values)) + 1
    starts = np.concatenate([[0], edges])
    stops = np.concatenate([edges, [len(values)]])
    return [(int(values[a]), int(a), int(b)) for a, b in zip(starts, stops)]


@dataclass(frozen=True)
class ContactPlan:
    """Contact status and patch per step and foot.

    Attributes:
        patch: `(T, n_ee)` int, patch index into `patch_names`, or `NO_CONTACT` (-1) for swing.
        patch_names: names of the patches the indices refer to.
        dt: duration of one step (s).
    """

    patch: np.ndarray
    patch_names: tuple[str, ...]
    dt: float = 0.01

    def __post_init__(self) -> None:
        patch = np.asarray(self.patch)
        if patch.ndim != 2 or patch.shape[1] != len(FEET):
            raise PlanError(f"plan array must have shape (T, {len(FEET)}), got {patch.shape}")
        if not np.issubdtype(patch.dtype, np.integer):
            raise PlanError("plan array must hold integer patch indices")
        bad = (patch < NO_CONTACT) | (patch >= len(self.patch_names))
        if bad.any():
            t, i = np.argwhere(bad)[0]
            raise PlanError(f"step {t}, foot {FEET[i]}: patch index {patch[t, i]} is not one of "
                            f"{len(self.patch_names)} patches {list(self.patch_names)}")
        object.__setattr__(self, "patch", patch.astype(np.int64))

    @property
    def horizon(self) -> int:
        return self.patch.shape[0]

    @property
    def contact(self) -> np.ndarray:
        """`(T, n_ee)` bool: c[t, i] of Eq. (2)."""
        return self.patch >= 0

    def arrival(self) -> int:
        """The step from which every foot has reached the patch it ends on: per foot, the first
        step on its last contact's patch after its last contact with any other patch; the latest
        over the feet (feet that never touch are left out). 0 for a plan on one patch."""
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

    def reindexed(self, patch_names: Sequence[str]) -> "ContactPlan":
        """The same plan with indices into `patch_names` (the scene's patch order)."""
        self.validate_against(patch_names)
        lookup = np.array([list(patch_names).index(n) for n in self.patch_names] + [NO_CONTACT])
        return ContactPlan(lookup[self.patch], tuple(patch_names), self.dt)

    # ---- files -------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        feet: dict[str, list[dict[str, Any]]] = {}
        for i, foot in enumerate(FEET):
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
    def from_dict(cls, data: Any, source: str = "plan") -> "ContactPlan":
        if not isinstance(data, dict):
            raise PlanError(f"{source}: expected a mapping with keys horizon, patches, feet")
        missing = [k for k in ("horizon", "feet") if k not in data]
        if missing:
            raise PlanError(f"{source}: missing key(s) {missing}")
        extra = sorted(set(data) - {"horizon", "dt", "patches", "feet"})
        if extra:
            raise PlanError(f"{source}: unknown key(s) {extra}")
        horizon = data["horizon"]
        if not isinstance(horizon, int) or horizon <= 0:
            raise PlanError(f"{source}: horizon must be a positive integer, got {horizon!r}")
        dt = data.get("dt", 0.01)
        if not isinstance(dt, (int, float)) or dt <= 0:
            raise PlanError(f"{source}: dt must be a positive number, got {dt!r}")
        feet = data["feet"]
        if not isinstance(feet, dict):
            raise PlanError(f"{source}: 'feet' must map each of {list(FEET)} to a list of segments")
        unknown_feet = sorted(set(feet) - set(FEET))
        missing_feet = [f for f in FEET if f not in feet]
        if unknown_feet or missing_feet:
            raise PlanError(f"{source}: feet must be exactly {list(FEET)}; "
                            f"unknown {unknown_feet}, missing {missing_feet}")
        declared = data.get("patches")
        patch_names: list[str] = list(declared) if declared is not None else []
        patch = np.full((horizon, len(FEET)), NO_CONTACT, dtype=np.int64)
        for i, foot in enumerate(FEET):
            covered = np.zeros(horizon, dtype=bool)
            segments = feet[foot]
            if not isinstance(segments, list):
                raise PlanError(f"{source}: foot {foot}: expected a list of segments")
            for k, seg in enumerate(segments):
                where = f"{source}: foot {foot}, segment {k}"
                if not isinstance(seg, dict):
                    raise PlanError(f"{where}: expected a mapping with start, stop and patch or contact")
                extra = sorted(set(seg) - {"start", "stop", "patch", "contact"})
                if extra:
                    raise PlanError(f"{where}: unknown key(s) {extra}")
                start, stop = seg.get("start"), seg.get("stop")
                if not (isinstance(start, int) and isinstance(stop, int)):
                    raise PlanError(f"{where}: start and stop must be integers")
                if not 0 <= start < stop <= horizon:
                    raise PlanError(f"{where}: range [{start}, {stop}) must satisfy 0 <= start < stop <= "
                                    f"horizon ({horizon})")
                contact = seg.get("contact", "patch" in seg)
                if not isinstance(contact, bool):
                    raise PlanError(f"{where}: contact must be true or false")
                name = seg.get("patch")
                if contact and name is None:
                    raise PlanError(f"{where}: a contact segment needs a patch")
                if not contact and name is not None:
                    raise PlanError(f"{where}: patch {name!r} given on a swing (contact: false) segment")
                if covered[start:stop].any():
                    overlap = start + int(np.argmax(covered[start:stop]))
                    raise PlanError(f"{where}: overlaps an earlier segment at step {overlap}")
                covered[start:stop] = True
                if contact:
                    if name not in patch_names:
                        if declared is not None:
                            raise PlanError(f"{where}: patch {name!r} is not in the plan's patches {patch_names}")
                        patch_names.append(name)
                    patch[start:stop, i] = patch_names.index(name)
            if not covered.all():
                raise PlanError(f"{source}: foot {foot}: step {int(np.argmin(covered))} is not covered by any segment")
        return cls(patch, tuple(patch_names), float(dt))

    @classmethod
    def load(cls, path: str | Path) -> "ContactPlan":
        data, _ = read_data_file(path, "plan file", PlanError)
        return cls.from_dict(data, source=str(path))


@dataclass(frozen=True)
class Gait:
    """A periodic gait: foot i is in stance while ((t - stance_start) / period - offset_i) mod 1 < duty.

    Attributes:
        period: gait cycle duration (s).
        duty: fraction of the cycle each foot is in stance.
        offsets: phase offset of each foot in `FEET` order, in cycles.
        stance_start: all feet in stance for this long at the start (s).
        stance_end: all feet in stance for this long at the end (s).
    """

    period: float
    duty: float
    offsets: tuple[float, float, float, float]
    stance_start: float = 0.0
    stance_end: float = 0.0

    def __post_init__(self) -> None:
        if self.period <= 0:
            raise PlanError(f"gait period must be positive, got {self.period}")
        if not 0 < self.duty <= 1:
            raise PlanError(f"gait duty factor must be in (0, 1], got {self.duty}")
        if len(self.offsets) != len(FEET):
            raise PlanError(f"gait needs one phase offset per foot {list(FEET)}, got {len(self.offsets)}")
        if self.stance_start < 0 or self.stance_end < 0:
            raise PlanError("stance_start and stance_end must be non-negative")

    def plan(self, horizon: int, dt: float, patch: str = "floor") -> ContactPlan:
        """The contact plan of this gait on one patch, `horizon` steps of `dt`."""
        t = np.arange(horizon)[:, None] * dt
        phase = ((t - self.stance_start) / self.period - np.asarray(self.offsets)[None, :]) % 1.0
        stance = phase < self.duty - 1e-9
        stance |= t < self.stance_start - 1e-9
        stance |= t >= horizon * dt - self.stance_end - 1e-9
        return ContactPlan(np.where(stance, 0, NO_CONTACT), (patch,), dt)


GAITS: dict[str, Gait] = {
    # Diagonal pairs (FL+RR, FR+RL) alternate.
    "trot": Gait(period=0.5, duty=0.6, offsets=(0.0, 0.5, 0.5, 0.0), stance_start=0.2),
    # All four feet together.
    "pronk": Gait(period=0.5, duty=0.6, offsets=(0.0, 0.0, 0.0, 0.0), stance_start=0.2),
    # Front pair, then rear pair.
    "bound": Gait(period=0.5, duty=0.6, offsets=(0.0, 0.0, 0.5, 0.5), stance_start=0.2),
}
"""Gait presets (period, duty factor and initial stance chosen and measured, see README)."""
