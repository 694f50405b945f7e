"""Image formats of the figure files (``--format``); light: no matplotlib import."""

from __future__ import annotations

from enum import StrEnum


class FigureFormat(StrEnum):
    """Image format of the figure files: the file suffix and matplotlib's ``savefig``
    format."""

    PNG = "png"
    SVG = "svg"
