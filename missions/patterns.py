"""Survey geometry: lawnmower (boustrophedon) patterns over a polygon, and their turns.

Local frame: x east, y north, metres. An orientation is the direction of the survey lines in
radians from east, counter-clockwise; lines at theta and theta + pi are the same lines, so
orientations are reported in [0, pi).

How a pattern is laid out (``lawnmower``):

* Lines. In the frame rotated so that the lines run along u (u = x cos theta + y sin theta,
  v = -x sin theta + y cos theta) the polygon spans a width H in v. n = ceil(H / spacing)
  lines are placed exactly ``spacing_m`` apart and centred across the width, so the swath of
  each line (spacing wide) reaches the polygon's edges: when H is a multiple of the spacing
  the outer lines sit half a spacing inside the edges; otherwise the swaths overhang both
  edges equally, by less than half a spacing. A polygon narrower than the spacing gets one
  line through its middle. Each line is clipped to the polygon with a half-open crossing rule
  (robust at vertices), so a line crossing a concave polygon several times gives several
  segments: the legs.
* Cells. Segments on consecutive lines whose u-intervals overlap are connected. A cell is a
  maximal run of lines in which each segment is connected to exactly one segment on the next
  line and that one to no other (the boustrophedon cell decomposition): at a split or a merge
  of the polygon a new cell begins. A cell is flown as one boustrophedon, so the path does not
  cross itself inside a cell.
* Order of lines in a cell. If 2 * turn_radius_m <= spacing_m, adjacent lines are flown in turn
  with alternating direction (U-turns of one spacing). Otherwise the vehicle cannot U-turn
  onto the adjacent line and the lines are interlaced: with q = ceil(2 r / spacing) lines
  are grouped in blocks of 2 q (the last block takes the remainder, so it has 2q..4q-1 lines).
  A block of 2 g lines (g = block size // 2) is flown g-1, 2g-1, g-2, 2g-2, ..., 0, g (steps
  +g and -(g+1)), a block of 2 g + 1 lines g, 2g, g-1, 2g-1, ..., 1, g+1, 0, and consecutive
  blocks are joined by a step of at least 2q - 1 lines: every turn joins lines at least
  q spacings >= 2 r apart and is a plain U-turn (a "racetrack"). A cell with more than one but
  fewer than 2 q lines cannot be interlaced; it is flown in order with extended (keyhole)
  turns, and the pattern's ``notes`` say so.
* Order of cells. From the current position the nearest entry (first waypoint over the four
  ways to fly a cell: lines in either order, first line in either direction) of an unvisited
  cell is flown next (greedy). With ``start_m`` the first cell is the one whose entry is
  nearest ``start_m`` (for a convex polygon: the corner nearest it). Without it every cell and
  entry is tried as the start (for more than 16 cells only the cells holding the first and
  last lines) and the shortest total path wins; ties go to the right-most line (looking along
  the orientation) flown along +orientation, e.g. the southern line flown east at 0 rad.
  Transits between cells are straight and may cross earlier legs where the polygon's shape
  leaves no other way.
* Turns. Each turn's length is the shortest path of bounded curvature (Dubins) from the end of
  a leg, with its heading, to the start of the next (straight when turn_radius_m is 0): a
  U-turn between lines d >= 2 r apart is pi r + d - 2 r, a tighter one is the longer keyhole.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from models.errors import ModelInputError

Point = tuple[float, float]
Leg = tuple[Point, Point]
_Cell = list[tuple[int, float, float]]  # (line index, u0, u1) per line, in line order
_Flight = list[tuple[float, float, float]]  # (line index, u_from, u_to) per leg, in flying order

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class SurveyPattern:
    """A lawnmower pattern in flying order (local frame, metres)."""

    legs: list[Leg]
    """Straight survey legs ((x0, y0), (x1, y1)) in flying order."""
    waypoints: list[Point]
    """Leg ends in flying order: [leg0 start, leg0 end, leg1 start, leg1 end, ...]."""
    turns: list[tuple[int, int, float]]
    """(from_leg, to_leg, length_m) for each connection, the Dubins length at the turn radius."""
    total_length_m: float
    """Legs plus turns (m)."""
    coverage_area_m2: float
    """Swath area: sum of leg lengths times the spacing (m^2); overlaps are counted twice."""
    orientation_rad: float
    """Direction of the lines, radians from east counter-clockwise, in [0, pi)."""
    spacing_m: float
    """Distance between adjacent lines (m)."""
    turn_radius_m: float = 0.0
    """Turn radius used for the order and the turn lengths (m)."""
    interlace_gap_lines: int = 1
    """Smallest line gap a turn may join: 1 is the plain boustrophedon, q > 1 the interlaced order."""
    n_cells: int = 1
    """Number of boustrophedon cells the polygon was decomposed into."""
    notes: tuple[str, ...] = field(default_factory=tuple)
    """What the layout had to compromise on (e.g. cells too small to interlace)."""

    @property
    def n_legs(self) -> int:
        """Number of legs."""
        return len(self.legs)

    def leg_lengths_m(self) -> np.ndarray:
        """(n,) leg lengths (m)."""
        a = np.asarray(self.legs, dtype=float).reshape(-1, 2, 2)
        return np.hypot(*(a[:, 1] - a[:, 0]).T)

    def leg_directions(self) -> np.ndarray:
        """(n, 2) unit vectors along each leg, in flying direction."""
        a = np.asarray(self.legs, dtype=float).reshape(-1, 2, 2)
        d = a[:, 1] - a[:, 0]
        return d / np.hypot(d[:, 0], d[:, 1])[:, None]

    def leg_midpoints_m(self) -> np.ndarray:
        """(n, 2) leg midpoints (m): where to sample a current per leg."""
        a = np.asarray(self.legs, dtype=float).reshape(-1, 2, 2)
        return a.mean(axis=1)

    def turn_lengths_m(self) -> np.ndarray:
        """(n - 1,) turn lengths (m) in flying order."""
        return np.array([t[2] for t in self.turns], dtype=float)


# --------------------------------------------------------------------------- validation


def _finite_float(x: object, field_name: str, expected: str) -> float:
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError) as err:
        raise ModelInputError(field_name, x, expected) from err
    if not math.isfinite(v):
        raise ModelInputError(field_name, x, expected)
    return v


def _polygon_area_m2(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _validate_polygon(polygon_m: object) -> np.ndarray:
    """(N, 2) vertices of a simple polygon with positive area; a closing repeat vertex is dropped."""
    try:
        p = np.asarray(polygon_m, dtype=float)
    except (TypeError, ValueError) as err:
        raise ModelInputError("survey.polygon_m", polygon_m, "must be a list of (x, y) vertices in m") from err
    if p.ndim != 2 or p.shape[1] != 2:
        raise ModelInputError("survey.polygon_m", f"shape {p.shape}", "must be a list of (x, y) vertices in m")
    if len(p) >= 2 and np.array_equal(p[0], p[-1]):
        p = p[:-1]
    if len(p) < 3:
        raise ModelInputError("survey.polygon_m", f"{len(p)} vertices", "must have at least 3 vertices")
    bad = np.flatnonzero(~np.all(np.isfinite(p), axis=1))
    if bad.size:
        i = int(bad[0])
        raise ModelInputError(f"survey.polygon_m[{i}]", p[i].tolist(), "must be finite (m)")
    scale = float(np.max(np.ptp(p, axis=0)))
    step = np.hypot(*(np.roll(p, -1, axis=0) - p).T)
    rep = np.flatnonzero(step <= 1e-12 * max(scale, 1.0))
    if rep.size:
        i = int(rep[0])
        j = (i + 1) % len(p)
        raise ModelInputError(f"survey.polygon_m[{j}]", p[j].tolist(), f"repeats vertex {i} (zero-length edge)")
    rel = p - p[0]
    spread = float(np.max(np.abs(rel[:, 0, None] * rel[None, :, 1] - rel[:, 1, None] * rel[None, :, 0])))
    if not spread > 1e-12 * max(scale, 1.0) ** 2:
        raise ModelInputError("survey.polygon_m", "area 0 m^2", "must enclose an area > 0 (the vertices are collinear)")
    crossing = _first_self_intersection(p, 1e-9 * max(scale, 1.0))
    if crossing is not None:
        i, j = crossing
        n = len(p)
        raise ModelInputError(f"survey.polygon_m[{j}]", p[j].tolist(),
                              f"self-intersecting at vertex {j}: edge {j}-{(j + 1) % n} meets edge {i}-{(i + 1) % n}; "
                              "the vertices must trace a simple polygon")
    area = abs(_polygon_area_m2(p))
    if not area > 1e-12 * max(scale, 1.0) ** 2:  # a simple polygon that is not collinear has area; kept as a guard
        raise ModelInputError("survey.polygon_m", f"area {area:g} m^2", "must enclose an area > 0")
    return p


def _segments_intersect(a0: np.ndarray, a1: np.ndarray, b0: np.ndarray, b1: np.ndarray, tol: float) -> np.ndarray:
    """Vectorised closed-segment intersection test (touching and collinear overlap count)."""

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])

    def on_segment(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:  # r within the box of p-q
        lo, hi = np.minimum(p, q) - tol, np.maximum(p, q) + tol
        return np.all((lo <= r) & (r <= hi), axis=-1)

    la = np.hypot(a1[..., 0] - a0[..., 0], a1[..., 1] - a0[..., 1])
    lb = np.hypot(b1[..., 0] - b0[..., 0], b1[..., 1] - b0[..., 1])
    d1, d2 = cross(b0, b1, a0), cross(b0, b1, a1)
    d3, d4 = cross(a0, a1, b0), cross(a0, a1, b1)
    ta, tb = tol * lb, tol * la
    straddle_b = ((d1 > ta) & (d2 < -ta)) | ((d1 < -ta) & (d2 > ta))
    straddle_a = ((d3 > tb) & (d4 < -tb)) | ((d3 < -tb) & (d4 > tb))
    proper = straddle_a & straddle_b
    touch = ((np.abs(d1) <= ta) & on_segment(b0, b1, a0)) | ((np.abs(d2) <= ta) & on_segment(b0, b1, a1)) \
        | ((np.abs(d3) <= tb) & on_segment(a0, a1, b0)) | ((np.abs(d4) <= tb) & on_segment(a0, a1, b1))
    return proper | touch


def _first_self_intersection(p: np.ndarray, tol: float) -> tuple[int, int] | None:
    """(i, j), i < j, for the first pair of non-adjacent edges that meet; None for a simple polygon."""
    n = len(p)
    q = np.roll(p, -1, axis=0)
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))  # edges 0 and n-1 share vertex 0
    i, j = i[keep], j[keep]
    if i.size == 0:
        return None
    hit = _segments_intersect(p[i], q[i], p[j], q[j], tol)
    if not np.any(hit):
        return None
    order = np.lexsort((i[hit], j[hit]))  # the earliest vertex at which the polygon turns bad
    k = order[0]
    return int(i[hit][k]), int(j[hit][k])


# --------------------------------------------------------------------------- Dubins turns


def _mod2pi(a: float) -> float:
    return a - _TWO_PI * math.floor(a / _TWO_PI)


def dubins_path(start_m: Sequence[float], start_heading_rad: float, end_m: Sequence[float], end_heading_rad: float,
                radius_m: float) -> tuple[str, tuple[float, float, float]]:
    """Shortest path of curvature <= 1/radius between two poses (Dubins 1957).

    Returns the word ("LSL", "RSR", "LSR", "RSL", "RLR" or "LRL"; L = left/counter-clockwise
    arc, R = right arc, S = straight) and the three segment lengths in metres. Headings are
    radians from east, counter-clockwise. Formulas after Shkel & Lumelsky (2001).
    """
    r = float(radius_m)
    dx, dy = float(end_m[0]) - float(start_m[0]), float(end_m[1]) - float(start_m[1])
    if r <= 0:
        return "S", (0.0, math.hypot(dx, dy), 0.0)
    d = math.hypot(dx, dy) / r
    th = math.atan2(dy, dx) if d > 0 else 0.0
    a, b = _mod2pi(start_heading_rad - th), _mod2pi(end_heading_rad - th)
    sa, ca, sb, cb = math.sin(a), math.cos(a), math.sin(b), math.cos(b)
    cab = math.cos(a - b)
    words: list[tuple[str, float, float, float]] = []
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)  # LSL
    if p2 >= 0:
        tmp = math.atan2(cb - ca, d + sa - sb)
        words.append(("LSL", _mod2pi(tmp - a), math.sqrt(p2), _mod2pi(b - tmp)))
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)  # RSR
    if p2 >= 0:
        tmp = math.atan2(ca - cb, d - sa + sb)
        words.append(("RSR", _mod2pi(a - tmp), math.sqrt(p2), _mod2pi(tmp - b)))
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)  # LSR
    if p2 >= 0:
        p = math.sqrt(p2)
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        words.append(("LSR", _mod2pi(tmp - a), p, _mod2pi(tmp - b)))
    p2 = -2 + d * d + 2 * cab - 2 * d * (sa + sb)  # RSL
    if p2 >= 0:
        p = math.sqrt(p2)
        tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        words.append(("RSL", _mod2pi(a - tmp), p, _mod2pi(b - tmp)))
    c = (6 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8  # RLR
    if abs(c) <= 1:
        p = _mod2pi(_TWO_PI - math.acos(c))
        t = _mod2pi(a - math.atan2(ca - cb, d - sa + sb) + p / 2)
        words.append(("RLR", t, p, _mod2pi(a - b - t + p)))
    c = (6 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8  # LRL
    if abs(c) <= 1:
        p = _mod2pi(_TWO_PI - math.acos(c))
        t = _mod2pi(-a - math.atan2(ca - cb, d + sa - sb) + p / 2)
        words.append(("LRL", t, p, _mod2pi(b - a - t + p)))
    word, t, p, q = min(words, key=lambda w: w[1] + w[2] + w[3])
    return word, (t * r, p * r, q * r)


def dubins_samples(start_m: Sequence[float], start_heading_rad: float, end_m: Sequence[float],
                   end_heading_rad: float, radius_m: float, n: int = 101) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points along the Dubins path: (arc length s (n,), positions (n, 2), headings (n,) unwrapped)."""
    word, seg = dubins_path(start_m, start_heading_rad, end_m, end_heading_rad, radius_m)
    total = float(sum(seg))
    s = np.linspace(0.0, total, n)
    pos = np.zeros((n, 2))
    head = np.zeros(n)
    x, y, h = float(start_m[0]), float(start_m[1]), float(start_heading_rad)
    bounds = np.cumsum([0.0, *seg])
    r = float(radius_m)
    for i, si in enumerate(s):
        px, py, ph = x, y, h
        for k, (kind, length) in enumerate(zip(word if word != "S" else "SSS", seg, strict=False)):
            ds = float(np.clip(si - bounds[k], 0.0, length))
            if ds <= 0.0:
                break
            if kind == "S" or r <= 0:
                px, py = px + ds * math.cos(ph), py + ds * math.sin(ph)
            else:
                sign = 1.0 if kind == "L" else -1.0
                nh = ph + sign * ds / r
                px += sign * r * (math.sin(nh) - math.sin(ph))
                py -= sign * r * (math.cos(nh) - math.cos(ph))
                ph = nh
        pos[i], head[i] = (px, py), ph
    return s, pos, head


