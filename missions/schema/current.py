"""The mission's current: a CF-NetCDF file in the data directory, or an analytic field."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Discriminator, Field, Tag, field_validator, model_validator

from missions.errors import format_value
from missions.schema.base import SchemaModel, raise_problems
from models.currents import field_from_spec
from models.errors import ModelInputError


def _iso_datetime(value: Any) -> Any:
    """An ISO 8601 date-time as text (YAML may hand over a datetime already)."""
    if value is None:
        return None
    if isinstance(value, datetime):
        return value.isoformat()
    text = str(value).strip()
    try:
        datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        raise_problems([("", value, f"{format_value(value)} is not an ISO 8601 date-time (e.g. 2024-07-15T00:00:00Z)")])
    return text


class GriddedCurrentSpec(SchemaModel):
    """A current from a CF-NetCDF file in the data directory (see models/currents/gridded.py).

    The file's lon/lat grid is projected about the mission's ``origin`` (default: the grid's
    centre); t = 0 is ``time_reference``, by default ``start.time`` or else the first time.
    """

    kind: Literal["gridded"]
    path: str = Field(min_length=1, max_length=1024)
    """Relative to the mission file's directory or to the data directory; never outside it."""
    depth_m: float | None = Field(default=None, ge=0)
    depth_axis: bool = False
    """Keep every depth level of the file (not with depth_m): the current varies with depth. A
    vehicle with a depth state (abe_3d) reads it at its depth along the path, interpolated by a
    spline in depth; a planar vehicle at the mission's depth_m."""
    time_reference: Annotated[str | None, BeforeValidator(_iso_datetime)] = None
    fill_nan: Literal["error", "zero"] = "error"
    east_variable: str | None = None
    north_variable: str | None = None
    parametric: bool = False
    """B-spline coefficients as NLP parameters (cheap forecast updates on small grids)."""
    time_coverage: Literal["require", "hold"] = "require"
    """A file with a time axis must cover the mission's time span (``require``, the default: a
    mission outside it is refused naming both spans), or the current before the file's first
    and after its last time is held at those values (``hold``, stated in the plan's notes)."""

    @field_validator("path")
    @classmethod
    def _path(cls, v: str) -> str:
        if "\x00" in v:
            raise_problems([("", v, "must not contain NUL characters")])
        return v

    def spec(self) -> dict[str, Any]:
        return self.model_dump(exclude_none=True)


class AnalyticCurrentSpec(BaseModel):
    """An analytic current: ``kind`` (uniform, shear, vortex, tidal, double_gyre, sum) and
    its parameters, checked by models.currents.field_from_spec (unknown keys refused there)."""

    model_config = ConfigDict(extra="allow", allow_inf_nan=False, frozen=True)
    kind: str

    @model_validator(mode="after")
    def _check(self) -> AnalyticCurrentSpec:
        spec = self.spec()
        try:
            field_from_spec(spec)
        except ModelInputError as exc:
            rel = exc.field
            for prefix in ("current.", f"{self.kind}."):
                if rel.startswith(prefix):
                    rel = rel[len(prefix):]
            if rel in ("current", self.kind) or rel.split(".")[0].split("[")[0] not in spec:
                rel = ""
            keys = exc.value if isinstance(exc.value, list) else []
            if not rel and keys and all(isinstance(k, str) and k in spec for k in keys):
                # unknown or missing keys: one problem per key, at the key
                why = exc.expected.split(";", 1)[-1].strip()
                raise_problems([(k, spec[k], f"is not a parameter of a {self.kind} current; {why}") for k in keys])
            raise_problems([(rel, exc.value, f"{format_value(exc.value)} {exc.expected}")])
        except (TypeError, ValueError) as exc:
            raise_problems([("", self.kind, f"is not a valid {self.kind} current: {exc}")])
        return self

    def spec(self) -> dict[str, Any]:
        return self.model_dump()


def _current_tag(value: Any) -> str:
    kind = value.get("kind") if isinstance(value, dict) else getattr(value, "kind", None)
    return "gridded" if kind == "gridded" else "analytic"


CurrentSpec = Annotated[
    Annotated[GriddedCurrentSpec, Tag("gridded")] | Annotated[AnalyticCurrentSpec, Tag("analytic")],
    Discriminator(_current_tag),
]
