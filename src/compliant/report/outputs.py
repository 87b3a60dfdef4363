"""Writing a run's files so that a failure never leaves a half-written or clobbered file."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..scenarios import Case

__all__ = ["RUN_OUTPUTS", "claim", "prepare_out", "write_atomic", "write_cases", "write_json"]

#: What a run writes into its folder (globs): what a new run there removes first.
RUN_OUTPUTS = (
    "timeseries.csv",
    "summary.json",
    "figure*.png",
    "proximity*.png",
    "run*.mcap",
    "run*.rrd",
)
#: A folder holds one kind of output: a run's is known by its time series, a
#: campaign's by its results or chunks.
_MARKS = {
    "run": ("timeseries.csv",),
    "campaign": ("results.parquet", "chunks"),
    "load": ("load.json",),
}


def prepare_out(out: str | Path, option: str = "--out", *, create: bool = True) -> Path:
    """The output folder, created unless ``create`` is false (``ValueError`` naming
    ``option`` if the path is empty, or exists and is not a folder)."""
    if not str(out).strip():
        raise ValueError(f"{option}: give a folder (an empty path is the current one)")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{option} {str(out)!r} exists and is not a directory")
    if create:
        out.mkdir(parents=True, exist_ok=True)
    return out


def claim(out: Path, kind: str, *, now: bool = True) -> Path:
    """``out`` for a new ``kind`` of output ("run", "campaign" or "load"): a folder that holds
    another kind's is refused (nothing of it is touched). ``now`` (once the output is
    computed): the folder is made if missing, and an earlier run's files that the new one
    may not rewrite (a figure, a run.mcap) are removed, so that it never mixes two runs;
    a campaign keeps its chunks (it resumes from them). ``now=False``: the refusal
    alone, before the work."""
    folder = prepare_out(out, create=now)
    for other, marks in _MARKS.items():
        if other != kind and any((folder / m).exists() for m in marks):
            raise ValueError(
                f"--out {str(folder)!r} holds a {other}'s outputs: give another folder"
            )
    if now and kind == "run":
        for pattern in RUN_OUTPUTS:
            for old in folder.glob(pattern):
                if old.is_file():
                    old.unlink()
    return folder


def write_atomic(path: Path, write: Callable[[Path], Any], *, suffix: str | None = None) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it into place.

    The temporary name ends in ``suffix`` (default: ``path``'s, which matplotlib reads the
    format from); it starts with a dot, so no glob of ``path``'s kind takes it.
    """
    end = path.suffix if suffix is None else suffix
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=end)
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~_umask())  # as an ordinary new file, not mkstemp's 0600
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_json(path: Path, data: Any) -> Path:
    """``data`` as indented JSON (atomically)."""
    return write_atomic(path, lambda tmp: tmp.write_text(json.dumps(data, indent=2) + "\n"))


def write_cases(out: Path, cases: list[Case], sweep_key: str | None) -> Path:
    """``timeseries.csv``: one run, or a sweep in long form with the swept key first."""

    def write(tmp: Path) -> None:
        if sweep_key is None:
            cases[0].result.to_csv(tmp)
            return
        with open(tmp, "w", newline="") as f:
            for i, case in enumerate(cases):
                part = tmp.with_name(tmp.name + f".{i}")
                case.result.to_csv(part, extra={sweep_key: case.value})
                lines = part.read_text().splitlines(keepends=True)
                part.unlink()
                f.writelines(lines if i == 0 else lines[1:])

    return write_atomic(out / "timeseries.csv", write)
