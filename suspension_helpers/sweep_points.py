"""A sweep's points, stored one file each (``OUTPUT_DIR/points/<key>.json``), so that a sweep
resumes: a stored ``ok`` point is never computed again, a failed one is retried.

The key (:func:`point_key`) hashes what the point computes, its parameters (defaults filled
in) and the code version (:func:`code_version`). :func:`compute_point` is what a worker runs
for one point; it stores the point itself when the output folder is on its file system.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import secrets
import socket
import subprocess
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy
import scipy

from suspension_helpers.engine import INTERRUPTED, one_line, utc_now
from suspension_helpers.ga import OPTIMISER_TIME
from suspension_helpers.problems import Target

PACKAGE_DIR = Path(__file__).resolve().parent
POINTS_DIR = "points"


def code_version() -> str:
    """A hash of what a GA point's result depends on besides its parameters: the package's
    source files, the vehicle table, and numpy's and scipy's versions."""
    digest = hashlib.sha256()
    files = sorted(PACKAGE_DIR.glob("*.py")) + [PACKAGE_DIR.parent / "data" / "vehicle_parameters.csv"]
    for path in files:
        if path.is_file():
            digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    digest.update(f"numpy {numpy.__version__} scipy {scipy.__version__}".encode())
    return digest.hexdigest()[:16]


def git_describe() -> str | None:
    """``git describe --always --dirty`` of the package's repository, if there is one."""
    try:
        done = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=PACKAGE_DIR,
                              capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() or None if done.returncode == 0 else None


def point_key(target: Target, values: Mapping[str, Any], code: str) -> str:
    """The name a point is stored under: a hash of its target, parameters and code version."""
    text = json.dumps({"target": target.identity(), "parameters": values, "code": code},
                      sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def read_point(path: Path) -> dict[str, Any] | None:
    """A stored point, or None if there is none (or it is unreadable: computed again)."""
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and record.get("status") in ("ok", "failed") else None


def write_point(path: Path, record: Mapping[str, Any]) -> None:
    """Store a point whole (through a temporary file)."""
    temporary = path.with_name(f".{path.name}.{secrets.token_hex(4)}.writing")
    temporary.write_text(json.dumps(record, indent=1, default=_json_default) + "\n",
                         encoding="utf-8")
    os.replace(temporary, path)


def _json_default(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    return str(value)


def compute_point(target: Target, values: dict[str, Any], key: str, out_dir: Path, code: str,
                   git: str | None = None, stop: str | None = None) -> dict[str, Any]:
    """Compute one point in a worker and return its record; stored there too when the
    output folder is on this worker's file system. A point stored ok already (its worker
    died after finishing it, and dask runs it again) is returned as stored."""
    path = out_dir / POINTS_DIR / f"{key}.json"
    if path.parent.is_dir():
        stored = read_point(path)
        if stored is not None and stored["status"] == "ok":
            return stored
    record: dict[str, Any] = {"key": key, "target": target.identity(), "parameters": values,
                              "code_version": code, "git": git, "host": socket.gethostname(),
                              "pid": os.getpid()}
    start, spent = time.perf_counter(), OPTIMISER_TIME["seconds"]
    try:
        mine = _worker_code_version()
        if mine != code:
            raise RuntimeError(f"this worker runs code version {mine}, the sweep {code}: "
                               "install the same suspension_helpers on every worker")
        result = target.solve(values, out_dir, key, stop)
        record.update(status=result.pop("status", "ok"), error=result.pop("error", None), result=result)
    except KeyboardInterrupt:
        record.update(status="interrupted", error=INTERRUPTED, result={})
    except Exception as exc:  # noqa: BLE001 - a failed point is reported, the others go on
        record.update(status="failed", error=f"{type(exc).__name__}: {one_line(exc)}", result={})
    record["seconds"] = time.perf_counter() - start
    record["optimiser_seconds"] = OPTIMISER_TIME["seconds"] - spent
    record["finished"] = utc_now()
    if record["status"] in ("ok", "failed") and path.parent.is_dir():
        with contextlib.suppress(OSError):
            write_point(path, record)
    return record


_CODE_VERSION: list[str] = []


def _worker_code_version() -> str:
    """:func:`code_version` as it was when this process first computed a point (the code it
    has loaded, not what may have been edited on disk since)."""
    if not _CODE_VERSION:
        _CODE_VERSION.append(code_version())
    return _CODE_VERSION[0]
