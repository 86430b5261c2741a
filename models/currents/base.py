"""One protocol for every current field: ``velocity(position, t)``.

A field is plain data (its ``spec``) plus a symbolic law. The law is written once, in
``velocity_sym(xy, t, p)`` with CasADi symbols, where ``p`` is the field's numeric
parameter vector; numeric evaluation goes through the same CasADi function, so the
optimizer (exact derivatives, parameters as NLP parameters so a new forecast does not
rebuild a problem) and the simulator see the same field.

Frames and units: ``xy`` = (x_east_m, y_north_m) in the local plan frame, ``t`` in s,
velocity = (east, north) in m/s. A field that varies with depth (``point_dims == 3``) takes
points (x_east_m, y_north_m, depth_m), depth positive down (docs/depth.md §5); the vertical
current is 0 for every field.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from models.errors import ModelInputError

_REGISTRY: dict[str, type[CurrentField]] = {}


def register_field(cls: type[CurrentField]) -> type[CurrentField]:
    """Class decorator: make a field kind constructible from its spec."""
    _REGISTRY[cls.kind] = cls
    return cls


def _load_kinds() -> None:
    """Import every module of :mod:`models.currents`, so each registers its kinds: adding a
    current source is adding one module with a ``@register_field`` class."""
    import importlib
    import pkgutil
    from pathlib import Path

    package = __name__.rsplit(".", 1)[0]
    for info in pkgutil.iter_modules([str(Path(__file__).parent)]):
        importlib.import_module(f"{package}.{info.name}")


def field_kinds() -> tuple[str, ...]:
    """Every registered current kind."""
    _load_kinds()
    return tuple(sorted(_REGISTRY))


def field_from_spec(spec: dict[str, Any]) -> CurrentField:
    """Build a field from plain data ``{"kind": ..., **parameters}``."""
    if not isinstance(spec, dict) or "kind" not in spec:
        raise ModelInputError("current", spec, "must be a mapping with a 'kind'")
    kind = spec["kind"]
    _load_kinds()
    if kind not in _REGISTRY:
        raise ModelInputError("current.kind", kind, f"must be one of {sorted(_REGISTRY)}")
    return _REGISTRY[kind].from_spec(spec)


class CurrentField(ABC):
    """A current field. Subclasses set ``kind`` and implement the abstract methods."""

    kind: ClassVar[str]
    _symbol_type: ClassVar[Any] = ca.SX
    """Symbol type of casadi_function(). A field whose law has no SX form (the gridded
    B-spline) sets ca.MX; its function is then never inlined, so SX callers get a call node."""

    @abstractmethod
    def parameter_vector(self) -> np.ndarray:
        """Numeric values of the field's parameters, in the order velocity_sym expects."""

    @abstractmethod
    def velocity_sym(self, xy: Any, t: Any, p: Any) -> Any:
        """Current (east, north) in m/s as a CasADi 2x1 expression of xy (2x1), t and p."""

    @property
    @abstractmethod
    def steady(self) -> bool:
        """True when the field does not depend on time."""

    @abstractmethod
    def spec(self) -> dict[str, Any]:
        """Plain, JSON-serialisable data that rebuilds this field via field_from_spec."""

    @classmethod
    @abstractmethod
    def from_spec(cls, spec: dict[str, Any]) -> CurrentField:
        """Inverse of spec(); validates and names bad fields."""

    # -- provided ---------------------------------------------------------------------
    @property
    def point_dims(self) -> int:
        """2 when the field varies in (x, y) only; 3 when it varies with depth too: its points
        are then (x_east_m, y_north_m, depth_m), depth positive down."""
        return 2

    def _default_depth_range_m(self) -> tuple[float, float]:
        """The depths (m, positive down) a depth-varying field describes; (0, 0) otherwise."""
        return (0.0, 0.0)

    @property
    def n_parameters(self) -> int:
        return int(np.asarray(self.parameter_vector()).size)

    def casadi_function(self) -> ca.Function:
        """Function('current', [xy(2), t, p(n_p)], [v(2)]); built once per field object."""
        cached = getattr(self, "_ca_fn", None)
        if cached is None:
            sym = self._symbol_type
            xy, t, p = sym.sym("xy", self.point_dims), sym.sym("t"), sym.sym("p", self.n_parameters)
            opts = {"never_inline": True} if sym is ca.MX else {}
            cached = ca.Function("current", [xy, t, p], [self.velocity_sym(xy, t, p)],
                                 ["xy", "t", "p"], ["v"], opts)
            object.__setattr__(self, "_ca_fn", cached)
        return cached

    def _mapped_function(self, n: int) -> ca.Function:
        """casadi_function() mapped over n columns, p shared (not repeated); cached per n."""
        cache: dict[int, ca.Function] | None = getattr(self, "_ca_maps", None)
        if cache is None:
            cache = {}
            object.__setattr__(self, "_ca_maps", cache)
        fn = cache.get(n)
        if fn is None:
            if len(cache) >= 8:  # a simulator uses one or two sizes; keep the cache small
                cache.pop(next(iter(cache)))
            fn = self._numeric_parts()[0].map(f"current_map{n}", "serial", n, [2], [])
            cache[n] = fn
        return fn

    def _numeric_parts(self) -> tuple[ca.Function, ca.DM]:
        """(function, parameters) that numeric velocity() evaluates: casadi_function() and
        this field's parameter vector. A field may return an equivalent function with its
        parameters folded in when mapping the parametric one is costly (gridded)."""
        return self.casadi_function(), self._parameter_dm()

    def _parameter_dm(self) -> ca.DM:
        """parameter_vector() as a DM column, converted once (gridded fields hold many)."""
        cached = getattr(self, "_p_dm", None)
        if cached is None:
            cached = ca.DM(np.asarray(self.parameter_vector(), dtype=float).reshape(-1, 1))
            object.__setattr__(self, "_p_dm", cached)
        return cached

    def velocity(self, xy: Any, t: Any = 0.0) -> Any:
        """Current at position(s) and time(s).

        Symbolic xy (CasADi 2x1) returns a CasADi expression with this field's parameter
        values as constants. Numeric xy of shape (2,) with t scalar returns shape (2,);
        shape (2, N) with t scalar or shape (N,) returns shape (2, N); shape (2,) with t of
        shape (N,) (one place over time) returns shape (2, N). For a depth-varying field
        (``point_dims == 3``) the points have a third row, the depth in m (positive down).
        """
        if isinstance(xy, ca.SX | ca.MX):
            return self.velocity_sym(xy, t, self._parameter_dm())
        arr = np.asarray(xy, dtype=float)
        tt = np.asarray(t, dtype=float)
        d = self.point_dims
        if arr.ndim not in (1, 2) or arr.shape[0] != d:
            what = "(x_east_m, y_north_m)" if d == 2 else "(x_east_m, y_north_m, depth_m): the field varies with depth"
            raise ModelInputError("xy", arr.shape, f"must have shape ({d},) or ({d}, N) {what}")
        if tt.ndim > 1:
            raise ModelInputError("t", tt.shape, "must be a scalar or have shape (N,)")
        fn, p = self._numeric_parts()
        if arr.ndim == 1 and tt.ndim == 0:
            return np.asarray(fn(arr, float(tt), p)).reshape(2)
        if arr.ndim == 1:
            arr = np.repeat(arr.reshape(d, 1), tt.size, axis=1)
        n = arr.shape[1]
        if tt.ndim == 1 and tt.size != n:
            raise ModelInputError("t", tt.shape, f"must be a scalar or have shape ({n},) to match xy")
        tt = np.broadcast_to(tt, (n,))
        if n == 0:
            return np.zeros((2, 0))
        out = self._mapped_function(n)(arr, tt.reshape(1, n), p)
        return np.asarray(out).reshape(2, n)

    def _default_extent_m(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """The natural (x_range_m, y_range_m) box of the field, or None when it has none."""
        return None

    def _default_time_range_s(self) -> tuple[float, float]:
        """The natural time window (one period, the data's coverage); (0, 0) when steady."""
        return (0.0, 0.0)

    def speed_bound(
        self,
        x_range_m: tuple[float, float] | None = None,
        y_range_m: tuple[float, float] | None = None,
        t_range_s: tuple[float, float] | None = None,
        *,
        n_xy: int = 41,
        n_t: int = 25,
        depth_range_m: tuple[float, float] | None = None,
        n_depth: int = 9,
    ) -> float:
        """Largest current speed (m/s) found on a sample of the box x_range_m x y_range_m x t_range_s.

        A sampled estimate: n_xy points per spatial axis and n_t in time (one when the
        field is steady), boundaries included. It can only under-estimate the true maximum,
        by a margin that shrinks as the sample is refined; it is meant for feasibility
        diagnoses ("the current reaches 0.45 m/s, more than the vehicle's 0.3 m/s"), not as
        a certified bound. Missing ranges default to the field's natural extent (grid box,
        double-gyre domain) and time window (one period, the data's time coverage); a
        depth-varying field is sampled at n_depth depths of depth_range_m too (default: the
        depths it describes).
        """
        extent = self._default_extent_m()
        ranges: list[tuple[float, float]] = []
        for name, given, default in (("x_range_m", x_range_m, extent[0] if extent else None),
                                     ("y_range_m", y_range_m, extent[1] if extent else None)):
            rng = given if given is not None else default
            if rng is None:
                raise ModelInputError(name, None, f"is required: a {self.kind} field has no natural extent")
            ranges.append(_checked_range(name, rng))
        t_rng = _checked_range("t_range_s", t_range_s if t_range_s is not None
                               else self._default_time_range_s())
        if not (isinstance(n_xy, int) and n_xy >= 2):
            raise ModelInputError("n_xy", n_xy, "must be an integer >= 2")
        if not (isinstance(n_t, int) and n_t >= 1):
            raise ModelInputError("n_t", n_t, "must be an integer >= 1")
        xs = np.linspace(*ranges[0], n_xy)
        ys = np.linspace(*ranges[1], n_xy)
        ts = np.array([t_rng[0]]) if self.steady or t_rng[0] == t_rng[1] else np.linspace(*t_rng, n_t)
        if self.point_dims == 3:
            d_rng = _checked_range("depth_range_m", depth_range_m if depth_range_m is not None
                                   else self._default_depth_range_m())
            ds = np.linspace(*d_rng, max(int(n_depth), 2)) if d_rng[0] < d_rng[1] else np.array([d_rng[0]])
            X, Y, D, T = np.meshgrid(xs, ys, ds, ts, indexing="ij")
            v = self.velocity(np.vstack([X.ravel(), Y.ravel(), D.ravel()]), T.ravel())
            return float(np.max(np.hypot(v[0], v[1])))
        X, Y, T = np.meshgrid(xs, ys, ts, indexing="ij")
        v = self.velocity(np.vstack([X.ravel(), Y.ravel()]), T.ravel())
        return float(np.max(np.hypot(v[0], v[1])))


def _checked_range(name: str, rng: Any) -> tuple[float, float]:
    """A (low, high) pair of finite floats with low <= high."""
    try:
        lo, hi = (float(v) for v in rng)
    except (TypeError, ValueError):
        raise ModelInputError(name, rng, "must be a pair (low, high) of numbers") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
        raise ModelInputError(name, rng, "must be finite with low <= high")
    return lo, hi


def _check_spec_keys(kind: str, spec: dict[str, Any], allowed: set[str], required: set[str]) -> None:
    """Refuse unknown and missing keys of a field spec loudly (a typo is not a default)."""
    unknown = sorted(set(spec) - allowed - {"kind"})
    if unknown:
        raise ModelInputError(f"current.{kind}", unknown, f"unknown key(s); allowed: {sorted(allowed)}")
    missing = sorted(required - set(spec))
    if missing:
        raise ModelInputError(f"current.{kind}", missing, "missing required key(s)")


def _number(field: str, value: Any, *, gt: float | None = None, ge: float | None = None,
            lt: float | None = None, le: float | None = None, abs_le: float | None = None) -> float:
    """value as a finite float within the given bounds, else ModelInputError naming field and bound."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ModelInputError(field, value, "must be a number")
    x = float(value)
    if not np.isfinite(x):
        raise ModelInputError(field, value, "must be finite")
    for ok, text in ((gt is None or x > gt, f"must be > {gt}"), (ge is None or x >= ge, f"must be >= {ge}"),
                     (lt is None or x < lt, f"must be < {lt}"), (le is None or x <= le, f"must be <= {le}"),
                     (abs_le is None or abs(x) <= abs_le, f"must satisfy |value| <= {abs_le}")):
        if not ok:
            raise ModelInputError(field, value, text)
    return x