def dubins_turn_rad(start_m: Sequence[float], start_heading_rad: float, end_m: Sequence[float],
                    end_heading_rad: float, radius_m: float) -> float:
    """Net heading change (rad, counter-clockwise positive) along the shortest Dubins path.

    Headings are angles, but a collocation OCP's heading state is a number: a turn must end at
    ``start + this`` to fly the Dubins path's way round, not at the end heading as written
    (which may be a whole turn off). A radius <= 0 (no turn limit) is taken as a radius
    1e-3 of the distance: turn toward the goal, go straight, turn onto the end heading.
    """
    dist = math.hypot(float(end_m[0]) - float(start_m[0]), float(end_m[1]) - float(start_m[1]))
    r = float(radius_m) if radius_m > 0 else 1e-3 * max(dist, 1.0)
    word, seg = dubins_path(start_m, start_heading_rad, end_m, end_heading_rad, r)
    turn = sum((1.0 if k == "L" else -1.0) * length / r for k, length in zip(word, seg, strict=False) if k in "LR")
    base = (end_heading_rad - start_heading_rad + math.pi) % _TWO_PI - math.pi
    return float(base + _TWO_PI * round((turn - base) / _TWO_PI))


def dubins_path_length_m(start_m: Sequence[float], start_heading_rad: float, end_m: Sequence[float],
                         end_heading_rad: float, radius_m: float) -> float:
    """Length (m) of the shortest bounded-curvature path between two poses (see ``dubins_path``)."""
    return float(sum(dubins_path(start_m, start_heading_rad, end_m, end_heading_rad, radius_m)[1]))


