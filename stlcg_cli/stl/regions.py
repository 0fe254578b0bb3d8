"""Named geometric regions and their signed Euclidean distance as spec-language expressions.

A region lives in the space of some named quantities (states, inputs or derived signals). Its
``signed_distance`` is an :mod:`~stlcg_cli.stl.ast` expression over those names whose value is
the signed Euclidean distance of the point to the region's boundary: positive inside, negative
outside, zero on the boundary. ``inside(region)`` desugars to ``signed_distance >= 0`` and
``outside(region)`` to ``signed_distance <= 0``, so the robustness of each is the distance (or
its negation) and nothing downstream of the parser needs to know about regions.

Closed forms (m_i the face or edge margins, positive inside):

* box: ``max(min_i m_i, 0) - norm(e_1, ..., e_d)``, e_j = ``max(lo_j - p_j, p_j - hi_j, 0)``
  the excess along axis j;
* ball: ``r - norm(p - c)``;
* half-space ``n . p <= b``: ``(b - n . p) / |n|``;
* convex polygon: ``2 max(min_j g_j, 0) - min_j norm(g_j, max(-t_j, t_j - L_j, 0))``, g_j the
  edge margins, t_j the position along edge j (length L_j); the min of norms is the distance to
  the nearest edge segment, which equals min_j g_j inside and the distance to the polygon
  outside.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ..errors import SpecError
from . import ast


class RegionError(SpecError):
    """An invalid region; ``field`` names the part at fault (e.g. ``("radius",)``)."""

    def __init__(self, message: str, field: tuple[str | int, ...] = ()) -> None:
        super().__init__(message)
        self.field = field


@dataclass(frozen=True)
class BoxRegion:
    """An axis-aligned box: ``bounds`` holds (name, lo, hi) per axis."""

    bounds: tuple[tuple[str, float, float], ...]

    def __post_init__(self) -> None:
        if not self.bounds:
            raise RegionError("a box needs at least one axis (name: [lo, hi])")
        _check_unique([b[0] for b in self.bounds], ())
        for name, lo, hi in self.bounds:
            _check_finite((lo, hi), (name,), f"the box's bounds of '{name}'")
            if lo > hi:
                raise RegionError(
                    f"the box's bounds of '{name}' [{lo:g}, {hi:g}] are empty: lo > hi", (name,)
                )

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(b[0] for b in self.bounds)

    def signed_distance(self, span: ast.Span | None = None) -> ast.Expr:
        margins: list[ast.Expr] = []
        excesses: list[ast.Expr] = []
        for name, lo, hi in self.bounds:
            p = ast.Name(name, span)
            low = ast.BinaryOp("-", p, _num(lo, span), span)
            high = ast.BinaryOp("-", _num(hi, span), p, span)
            margins += [low, high]
            excesses.append(ast.Call("max", (
                ast.BinaryOp("-", _num(lo, span), p, span),
                ast.BinaryOp("-", p, _num(hi, span), span),
                _num(0.0, span),
            ), span))
        inner = ast.Call("max", (ast.Call("min", tuple(margins), span), _num(0.0, span)), span)
        outer: ast.Expr = (
            excesses[0] if len(excesses) == 1 else ast.Call("norm", tuple(excesses), span)
        )
        return ast.BinaryOp("-", inner, outer, span)

    def surrogate_stretch(self) -> float:
        """The most the distance outside the box exceeds -(the surrogate): sqrt(d), at a
        corner (the excess vector's norm against its largest component)."""
        return math.sqrt(len(self.bounds))

    def affine_surrogate(self, span: ast.Span | None = None) -> ast.Expr:
        """min over the faces of the face margin: the signed distance inside the box, and
        -(the largest per-axis excess) outside it, which is >= -(the Euclidean distance).
        So ``outside()`` through it never over-states robustness; ``inside()`` may only
        where it fails anyway. A min of affine terms: no binaries in a MILP."""
        margins: list[ast.Expr] = []
        for name, lo, hi in self.bounds:
            p = ast.Name(name, span)
            margins += [ast.BinaryOp("-", p, _num(lo, span), span),
                        ast.BinaryOp("-", _num(hi, span), p, span)]
        return ast.Call("min", tuple(margins), span)


@dataclass(frozen=True)
class BallRegion:
    """A closed ball (a disc in 2-D): ``center`` holds (name, coordinate) per axis."""

    center: tuple[tuple[str, float], ...]
    radius: float

    def __post_init__(self) -> None:
        if not self.center:
            raise RegionError("a ball's center needs at least one coordinate", ("center",))
        _check_unique([c[0] for c in self.center], ("center",))
        for name, c in self.center:
            _check_finite((c,), ("center", name), f"the ball's center coordinate '{name}'")
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise RegionError(f"a ball's radius must be a positive number, got {self.radius:g}",
                              ("radius",))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c[0] for c in self.center)

    def signed_distance(self, span: ast.Span | None = None) -> ast.Expr:
        diffs = tuple(_offset(name, c, span) for name, c in self.center)
        return ast.BinaryOp("-", _num(self.radius, span), ast.Call("norm", diffs, span), span)


