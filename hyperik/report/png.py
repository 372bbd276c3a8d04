"""PNG files of the report's pictures, kept under ``MAX_PNG_BYTES``: a picture too large in full colour gets
a palette of 256 colours (no dithering: white stays white), then is scaled down."""

from __future__ import annotations

import io

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from hyperik.atomic import atomic_write_bytes

DPI = 110
MAX_PNG_BYTES = 300_000
MIN_SCALE = 0.35  # the smallest a picture is scaled down to fit MAX_PNG_BYTES


def figure(width_in: float, height_in: float, dpi: float = DPI) -> Figure:
    """An empty figure on the Agg canvas (pyplot is never used: no global state, no window)."""
    fig = Figure(figsize=(width_in, height_in), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def rendered(fig: Figure) -> np.ndarray:
    """The pixels (H, W, 3) uint8 of ``fig`` drawn at its own dpi."""
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def encode_png(rgb: np.ndarray, max_bytes: int = MAX_PNG_BYTES) -> bytes:
    """``rgb`` (H, W, 3) uint8 as PNG bytes, at most ``max_bytes`` where a palette or a size down to
    ``MIN_SCALE`` gets there."""
    image = Image.fromarray(np.ascontiguousarray(rgb, dtype=np.uint8), "RGB")
    data = _png(image)
    scale = 1.0
    while len(data) > max_bytes:
        small = image if scale == 1.0 else image.resize(
            (max(1, round(image.width * scale)), max(1, round(image.height * scale))), Image.Resampling.LANCZOS)
        # zlib's default level: Pillow's optimize=True made a palette picture 5-10% smaller at 8x the time
        # (joints.png of the thread mission 0.12 s against 0.014 s)
        data = _png(small.quantize(colors=256, method=Image.Quantize.MAXCOVERAGE, dither=Image.Dither.NONE))
        if scale <= MIN_SCALE:
            break
        scale *= 0.85
    return data


def _png(image: Image.Image) -> bytes:
    out = io.BytesIO()
    image.save(out, format="PNG")
    return out.getvalue()


def png_bytes(fig: Figure, max_bytes: int = MAX_PNG_BYTES) -> bytes:
    return encode_png(rendered(fig), max_bytes)


def save_png(fig: Figure, path, max_bytes: int = MAX_PNG_BYTES) -> bytes:
    data = png_bytes(fig, max_bytes)
    atomic_write_bytes(path, data)
    return data