# --------------------------------------------------------------------------- line order


def interlaced_order(n_lines: int, gap_lines: int) -> list[int] | None:
    """Order of ``n_lines`` adjacent lines in which consecutive lines are >= ``gap_lines`` apart.

    gap_lines <= 1 gives 0, 1, 2, ... (plain boustrophedon). Otherwise the block pattern of the
    module docstring; None when no such order exists (1 < n_lines < 2 gap_lines).
    """
    if gap_lines <= 1 or n_lines <= 1:
        return list(range(n_lines))
    if n_lines < 2 * gap_lines:
        return None
    n_blocks = n_lines // (2 * gap_lines)
    sizes = [2 * gap_lines] * n_blocks
    sizes[-1] += n_lines - n_blocks * 2 * gap_lines
    order: list[int] = []
    offset = 0
    for size in sizes:
        g = size // 2
        if size % 2 == 0:
            block = [x for i in range(g) for x in (g - 1 - i, 2 * g - 1 - i)]
        else:
            block = [x for i in range(g) for x in (g - i, 2 * g - i)] + [0]
        order.extend(offset + x for x in block)
        offset += size
    return order


# --------------------------------------------------------------------------- clipping and cells


def _line_segments(pr: np.ndarray, levels: np.ndarray, tol: float) -> list[list[tuple[float, float]]]:
    """Per level v, the sorted (u0, u1) intervals of the line v = level inside the polygon."""
    a, b = pr, np.roll(pr, -1, axis=0)
    av, bv = a[:, 1][None, :], b[:, 1][None, :]
    lv = levels[:, None]
    crosses = (av <= lv) != (bv <= lv)  # half-open: a vertex on the line counts once
    with np.errstate(divide="ignore", invalid="ignore"):
        u = a[:, 0][None, :] + (lv - av) * (b[:, 0] - a[:, 0])[None, :] / (bv - av)
    out: list[list[tuple[float, float]]] = []
    for row in range(len(levels)):
        us = np.sort(u[row, crosses[row]])
        segs = [(float(us[i]), float(us[i + 1])) for i in range(0, len(us) - 1, 2) if us[i + 1] - us[i] > tol]
        out.append(segs)
    return out


