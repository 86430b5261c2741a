"""How long a mission may last: fixed, free within bounds, or free up to a deadline."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from missions.errors import format_value
from missions.schema.base import Problem, SchemaModel, bound_text, raise_problems


class TimingSpec(SchemaModel):
    """fixed: ``duration_s``; free: within [``min_s``, ``max_s``] (``duration_s`` a guess);
    deadline: free, at most ``deadline_s`` (``duration_s`` a guess).

    ``departure_window_s: [t_lo, t_hi]`` (transits): the vehicle may leave at any time in the
    window (s on the current's clock, t = 0 the mission's time reference); the planner picks the
    best departure (optimizer/departure.py) and the durations above count from the departure.
    """

    mode: Literal["fixed", "free", "deadline"] = "fixed"
    duration_s: float | None = Field(default=None, gt=0)
    min_s: float | None = Field(default=None, gt=0)
    max_s: float | None = Field(default=None, gt=0)
    deadline_s: float | None = Field(default=None, gt=0)
    departure_window_s: tuple[float, float] | None = None

    @model_validator(mode="after")
    def _check(self) -> TimingSpec:
        p: list[Problem] = []
        if self.mode == "fixed":
            if self.duration_s is None:
                p.append(("duration_s", None, "is required for mode fixed"))
            for name in ("min_s", "max_s", "deadline_s"):
                if getattr(self, name) is not None:
                    p.append((name, getattr(self, name), "applies to modes free/deadline, not to mode fixed"))
        elif self.mode == "free":
            if self.deadline_s is not None:
                p.append(("deadline_s", self.deadline_s, "applies to mode deadline; use max_s for mode free"))
            lo = self.min_s if self.min_s is not None else 0.0
            if self.max_s is not None and self.max_s <= lo:
                p.append(("max_s", self.max_s, bound_text(self.max_s, ">", lo, "s") + " (min_s)"))
            if self.duration_s is not None and not (lo <= self.duration_s <= (self.max_s or math.inf)):
                p.append(("duration_s", self.duration_s,
                          f"{format_value(self.duration_s)} (the guess) must lie in [min_s, max_s] = "
                          f"[{lo:g}, {self.max_s if self.max_s is not None else math.inf:g}] s"))
        else:
            if self.deadline_s is None:
                p.append(("deadline_s", None, "is required for mode deadline"))
            if self.max_s is not None:
                p.append(("max_s", self.max_s, "applies to mode free; mode deadline uses deadline_s"))
            lo = self.min_s if self.min_s is not None else 0.0
            if self.deadline_s is not None and self.deadline_s <= lo:
                p.append(("deadline_s", self.deadline_s, bound_text(self.deadline_s, ">", lo, "s") + " (min_s)"))
            if self.duration_s is not None and self.deadline_s is not None and self.duration_s > self.deadline_s:
                p.append(("duration_s", self.duration_s,
                          bound_text(self.duration_s, "<=", self.deadline_s, "s") + " (deadline_s)"))
        if self.departure_window_s is not None:
            lo, hi = self.departure_window_s
            if lo < 0:
                p.append(("departure_window_s", [lo, hi], bound_text(lo, ">=", 0.0, "s") + " (t_lo)"))
            if hi < lo:
                p.append(("departure_window_s", [lo, hi], bound_text(hi, ">=", lo, "s") + " (t_hi >= t_lo)"))
        raise_problems(p)
        return self

    @property
    def upper_s(self) -> float | None:
        """The longest the mission may last (s): duration, max_s or deadline; None if unbounded."""
        if self.mode == "fixed":
            return self.duration_s
        return self.max_s if self.mode == "free" else self.deadline_s
