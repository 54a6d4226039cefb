"""Meshes larger than one storage binding: how the compute backend splits them.

Every per-face and per-vertex buffer must fit the device's
``max-storage-buffer-binding-size``. A mesh that does not fit is split into chunks of
consecutive faces, each with its own copy of the vertices it uses (re-indexed) and its
own screen triangles, lists, counters and indirect arguments; every chunk rasterizes
into the one visibility buffer with global keys, so ties still go to the lowest face.
"""

from __future__ import annotations

from ...gpu.device import Gpu
from .bindings import SLOT_BYTES, VERTEX_BYTES


def binding_limit(gpu: Gpu) -> int:
    """The device's ``max-storage-buffer-binding-size`` in bytes (as ``gpu.limits``
    reports it; :meth:`~gpu_shading.gpu.device.Gpu.with_limits` lowers it for tests)."""
    return int(gpu.limits.get("max-storage-buffer-binding-size", 1 << 27))


def faces_per_chunk(limit: int) -> int:
    """The most faces one chunk takes: its screen triangles (SLOT_BYTES each) with a
    sixteenth of the slots left for clipped fans fit one storage binding of ``limit``
    bytes; its vertices (at most three per face) then fit too."""
    return max(1, (limit // SLOT_BYTES) * 15 // 16)


def plan_chunks(
    n_faces: int, n_vertices: int, limit: int
) -> tuple[list[tuple[int, int]], bool]:
    """How the compute backend splits a mesh for a storage-binding limit of ``limit``
    bytes: face ranges ``[start, stop)`` of near-equal size, and whether each chunk
    gets its own vertices (re-indexed, so that its per-vertex buffers fit too). A
    mesh that fits is one chunk with all its vertices: ``([(0, n_faces)], False)``."""
    k = faces_per_chunk(limit)
    if n_faces <= k and VERTEX_BYTES * max(n_vertices, 1) <= limit:
        return [(0, n_faces)], False
    n = max(1, -(-n_faces // k))
    bounds = [i * n_faces // n for i in range(n + 1)]
    return list(zip(bounds[:-1], bounds[1:], strict=True)), True


class Chunk:
    """Faces ``[face_base, face_base + n_faces)`` of the mesh (or slots of given
    triangles, :mod:`gpu_shading.testing`) with the buffers the geometry passes bind
    for them, each within the storage-binding limit.

    ``vertex_ids``: the global index of each of the chunk's vertices, which its faces
    index locally (None: all vertices in order, an unsplit mesh)."""

    def __init__(self, face_base: int, n_faces: int, vertex_ids, n_vertices: int):
        self.face_base, self.n_faces = face_base, n_faces
        self.vertex_ids, self.n_vertices = vertex_ids, n_vertices
        # Clipped-fan slots, tile items, large-list entries and records (raster.py
        # RasterStage.ensure).
        self.clip_capacity = self.item_capacity = 0
        self.large_capacity = self.record_capacity = 0
        self.clip_bary = self.large = None
        self.bg0 = None
        # What its bind groups bind: {name: (binding/resource ids, resources)}
        # (raster.Spare hands a group to a successor binding the same).
        self.bound: dict[str, tuple] = {}

    @property
    def face_range(self) -> slice:
        return slice(self.face_base, self.face_base + self.n_faces)
