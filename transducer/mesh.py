"""Structured triangle mesh of the axisymmetric half-section (r >= 0, z) of the stack.

The mesh is built from the axial segments of :func:`transducer.geometry.expand_layers`
(or any objects with the same attributes: ``kind, material, z0, z1, r_inner, r_outer0,
r_outer1, profile, poling`` and ``r_outer(z)``):

* **z-levels.** Every segment end is a level; each segment is cut into slices of size h
  (at least ``min_layer_elements``). With ``grading = g < 1`` the slices start at g h at both
  ends of every segment (material interfaces) and grow geometrically by 1.5 up to h; the
  radial bands are graded the same way toward every radial breakpoint except the axis. The
  re-entrant corners (ring bore against a cover, horn step) sit at such interface/breakpoint
  crossings, where the strain is singular and the refinement pays off most.
* **radial nodes.** All inner and outer radii of all segments are breakpoints of one global
  radial node list (each band between breakpoints cut into pieces of about h, graded as above),
  so nodes coincide on every interface between two segments (conforming mesh, one node set).
  On the interior levels of a tapered (cone / exponential) segment the outer radius r_o(z) is
  not a breakpoint: the global nodes below ``r_o(z) - h_band / 2`` plus r_o(z) are used.
* **strips.** Between two consecutive levels each segment's node chains are joined by an
  advancing-front strip triangulation (the chain whose next node lies at the smaller radius
  advances). Identical chains give right triangles (a split structured quad grid); chains
  of different length (tapers) give graded triangles without hanging nodes.

Tags: ``segment_of_element`` (index of the segment each triangle belongs to), piezo elements,
and the electrode faces (z, r range, role "hot" / "ground") from the electrode convention of
:mod:`transducer.geometry`: the faces between consecutive rings alternate ground / hot,
ground at the rear face of the first ring; metal is ground, except a metal shim sandwiched
between two hot ring faces, which is part of the hot electrode.

Points are stored the skfem way, (2, N) with row 0 = r and row 1 = z.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_TOL = 1e-12


@dataclass(frozen=True)
class ElectrodeFace:
    """One electroded face of a ring: the line z = ``z`` for ``r_inner <= r <= r_outer``."""

    z: float
    r_inner: float
    r_outer: float
    role: str        # "hot" | "ground"


@dataclass(frozen=True)
class StackMesh:
    """The triangulated half-section with its tags."""

    p: np.ndarray                    # (2, N) points (r, z)
    t: np.ndarray                    # (3, M) triangles (counter-clockwise)
    segment_of_element: np.ndarray   # (M,) segment index
    segments: tuple
    electrodes: tuple[ElectrodeFace, ...]
    z_levels: np.ndarray             # all node levels (sorted)
    h: float

    @property
    def piezo_elements(self) -> np.ndarray:
        kinds = np.array([s.kind == "piezo" for s in self.segments])
        return np.nonzero(kinds[self.segment_of_element])[0]

    @property
    def z_min(self) -> float:
        return float(self.p[1].min())

    @property
    def z_max(self) -> float:
        return float(self.p[1].max())

    def skfem(self):
        """The :class:`skfem.MeshTri` of this mesh."""
        from skfem import MeshTri
        return MeshTri(self.p, self.t)

    def element_size_z(self) -> np.ndarray:
        """(n_segments,) largest slice thickness of each segment (m)."""
        out = np.zeros(len(self.segments))
        for i, s in enumerate(self.segments):
            lv = self.z_levels[(self.z_levels >= s.z0 - _TOL) & (self.z_levels <= s.z1 + _TOL)]
            out[i] = np.max(np.diff(lv)) if lv.size > 1 else s.z1 - s.z0
        return out


def _r_outer(seg, z: float) -> float:
    if hasattr(seg, "r_outer"):
        return float(seg.r_outer(z))
    return seg.r_outer0


def _graded(length: float, h: float, g: float, n_min: int = 1, *, left: bool = True,
            right: bool = True, growth: float = 1.5) -> np.ndarray:
    """Points in [0, 1] with size ~h in the bulk and g h at the graded end(s).

    Sizes grow geometrically (ratio ``growth``) from g h at an end up to h; the whole list is
    scaled to fit the length exactly. g = 1: uniform, ceil(length / h) pieces.
    """
    if g >= 1.0 or not (left or right):
        n = max(n_min, math.ceil(length / h - 1e-9))
        return np.linspace(0.0, 1.0, n + 1)
    ramp = []
    s = g * h
    while s < h:
        ramp.append(s)
        s *= growth
    ends = (1 if left else 0) + (1 if right else 0)
    bulk = length - ends * sum(ramp)
    if bulk < 0:                       # too short for full ramps: uniform at the small size
        n = max(n_min, math.ceil(length / (g * h * growth ** (len(ramp) / 2)) - 1e-9))
        return np.linspace(0.0, 1.0, n + 1)
    nb = max(0, math.ceil(bulk / h - 1e-9))
    sizes = (ramp if left else []) + [bulk / nb] * nb + (ramp[::-1] if right else [])
    sizes = np.array(sizes)
    if sizes.size < n_min:
        sizes = np.repeat(sizes / 2, 2) if sizes.size * 2 >= n_min else np.full(n_min, 1.0)
    t = np.concatenate([[0.0], np.cumsum(sizes)])
    return t / t[-1]


def check_segments(segments) -> None:
    """Refuse an empty, unordered, gapped or degenerate segment list (ValueError)."""
    if len(segments) == 0:
        raise ValueError("segments = (): empty stack; allowed: at least one segment")
    for i, s in enumerate(segments):
        if not (s.z1 > s.z0):
            raise ValueError(f"segments[{i}].z1 = {s.z1} m: not above z0 = {s.z0} m; "
                             "allowed: z1 > z0")
        r_min_out = min(s.r_outer0, s.r_outer1)
        if not (0.0 <= s.r_inner < r_min_out):
            raise ValueError(f"segments[{i}].r_inner = {s.r_inner} m: not in [0, outer radius "
                             f"{r_min_out} m); allowed: 0 <= r_inner < r_outer")
        if s.kind == "piezo" and s.poling not in (1, -1):
            raise ValueError(f"segments[{i}].poling = {s.poling}: allowed: +1 or -1")
        if i and abs(s.z0 - segments[i - 1].z1) > 1e-9:
            raise ValueError(f"segments[{i}].z0 = {s.z0} m: does not start where segment "
                             f"{i - 1} ends ({segments[i - 1].z1} m); allowed: contiguous "
                             "segments, rear to front")


def electrode_faces(segments) -> tuple[ElectrodeFace, ...]:
    """Electrode faces of the rings (convention of :mod:`transducer.geometry`).

    Ring j (0-based over the stack) has its rear face ground / front face hot for even j and
    the opposite for odd j. A hot face touching metal is allowed only if that metal is a shim
    sandwiched between two hot ring faces (then the shim is part of the hot electrode);
    otherwise the hot electrode would be shorted to the grounded metal: ValueError.
    """
    rings = [i for i, s in enumerate(segments) if s.kind == "piezo"]
    if not rings:
        raise ValueError("segments: no piezo ring; allowed: at least one piezo segment "
                         "(the FE needs an electroded ceramic)")
    faces: list[ElectrodeFace] = []
    role_of = {}
    for j, i in enumerate(rings):
        s = segments[i]
        rear, front = ("ground", "hot") if j % 2 == 0 else ("hot", "ground")
        for z, role in ((s.z0, rear), (s.z1, front)):
            key = round(z * 1e9)
            if key in role_of and role_of[key] != role:
                raise ValueError(f"segments[{i}] (piezo ring {j}): face at z = {z} m is both "
                                 "hot and ground; allowed: rings alternate hot/ground faces")
            role_of[key] = role
            faces.append(ElectrodeFace(float(z), s.r_inner, s.r_outer0, role))
    # a hot face touching metal: legal only for a shim between two hot faces
    for i, s in enumerate(segments):
        if s.kind != "metal":
            continue
        r0 = role_of.get(round(s.z0 * 1e9))
        r1 = role_of.get(round(s.z1 * 1e9))
        if "hot" in (r0, r1) and not (r0 == "hot" and r1 == "hot"):
            z = s.z0 if r0 == "hot" else s.z1
            raise ValueError(
                f"segments[{i}] ({s.material}, metal = ground) touches the hot electrode at "
                f"z = {z:.6g} m: the drive would be shorted (singular electrode set-up); "
                "allowed: an even number of rings between grounded metal parts, or a metal "
                "shim between two hot faces")
    if not any(f.role == "hot" for f in faces):
        raise ValueError("electrodes: no hot electrode; allowed: at least one ring face "
                         "that is not grounded")
    # dedupe shared faces, keep the widest radial extent
    uniq: dict[int, ElectrodeFace] = {}
    for f in faces:
        k = round(f.z * 1e9)
        if k in uniq:
            g = uniq[k]
            f = ElectrodeFace(f.z, min(f.r_inner, g.r_inner), max(f.r_outer, g.r_outer), f.role)
        uniq[k] = f
    return tuple(uniq[k] for k in sorted(uniq))


def _radial_nodes(breaks: np.ndarray, h: float, g: float) -> tuple[np.ndarray, np.ndarray]:
    """Global radial node list and, per node, the size of the piece below it."""
    nodes = [breaks[0]]
    width = [breaks[1] - breaks[0] if breaks.size > 1 else h]
    r_max = breaks[-1]
    for a, b in zip(breaks[:-1], breaks[1:]):
        t = _graded(b - a, h, g, left=a > 0.0, right=b < r_max)
        pts = a + (b - a) * t
        nodes.extend(pts[1:])
        width.extend(np.diff(pts))
    return np.array(nodes), np.array(width)


def build_mesh(segments, h: float, *, grading: float = 1.0, min_layer_elements: int = 1,
               radial_h: float | None = None, electrodes: bool = True) -> StackMesh:
    """Triangulate the stack half-section with target element size ``h`` (m).

    ``grading`` in (0, 1]: slice size at material interfaces relative to the mean (1 =
    uniform); ``min_layer_elements``: slices per segment at least; ``radial_h``: radial size
    (default ``h``); ``electrodes=False`` builds a purely elastic body (no electrode faces,
    used by the elastic oracles).
    """
    segments = tuple(segments)
    check_segments(segments)
    if not (h > 0 and math.isfinite(h)):
        raise ValueError(f"mesh_size = {h} m: allowed: > 0")
    if not (0.0 < grading <= 1.0):
        raise ValueError(f"grading = {grading}: allowed: 0 < grading <= 1")
    hr = h if radial_h is None else radial_h
    electrodes = electrode_faces(segments) if electrodes else ()

    # global radial breakpoints and node list
    br = sorted({0.0} | {s.r_inner for s in segments} | {s.r_outer0 for s in segments}
                | {s.r_outer1 for s in segments})
    breaks = np.array(_dedupe(br))
    rnodes, rwidth = _radial_nodes(breaks, hr, grading)

    # z-levels per segment
    seg_levels = []
    for s in segments:
        lv = _graded(s.z1 - s.z0, h, grading, min_layer_elements)
        seg_levels.append(s.z0 + (s.z1 - s.z0) * lv)

    pts: list[tuple[float, float]] = []
    index: dict[tuple[int, int], int] = {}

    def node(r: float, z: float) -> int:
        key = (round(z * 1e10), round(r * 1e10))
        k = index.get(key)
        if k is None:
            k = len(pts)
            index[key] = k
            pts.append((r, z))
        return k

    def chain(seg, z: float, at_end: bool) -> list[int]:
        ro = _r_outer(seg, z)
        ri = seg.r_inner
        if at_end or seg.profile == "uniform":
            sel = (rnodes >= ri - _TOL) & (rnodes <= ro + _TOL)
            rs = list(rnodes[sel])
            if abs(rs[-1] - ro) > 1e-9:
                rs.append(ro)
        else:
            sel = (rnodes >= ri - _TOL) & (rnodes < ro - 0.5 * rwidth)
            rs = list(rnodes[sel]) + [ro]
        return [node(r, z) for r in rs]

    tris: list[tuple[int, int, int]] = []
    tags: list[int] = []
    for iseg, (s, lv) in enumerate(zip(segments, seg_levels)):
        prev = chain(s, lv[0], True)
        for k in range(1, lv.size):
            cur = chain(s, lv[k], k == lv.size - 1)
            for tri in _strip(prev, cur, pts):
                tris.append(tri)
                tags.append(iseg)
            prev = cur

    p = np.ascontiguousarray(np.array(pts, dtype=float).T)
    t = np.ascontiguousarray(np.array(tris, dtype=np.int64).T)
    # counter-clockwise orientation
    a = p[:, t[1]] - p[:, t[0]]
    b = p[:, t[2]] - p[:, t[0]]
    neg = (a[0] * b[1] - a[1] * b[0]) < 0
    t[1, neg], t[2, neg] = t[2, neg].copy(), t[1, neg].copy()
    levels = np.unique(np.concatenate(seg_levels).round(12))
    return StackMesh(p=p, t=t, segment_of_element=np.array(tags, dtype=np.int64),
                     segments=segments, electrodes=electrodes, z_levels=levels, h=h)


def _dedupe(values, tol: float = 1e-9) -> list[float]:
    out: list[float] = []
    for v in sorted(values):
        if not out or v - out[-1] > tol:
            out.append(v)
    return out


def _strip(lower: list[int], upper: list[int], pts) -> list[tuple[int, int, int]]:
    """Advancing-front triangulation of the strip between two radial node chains."""
    i = j = 0
    n, m = len(lower) - 1, len(upper) - 1
    out = []
    while i < n or j < m:
        if j == m or (i < n and pts[lower[i + 1]][0] <= pts[upper[j + 1]][0] + 1e-12):
            out.append((lower[i], lower[i + 1], upper[j]))
            i += 1
        else:
            out.append((lower[i], upper[j + 1], upper[j]))
            j += 1
    return out
