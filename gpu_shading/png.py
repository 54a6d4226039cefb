"""8-bit RGB PNG files written with the standard library alone (zlib and struct):
what the command line and batches save their images with."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

#: zlib's level for the image data: level 2 deflates a rendered image 3.7x as fast
#: as zlib's default 6, the file a third larger (61 renders: 256 x 256 thumbnails
#: and a 1024 x 1024 frame, 0.76 against 2.86 ms an image, 15.0 against 11.2 kB;
#: the 1024 x 1024 frame of a scan alone 70-73 -> 19-20 ms, 310 -> 371 kB). The
#: pixels are the same at every level. PNG's row filters (Sub, Up) made these
#: images larger at levels 2 and 6.
LEVEL = 2


def write_png(path: Path, image: np.ndarray) -> None:
    """An 8-bit RGB PNG of ``image`` (uint8 [H, W, 3]) with the standard library
    alone: imageio's plugin look-up and PIL's import are a tenth of a cold start
    (docs/performance.md, "Figures behind the code"). One IDAT of filter-0 rows,
    deflated (PNG spec, ISO/IEC 15948)."""
    img = np.ascontiguousarray(image, np.uint8)
    h, w = img.shape[:2]
    rows = np.zeros((h, 1 + 3 * w), np.uint8)  # filter byte 0 (None) per row
    rows[:, 1:] = img.reshape(h, 3 * w)

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)  # 8-bit RGB
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", header))
        f.write(chunk(b"IDAT", zlib.compress(rows.tobytes(), LEVEL)))
        f.write(chunk(b"IEND", b""))


__all__ = ["write_png"]
