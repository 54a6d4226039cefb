"""Per-vertex and per-face tables the compute passes read at a per-invocation index,
held in 2-d textures and read with ``textureLoad``.

Mesa 22.3's llvmpipe compiles each storage-buffer load into a loop over the SIMD
group's lanes that inserts each lane's value into a vector through the stack (a
store-forwarding stall per lane and component, slowest on AMD Zen), whereas a texel
fetch is computed for the whole group at once: reading a vertex's four words from a
texture costs about a tenth of reading them from a storage buffer
(``scripts/llvmpipe_costs.py``; docs/performance.md, "What llvmpipe charges").

Entry ``i`` of a table is texel ``(i % ROW, i // ROW)`` of a texture ``ROW`` texels
wide (``compute/common.wgsl`` ``texel_at``). A table a pass writes (the snapped
vertices) is written to its storage buffer and copied into the texture before the
passes that read it (:meth:`TexelTable.copy`).
"""

from __future__ import annotations

import numpy as np
import wgpu

from ...gpu.resources import Resources

#: log2 of the texels in a row; mirrors compute/common.wgsl TEXEL_ROW_BITS.
ROW_BITS = 12
ROW = 1 << ROW_BITS

#: Texture format -> (bytes per texel, numpy dtype of a component, components).
FORMATS = {
    "rgba32uint": (16, np.uint32, 4),
    "r32sint": (4, np.int32, 1),
    "rg32uint": (8, np.uint32, 2),
    "rgba32float": (16, np.float32, 4),
}


def rows(n: int) -> int:
    """Rows of a table of ``n`` entries (at least one)."""
    return max(1, -(-int(n) // ROW))


def host_rows(n: int, fmt: str) -> np.ndarray:
    """Zeroed host rows for a table of ``n`` entries of ``fmt``: [whole rows' texels,
    components] of the format's dtype, what :meth:`TexelTable.write` uploads as it
    is (fill the first ``n``; the rest of the last row stays zero)."""
    _, dtype, comps = FORMATS[fmt]
    return np.zeros((rows(n) * ROW, comps), dtype)


class TexelTable:
    """``n`` entries of one texel each, in a texture of format ``fmt`` ``ROW`` texels
    wide (``view``: what a bind group binds), optionally filled from a storage buffer
    of the same texels (``source``) by :meth:`copy`."""

    def __init__(self, res: Resources, n: int, fmt: str, label: str, source=None):
        self.n, self.fmt, self.source = int(n), fmt, source
        self.texel_bytes = FORMATS[fmt][0]
        self.capacity_rows = rows(n)  # the texture's rows (refit may lower n)
        usage = wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST
        self.texture = res.texture(label, (ROW, self.capacity_rows), fmt, usage)
        self.view = self.texture.create_view()

    @property
    def rows(self) -> int:
        """Rows its ``n`` entries take (what :meth:`write` uploads)."""
        return rows(self.n)

    def refit(self, n: int, fmt: str, source=None, slack: int = 4) -> bool:
        """Hold ``n`` entries of ``fmt`` from now on, in the texture there is (a
        kept renderer's next mesh: no texture, view or bind group made): True where
        it is of that format and source and has the rows, at most ``slack`` times
        those needed (or 16), so that a large mesh's textures are not kept for small
        ones; else False, nothing changed. The shaders read entries below ``n``
        only (a chunk's counts, in its parameters), so the rows beyond are never
        read."""
        need = rows(n)
        if not (
            fmt == self.fmt
            and source is self.source
            and need <= self.capacity_rows <= max(slack * need, 16)
        ):
            return False
        self.n = int(n)
        return True

    @property
    def size(self) -> int:
        """Bytes of its entries (at least one), as a storage buffer of them would
        have."""
        return self.texel_bytes * max(self.n, 1)

    def write(self, queue, data: np.ndarray) -> None:
        """Upload ``data`` ([>= n, components] or [>= n], the format's dtype): entry
        i into texel i (the rows the entries take: :attr:`rows`)."""
        size, dtype, comps = FORMATS[self.fmt]
        a = np.asarray(data)
        if not (
            a.shape == (self.rows * ROW, comps)
            and a.dtype == dtype
            and a.flags.c_contiguous
        ):  # else already the texture's rows (host_rows), uploaded as they are
            a = host_rows(self.n, self.fmt)
            a[: self.n] = np.asarray(data, dtype).reshape(-1, comps)[: self.n]
        queue.write_texture(
            {"texture": self.texture},
            a,
            {"bytes_per_row": size * ROW, "rows_per_image": self.rows},
            (ROW, self.rows, 1),
        )

    def copy(self, encoder) -> None:
        """Record the copy of ``source`` (the table's n texels, packed) into the
        texture: the full rows, then the last, partial one (the buffer holds n texels,
        not whole rows, so that it stays within the storage-binding limit)."""
        full, rest = divmod(self.n, ROW)
        row = self.texel_bytes * ROW
        if full:
            encoder.copy_buffer_to_texture(
                {"buffer": self.source, "offset": 0, "bytes_per_row": row,
                 "rows_per_image": full},
                {"texture": self.texture},
                (ROW, full, 1),
            )  # fmt: skip
        if rest:
            encoder.copy_buffer_to_texture(
                {"buffer": self.source, "offset": full * row, "bytes_per_row": row,
                 "rows_per_image": 1},
                {"texture": self.texture, "origin": (0, full, 0)},
                (rest, 1, 1),
            )  # fmt: skip