def _cells(segments: list[list[tuple[float, float]]], tol: float) -> list[_Cell]:
    """Boustrophedon cells: runs of (line, u0, u1) with one-to-one overlap between consecutive lines."""
    cells: list[_Cell] = []
    cell_of: dict[tuple[int, int], int] = {}
    for j, segs in enumerate(segments):
        prev = segments[j - 1] if j > 0 else []
        for k, (u0, u1) in enumerate(segs):
            down = [m for m, (p0, p1) in enumerate(prev) if min(u1, p1) - max(u0, p0) > tol]
            cont = None
            if len(down) == 1:
                m = down[0]
                p0, p1 = prev[m]
                up = [x for x, (s0, s1) in enumerate(segs) if min(s1, p1) - max(s0, p0) > tol]
                if len(up) == 1:
                    cont = cell_of[(j - 1, m)]
            if cont is None:
                cells.append([])
                cont = len(cells) - 1
            cells[cont].append((j, u0, u1))
            cell_of[(j, k)] = cont
    return cells


def _cell_variants(cell: _Cell, gap: int) -> tuple[list[_Flight], bool]:
    """The four ways to fly a cell as lists of (v-index, u_from, u_to); and whether it is interlaced."""
    m = len(cell)
    order = interlaced_order(m, gap)
    interlaced_ok = order is not None
    if order is None:
        order = list(range(m))
    variants = []
    for mirror in (False, True):
        seq = [m - 1 - i for i in order] if mirror else order
        for flip in (False, True):
            legs = []
            for pos, i in enumerate(seq):
                j, u0, u1 = cell[i]
                forward = (pos % 2 == 0) != flip
                legs.append((float(j), u0, u1) if forward else (float(j), u1, u0))
            variants.append(legs)
    return variants, interlaced_ok