@dataclass(frozen=True)
class HalfspaceRegion:
    """The half-space ``normal . p <= offset``: ``normal`` holds (name, coefficient) pairs."""

    normal: tuple[tuple[str, float], ...]
    offset: float

    def __post_init__(self) -> None:
        if not self.normal:
            raise RegionError("a half-space's normal needs at least one component", ("normal",))
        _check_unique([c[0] for c in self.normal], ("normal",))
        for name, c in self.normal:
            _check_finite((c,), ("normal", name), f"the half-space's normal component '{name}'")
        _check_finite((self.offset,), ("offset",), "the half-space's offset")
        if all(c == 0 for _, c in self.normal):
            raise RegionError("a half-space's normal must not be zero", ("normal",))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c[0] for c in self.normal)

    def signed_distance(self, span: ast.Span | None = None) -> ast.Expr:
        length = math.sqrt(sum(c * c for _, c in self.normal))
        return _affine(self.offset / length,
                       [(name, -c / length) for name, c in self.normal], span)


@dataclass(frozen=True)
class PolygonRegion:
    """A convex polygon in the plane of two quantities; vertices in either orientation."""

    over: tuple[str, str]
    vertices: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        if len(self.over) != 2:
            raise RegionError(
                f"a polygon lies in a plane: 'over' must name 2 quantities, got {len(self.over)}",
                ("over",),
            )
        _check_unique(list(self.over), ("over",))
        if len(self.vertices) < 3:
            raise RegionError(
                f"a polygon needs at least 3 vertices, got {len(self.vertices)}", ("vertices",)
            )
        for i, v in enumerate(self.vertices):
            if len(v) != 2:
                raise RegionError(
                    f"polygon vertex {i} must have 2 coordinates (one per name in 'over'), "
                    f"got {len(v)}",
                    ("vertices", i),
                )
            _check_finite(v, ("vertices", i), f"polygon vertex {i}")
        _check_convex(self.vertices)

    @property
    def names(self) -> tuple[str, ...]:
        return self.over

    def counterclockwise(self) -> tuple[tuple[float, float], ...]:
        """The vertices in counter-clockwise order."""
        return self.vertices if _signed_area(self.vertices) > 0 else self.vertices[::-1]

    def signed_distance(self, span: ast.Span | None = None) -> ast.Expr:
        x, y = self.over
        verts = self.counterclockwise()
        margins: list[ast.Expr] = []
        segments: list[ast.Expr] = []
        for j, (ax, ay) in enumerate(verts):
            bx, by = verts[(j + 1) % len(verts)]
            length = math.hypot(bx - ax, by - ay)
            ux, uy = (bx - ax) / length, (by - ay) / length
            nx, ny = uy, -ux  # outward normal of a counter-clockwise polygon
            # g = n . (a - p), positive inside; t = u . (p - a), the position along the edge
            margin = _affine(nx * ax + ny * ay, [(x, -nx), (y, -ny)], span)
            start = ux * ax + uy * ay
            before = _affine(start, [(x, -ux), (y, -uy)], span)  # -t
            after = _affine(-start - length, [(x, ux), (y, uy)], span)  # t - L
            beyond = ast.Call("max", (before, after, _num(0.0, span)), span)
            margins.append(margin)
            segments.append(ast.Call("norm", (margin, beyond), span))
        inner = ast.Call("max", (ast.Call("min", tuple(margins), span), _num(0.0, span)), span)
        twice = ast.BinaryOp("*", _num(2.0, span), inner, span)
        return ast.BinaryOp("-", twice, ast.Call("min", tuple(segments), span), span)

    def surrogate_stretch(self) -> float:
        """The most the distance outside the polygon exceeds -(the surrogate): near a vertex
        whose adjacent outward normals are phi apart, the larger half-plane distance is at
        least cos(phi / 2) times the distance; 1 / cos(phi / 2) for the largest phi."""
        verts = self.counterclockwise()
        normals = []
        for j, (ax, ay) in enumerate(verts):
            bx, by = verts[(j + 1) % len(verts)]
            length = math.hypot(bx - ax, by - ay)
            normals.append(((by - ay) / length, -(bx - ax) / length))
        worst = 1.0
        for j in range(len(normals)):
            (px, py), (qx, qy) = normals[j - 1], normals[j]
            phi = math.acos(max(-1.0, min(1.0, px * qx + py * qy)))
            worst = max(worst, 1.0 / max(math.cos(phi / 2), 1e-12))
        return worst

    def affine_surrogate(self, span: ast.Span | None = None) -> ast.Expr:
        """min over the edges of the edge's half-plane distance: the signed distance inside,
        and >= -(the Euclidean distance) outside (as for a box)."""
        x, y = self.over
        verts = self.counterclockwise()
        margins: list[ast.Expr] = []
        for j, (ax, ay) in enumerate(verts):
            bx, by = verts[(j + 1) % len(verts)]
            length = math.hypot(bx - ax, by - ay)
            nx, ny = (by - ay) / length, -(bx - ax) / length
            margins.append(_affine(nx * ax + ny * ay, [(x, -nx), (y, -ny)], span))
        return ast.Call("min", tuple(margins), span)


