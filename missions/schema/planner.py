"""How to plan (optional): method, NLP solver, mesh intervals, goal tolerance of the re-simulation."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from missions.schema.base import SchemaModel


class PlannerSpec(SchemaModel):
    """How to plan (optional): method, NLP solver, mesh intervals, goal tolerance of the re-simulation."""

    method: Literal["collocation", "shooting", "sweep", "bvp"] = "collocation"
    solver: Literal["ipopt", "fatrop"] = "ipopt"
    """The collocation NLP's solver: IPOPT (default) or FATROP on the stage-ordered NLP
    (docs/performance.md §20)."""
    intervals: int | None = Field(default=None, ge=4, le=2000)
    tolerance_m: float | None = Field(default=None, gt=0)