def _plan_order(cell_variants: list[list[_Flight]], to_xy: Callable[[float, float], np.ndarray],
                start_xy: np.ndarray | None) -> _Flight:
    """Greedy nearest-entry order of cells (see module docstring); returns the legs in flying order."""
    n = len(cell_variants)
    entry = np.array([[to_xy(v[0][0], v[0][1]) for v in cv] for cv in cell_variants])  # (n, 4, 2)
    exit_ = np.array([[to_xy(v[-1][0], v[-1][2]) for v in cv] for cv in cell_variants])
    inside = np.array([[_legs_length(v, to_xy) for v in cv] for cv in cell_variants])  # (n, 4)

    def greedy(c: int, k: int) -> tuple[float, list[tuple[int, int]]]:
        seq, todo = [(c, k)], np.ones(n, dtype=bool)
        todo[c] = False
        total, pos = float(inside[c, k]), exit_[c, k]
        for _ in range(n - 1):
            dist = np.where(todo[:, None], np.hypot(*(entry - pos).transpose(2, 0, 1)), np.inf)
            c, k = divmod(int(np.argmin(dist)), 4)  # ties: lowest cell, then variant
            seq.append((c, k))
            todo[c] = False
            total += float(dist[c, k] + inside[c, k])
            pos = exit_[c, k]
        return total, seq

    if start_xy is not None:
        d0 = np.round(np.hypot(*(entry - start_xy).transpose(2, 0, 1)), 6)
        _, seq = greedy(*divmod(int(np.argmin(d0)), 4))
    else:
        # Every start for up to 16 cells; beyond that (rare) the cells holding the first and the
        # last line, which keeps the search O(n^2) vectorised steps.
        top = [max(leg[0] for leg in cv[0]) for cv in cell_variants]
        starts = range(n) if n <= 16 else sorted({0} | {c for c in range(n) if top[c] == max(top)})
        best_total, seq = math.inf, []
        for c in starts:
            for k in range(4):
                total, order = greedy(c, k)
                if total < best_total * (1 - 1e-9):
                    best_total, seq = total, order
    return [leg for c, k in seq for leg in cell_variants[c][k]]