Region = BoxRegion | BallRegion | HalfspaceRegion | PolygonRegion
REGION_KINDS = ("box", "ball", "halfspace", "polygon")

#: A group's value: region names and (nested) lists of them.
GroupItem = str | tuple["GroupItem", ...]


def region_from_mapping(spec: Mapping[str, object]) -> Region:
    """A region from its mission-file form, e.g. ``{"ball": {"center": {...}, "radius": 1}}``."""
    if not isinstance(spec, Mapping) or len(spec) != 1:
        raise RegionError(
            f"a region is a mapping with exactly one key, one of {', '.join(REGION_KINDS)}"
        )
    ((kind, body),) = spec.items()
    if kind not in REGION_KINDS or not isinstance(body, Mapping):
        raise RegionError(f"a region's kind must be one of {', '.join(REGION_KINDS)} mapping to "
                          f"its parameters, got '{kind}'")
    if kind == "box":
        sides = [(str(k), _pair(v, k)) for k, v in body.items()]
        return BoxRegion(tuple((name, float(lo), float(hi)) for name, (lo, hi) in sides))
    if kind == "ball":
        center = body.get("center", {})
        return BallRegion(tuple((str(k), float(v)) for k, v in dict(center).items()),
                          float(body.get("radius", 0.0)))
    if kind == "halfspace":
        normal = body.get("normal", {})
        return HalfspaceRegion(tuple((str(k), float(v)) for k, v in dict(normal).items()),
                               float(body.get("offset", 0.0)))
    over = tuple(str(n) for n in body.get("over", ()))
    vertices = [tuple(float(c) for c in v) for v in body.get("vertices", ())]
    return PolygonRegion(
        (over[0], over[1]) if len(over) == 2 else over,  # type: ignore[arg-type]  # checked there
        tuple((v[0], v[1]) if len(v) == 2 else v for v in vertices),  # type: ignore[misc]
    )


def _pair(value: object, name: object) -> tuple[float, float]:
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != 2:
        raise RegionError(f"the box's bounds of '{name}' must be [lo, hi]", (str(name),))
    return float(value[0]), float(value[1])


# ----------------------------------------------------------------------------- helpers


