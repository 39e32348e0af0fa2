"""Verification functions: did the behavior's effect happen, judged from the robot's sensors only.

Each function is a small module of this package that declares the thresholds it uses (units,
ranges, defaults) and judges a "before" and an "after" snapshot, as the thesis' success
detectors did (reference/learning.md, "Verification functions"). The learner labels a try with
the verdict, so a verdict must never rest on the simulator's ground truth: a snapshot holds what
the head camera, the gripper and the arm's tool frame said, nothing else.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from rosco.errors import UserError


@dataclass(frozen=True)
class Threshold:
    """One declared threshold of a verification function."""

    name: str
    unit: str
    default: float
    minimum: float
    maximum: float
    doc: str


@dataclass(frozen=True)
class Snapshot:
    """What the robot's sensors said at one moment, before or after the behavior ran."""

    rgb: np.ndarray | None = None            # head camera image, H x W x 3, uint8
    gripper_gap_m: float | None = None       # the acting gripper's finger gap
    tool_xyz: np.ndarray | None = None       # the acting gripper's tool frame, base frame (m)
    in_contact: bool | None = None           # the fingertips pressed on something


@dataclass(frozen=True)
class Verdict:
    """The judgement, with the reading it rests on, said as a person would read it."""

    success: bool
    reading: float
    text: str


@dataclass(frozen=True)
class Verifier:
    """A verification function as the learner and the `learning` block know it."""

    name: str
    doc: str
    needs: tuple[str, ...]                   # the Snapshot fields it reads
    thresholds: tuple[Threshold, ...]
    judge: Callable[[Snapshot, Snapshot, dict[str, float]], Verdict]

    def __call__(self, before: Snapshot, after: Snapshot, params: Mapping[str, Any] | None = None) -> Verdict:
        values = self.parameters(params or {})
        for field in self.needs:
            for when, snapshot in (("before", before), ("after", after)):
                if getattr(snapshot, field) is None:
                    raise ValueError(f"verification '{self.name}' needs the {field} of the {when} snapshot")
        return self.judge(before, after, values)

    def parameters(self, given: Mapping[str, Any]) -> dict[str, float]:
        """The thresholds with `given` put in; a user's mistake is a UserError naming the field."""
        known = {t.name: t for t in self.thresholds}
        for name in given:
            if name not in known:
                close = difflib.get_close_matches(name, list(known), n=1)
                hint = f"; did you mean '{close[0]}'?" if close else f"; it has: {', '.join(known) or 'none'}"
                raise UserError(f"verification '{self.name}' has no threshold '{name}'{hint}")
        values = {}
        for threshold in self.thresholds:
            value = given.get(threshold.name, threshold.default)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or not threshold.minimum <= value <= threshold.maximum:
                raise UserError(f"verification '{self.name}': {threshold.name} must be a number from "
                                f"{threshold.minimum:g} to {threshold.maximum:g} {threshold.unit}, got {value!r}")
            values[threshold.name] = float(value)
        return values


VERIFIERS: dict[str, Verifier] = {}


def register(verifier: Verifier) -> Verifier:
    if verifier.name in VERIFIERS:
        raise RuntimeError(f"two verification functions are named '{verifier.name}'")
    VERIFIERS[verifier.name] = verifier
    return verifier


def verifier(name: str) -> Verifier:
    """The verification function of that name, or a UserError that names the ones there are."""
    _load()
    if name not in VERIFIERS:
        close = difflib.get_close_matches(name, list(VERIFIERS), n=1)
        hint = f"did you mean '{close[0]}'?" if close else f"there are: {', '.join(sorted(VERIFIERS))}"
        raise UserError(f"no verification function '{name}'; {hint}")
    return VERIFIERS[name]


def names() -> list[str]:
    """Every verification function's name, sorted."""
    _load()
    return sorted(VERIFIERS)


def _load() -> None:
    """Imports every module of this package: each registers its function."""
    import importlib
    import pkgutil
    for module in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{module.name}")