def _legs_length(legs: _Flight, to_xy: Callable[[float, float], np.ndarray]) -> float:
    """Legs plus straight connections of one way of flying a cell (for comparing orders)."""
    total = 0.0
    prev = None
    for j, a, b in legs:
        p, q = to_xy(j, a), to_xy(j, b)
        total += float(np.hypot(*(q - p)))
        if prev is not None:
            total += float(np.hypot(*(p - prev)))
        prev = q
    return total


# --------------------------------------------------------------------------- public API


def lawnmower(polygon_m: object, spacing_m: float, orientation_rad: float, turn_radius_m: float,
              start_m: Sequence[float] | None = None) -> SurveyPattern:
    """Lawnmower pattern over a simple polygon (convex or not); the layout rules are in the module docstring.

    polygon_m: (N, 2) vertices (m), N >= 3, simple, area > 0 (a closing repeat is allowed).
    spacing_m: distance between lines (m). orientation_rad: line direction, radians from east
    counter-clockwise. turn_radius_m: the vehicle's minimum turn radius (m), >= 0. start_m:
    where the vehicle starts (m): the pattern begins at the entry nearest it.
    """
    poly = _validate_polygon(polygon_m)
    s = _finite_float(spacing_m, "survey.line_spacing_m", "must be > 0")
    if s <= 0:
        raise ModelInputError("survey.line_spacing_m", spacing_m, "must be > 0")
    theta = _finite_float(orientation_rad, "survey.orientation_rad", "must be finite (rad)") % math.pi
    r = _finite_float(turn_radius_m, "survey.turn_radius_m", "must be finite and >= 0 m")
    if r < 0:
        raise ModelInputError("survey.turn_radius_m", turn_radius_m, "must be >= 0 m")
    start_xy = None
    if start_m is not None:
        try:
            start_xy = np.asarray(start_m, dtype=float)
        except (TypeError, ValueError) as err:
            raise ModelInputError("survey.start_m", start_m, "must be an (x, y) point in m") from err
        if start_xy.shape != (2,) or not np.all(np.isfinite(start_xy)):
            raise ModelInputError("survey.start_m", start_m, "must be a finite (x, y) point in m")

    ct, st = math.cos(theta), math.sin(theta)
    pr = np.column_stack([poly[:, 0] * ct + poly[:, 1] * st, -poly[:, 0] * st + poly[:, 1] * ct])
    vmin, vmax = float(pr[:, 1].min()), float(pr[:, 1].max())
    width = vmax - vmin
    scale = float(np.max(np.ptp(pr, axis=0)))
    tol = 1e-9 * max(scale, 1.0)
    n_lines = max(1, math.ceil(width / s - 1e-6))
    margin = (n_lines * s - width) / 2
    levels = vmin - margin + s / 2 + s * np.arange(n_lines)
    segments = _line_segments(pr, levels, tol)
    cells = [c for c in _cells(segments, tol) if c]

    def to_xy(j: float, u: float) -> np.ndarray:
        v = levels[int(j)]
        return np.array([u * ct - v * st, u * st + v * ct])

    gap = 1 if 2 * r <= s * (1 + 1e-9) else math.ceil(2 * r / s - 1e-9)
    variants, notes = [], []
    for idx, cell in enumerate(cells):
        cv, ok = _cell_variants(cell, gap)
        variants.append(cv)
        if not ok:
            notes.append(f"cell {idx} has {len(cell)} lines, too few to interlace with turn radius {r:g} m "
                         f"(needs {2 * gap}): flown in order with extended (keyhole) turns")
    flown = _plan_order(variants, to_xy, start_xy) if variants else []

    legs: list[Leg] = []
    for j, a, b in flown:
        p, q = to_xy(j, a), to_xy(j, b)
        legs.append(((float(p[0]), float(p[1])), (float(q[0]), float(q[1]))))
    waypoints = [pt for leg in legs for pt in leg]
    headings = [math.atan2(q[1] - p[1], q[0] - p[0]) for p, q in legs]
    turns = [(i, i + 1, dubins_path_length_m(legs[i][1], headings[i], legs[i + 1][0], headings[i + 1], r))
             for i in range(len(legs) - 1)]
    leg_total = float(sum(math.hypot(q[0] - p[0], q[1] - p[1]) for p, q in legs))
    return SurveyPattern(
        legs=legs, waypoints=waypoints, turns=turns,
        total_length_m=leg_total + float(sum(t[2] for t in turns)),
        coverage_area_m2=leg_total * s, orientation_rad=theta, spacing_m=s, turn_radius_m=r,
        interlace_gap_lines=gap, n_cells=len(cells), notes=tuple(notes),
    )