def _num(value: float, span: ast.Span | None) -> ast.Number:
    return ast.Number(float(value), span)


def _offset(name: str, c: float, span: ast.Span | None) -> ast.Expr:
    """``name - c`` (or just ``name`` when c is 0, ``name + |c|`` when c < 0)."""
    p = ast.Name(name, span)
    if c == 0:
        return p
    if c < 0:
        return ast.BinaryOp("+", p, _num(-c, span), span)
    return ast.BinaryOp("-", p, _num(c, span), span)


def _affine(
    constant: float, terms: Sequence[tuple[str, float]], span: ast.Span | None
) -> ast.Expr:
    """``constant + sum c * name`` written with - for negative coefficients, 1 * omitted."""
    trailing = constant < 0 and any(c != 0 for _, c in terms)
    out: ast.Expr | None = None if constant == 0 or trailing else _num(constant, span)
    for name, c in terms:
        if c == 0:
            continue
        magnitude = abs(c)
        term: ast.Expr = ast.Name(name, span)
        if magnitude != 1:
            term = ast.BinaryOp("*", _num(magnitude, span), term, span)
        if out is None:
            out = term if c > 0 else (
                ast.Negate(term, span) if magnitude == 1
                else ast.BinaryOp("*", _num(-magnitude, span), ast.Name(name, span), span)
            )
        else:
            out = ast.BinaryOp("+" if c > 0 else "-", out, term, span)
    if trailing and out is not None:
        out = ast.BinaryOp("-", out, _num(-constant, span), span)
    return out if out is not None else _num(0.0, span)


def _check_unique(names: list[str], field: tuple[str | int, ...]) -> None:
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise RegionError(f"'{name}' is named twice in one region", field)
        seen.add(name)


def _check_finite(values: Sequence[float], field: tuple[str | int, ...], what: str) -> None:
    if not all(math.isfinite(v) for v in values):
        raise RegionError(f"{what} must be finite numbers", field)


def _signed_area(verts: Sequence[tuple[float, float]]) -> float:
    n = len(verts)
    return 0.5 * sum(
        verts[i][0] * verts[(i + 1) % n][1] - verts[(i + 1) % n][0] * verts[i][1]
        for i in range(n)
    )


def _check_convex(verts: Sequence[tuple[float, float]]) -> None:
    """Raise unless the vertices are a simple convex polygon (collinear points allowed)."""
    n = len(verts)
    for i in range(n):
        if verts[i] == verts[(i + 1) % n]:
            raise RegionError(f"polygon vertices {i} and {(i + 1) % n} coincide",
                              ("vertices", (i + 1) % n))
    crosses: list[float] = []
    turning = 0.0
    for i in range(n):
        a, b, c = verts[i - 1], verts[i], verts[(i + 1) % n]
        e1 = (b[0] - a[0], b[1] - a[1])
        e2 = (c[0] - b[0], c[1] - b[1])
        cross = e1[0] * e2[1] - e1[1] * e2[0]
        tiny = 1e-12 * math.hypot(*e1) * math.hypot(*e2)
        crosses.append(0.0 if abs(cross) <= tiny else cross)
        if abs(cross) <= tiny and e1[0] * e2[0] + e1[1] * e2[1] < 0:
            raise RegionError(f"the polygon doubles back on itself at vertex {i} "
                              f"({b[0]:g}, {b[1]:g})", ("vertices", i))
        turning += math.atan2(cross, e1[0] * e2[0] + e1[1] * e2[1])
    if all(c == 0 for c in crosses):
        raise RegionError("the polygon has no area: its vertices are collinear", ("vertices",))
    orientation = 1.0 if turning > 0 else -1.0
    for i, cross in enumerate(crosses):
        if orientation * cross < 0:
            b = verts[i]
            raise RegionError(
                f"the polygon is not convex: it turns the other way at vertex {i} "
                f"({b[0]:g}, {b[1]:g}); split it into convex pieces (a group)",
                ("vertices", i),
            )
    if abs(abs(turning) - 2 * math.pi) > 1e-6:
        raise RegionError(
            "the polygon is not convex: its boundary winds around more than once "
            "(it crosses itself)",
            ("vertices",),
        )
