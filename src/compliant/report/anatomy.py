"""What a figure shows, in words and numbers, kept inside the PNG it is written to.

Every figure the project writes carries, as a PNG text chunk (``compliant:figure``), its
anatomy: per axes its title, labels, scales, legend, and per curve its label, its number
of points and the range of its data. A test compares a figure made again with the one in
docs/img by that anatomy: a missing curve, a wrong axis label, a curve whose data moved
by more than a thousandth of its axes' span are differences; a font rasterised another
way, which moves pixels and nothing else, is not.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["KEY", "anatomy", "differences", "read", "save"]

#: The PNG text chunk that holds a figure's anatomy.
KEY = "compliant:figure"


def _range(values: Any) -> list[float] | None:
    """The finite data's ``[min, max]``; None for none, or for names (a categorical axis:
    its ticks, the labels, say what it shows)."""
    try:
        data = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        return None
    data = data[np.isfinite(data)]
    return [float(data.min()), float(data.max())] if data.size else None


def anatomy(fig: Any) -> dict[str, Any]:
    """The anatomy of a matplotlib figure (module docstring)."""
    suptitle = getattr(fig, "_suptitle", None)
    axes = []
    for ax in fig.axes:
        legend = ax.get_legend()
        lines = [
            {
                "label": line.get_label(),
                "points": len(np.atleast_1d(line.get_xdata())),
                "x": _range(line.get_xdata()),
                "y": _range(line.get_ydata()),
            }
            for line in ax.get_lines()
            if line.get_visible()
        ]
        markers = [
            {"points": len(c.get_offsets()), "xy": _range(c.get_offsets())}
            for c in ax.collections
            if c.get_visible() and hasattr(c, "get_offsets") and len(c.get_offsets())
        ]
        axes.append(
            {
                "title": ax.get_title(),
                "xlabel": ax.get_xlabel(),
                "ylabel": ax.get_ylabel(),
                "xscale": ax.get_xscale(),
                "yscale": ax.get_yscale(),
                "xlim": [float(v) for v in ax.get_xlim()],
                "ylim": [float(v) for v in ax.get_ylim()],
                "legend": [] if legend is None else [t.get_text() for t in legend.get_texts()],
                "lines": lines,
                "markers": markers,
            }
        )
    return {"suptitle": "" if suptitle is None else suptitle.get_text(), "axes": axes}


def save(fig: Any, path: str | Path, **kwargs: Any) -> Path:
    """``fig.savefig(path, **kwargs)`` with the figure's anatomy in the PNG."""
    metadata = {"Software": None, KEY: json.dumps(anatomy(fig), allow_nan=False)}
    fig.savefig(path, metadata=metadata, **kwargs)
    return Path(path)


def read(path: str | Path) -> dict[str, Any] | None:
    """The anatomy a PNG carries, or None if it carries none."""
    from PIL import Image

    with Image.open(path) as image:
        text = getattr(image, "text", {}).get(KEY)
    return None if text is None else json.loads(text)


def _close(a: list[float] | None, b: list[float] | None, span: float) -> bool:
    if a is None or b is None:
        return a == b
    return len(a) == len(b) and all(
        math.isclose(u, v, rel_tol=1e-6, abs_tol=1e-3 * span) for u, v in zip(a, b, strict=True)
    )


def differences(made: dict[str, Any], stored: dict[str, Any]) -> list[str]:
    """What differs between two anatomies, in words (empty: the same figure)."""
    out = []
    if made["suptitle"] != stored["suptitle"]:
        out.append(f"suptitle {made['suptitle']!r} != {stored['suptitle']!r}")
    if len(made["axes"]) != len(stored["axes"]):
        return [*out, f"{len(made['axes'])} axes != {len(stored['axes'])}"]
    for i, (a, b) in enumerate(zip(made["axes"], stored["axes"], strict=True)):
        where = f"axes {i} ({b['title'] or b['ylabel']!r})"
        for key in ("title", "xlabel", "ylabel", "xscale", "yscale", "legend"):
            if a[key] != b[key]:
                out.append(f"{where}: {key} {a[key]!r} != {b[key]!r}")
        spans = [abs(b["xlim"][1] - b["xlim"][0]), abs(b["ylim"][1] - b["ylim"][0])]
        for key, span in (("xlim", spans[0]), ("ylim", spans[1])):
            if not _close(a[key], b[key], span):
                out.append(f"{where}: {key} {a[key]} != {b[key]}")
        for kind in ("lines", "markers"):
            if len(a[kind]) != len(b[kind]):
                out.append(f"{where}: {len(a[kind])} {kind} != {len(b[kind])}")
                continue
            for j, (u, v) in enumerate(zip(a[kind], b[kind], strict=True)):
                if u.get("label") != v.get("label") or u["points"] != v["points"]:
                    out.append(f"{where}: {kind} {j} {u.get('label')!r} differs")
                    continue
                axes_spans = {"x": spans[0], "y": spans[1], "xy": max(spans)}
                for key, span in axes_spans.items():
                    if key in v and not _close(u[key], v[key], span):
                        out.append(f"{where}: {kind} {j} {v.get('label')!r}: {key} moved")
    return out