def choose_orientation(polygon_m: object, spacing_m: float, turn_radius_m: float,
                       energy_fn: Callable[[SurveyPattern], float],
                       candidates_deg: Iterable[float] = range(0, 180, 5),
                       start_m: Sequence[float] | None = None) -> tuple[float, SurveyPattern]:
    """The candidate orientation (rad) whose pattern has the least ``energy_fn(pattern)``, and that pattern.

    This is how the planner chooses the orientation "to minimise energy in the current": give
    an energy_fn that times the legs in the current (missions.leg_timing) and adds the turns.
    A candidate whose energy is not finite (infeasible in the current) is skipped; ties keep
    the first candidate. When no candidate gives a finite energy the first candidate is
    returned, so that the caller's own energy evaluation reports the infeasibility as a status.
    """
    cands = [_finite_float(c, "survey.orientation_candidates_deg", "must be finite (deg)") for c in candidates_deg]
    if not cands:
        raise ModelInputError("survey.orientation_candidates_deg", [], "must list at least one orientation")
    best: tuple[float, float, SurveyPattern] | None = None
    for deg in cands:
        pattern = lawnmower(polygon_m, spacing_m, math.radians(deg), turn_radius_m, start_m)
        energy = float(energy_fn(pattern))
        if math.isfinite(energy) and (best is None or energy < best[0]):
            best = (energy, pattern.orientation_rad, pattern)
    if best is None:
        pattern = lawnmower(polygon_m, spacing_m, math.radians(cands[0]), turn_radius_m, start_m)
        return pattern.orientation_rad, pattern
    return best[1], best[2]
