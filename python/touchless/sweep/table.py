# SPDX-License-Identifier: BSD-3-Clause
"""Files of a sweep: the one atomic-write helper (:func:`atomic_write`, used by every
writer of tables, histories, summaries and figures in the package), and the sweep table
(:func:`write_table`, :func:`read_table`)."""

from __future__ import annotations

import contextlib
import os
import socket
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["atomic_write", "read_table", "remove_stale_temps", "write_table"]

#: Test hook: seconds to pause inside every atomic write, after the temporary file is
#: complete and before it replaces the target (lets a test kill a writer mid-write).
PAUSE_ENV = "TOUCHLESS_TEST_WRITE_PAUSE_S"
#: Execution log (a file path): the sweep runner appends "start <key> <pid>" and
#: "done <key> <pid>" per run, and atomic_write "write <name> <pid>" when it pauses.
EXEC_LOG_ENV = "TOUCHLESS_SWEEP_EXEC_LOG"


def log_event(text: str) -> None:
    """Appends one line to the execution log of ``TOUCHLESS_SWEEP_EXEC_LOG`` (if set)."""
    path = os.environ.get(EXEC_LOG_ENV)
    if not path:
        return
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, f"{text} {os.getpid()}\n".encode())
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _temp_prefix(path: Path, pid: int | None = None) -> str:
    return f".{path.name}.{socket.gethostname()}.{os.getpid() if pid is None else pid}."


def atomic_write(path: str | os.PathLike[str], write: Callable[[Path], Any]) -> Path:
    """Writes ``path`` atomically: ``write(tmp)`` fills a temporary file in the same
    directory (named after this host and process, so :func:`remove_stale_temps` can tell a
    killed writer's leftovers), which is fsynced and then ``os.replace``d onto path.
    Readers see the old file or the new one, never a partial one; the temporary file is
    removed on any error. Returns path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{_temp_prefix(path)}{uuid.uuid4().hex[:12]}.tmp")
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        pause = float(os.environ.get(PAUSE_ENV, "0") or 0)
        if pause > 0:
            log_event(f"write {path.name}")
            time.sleep(pause)
        os.replace(tmp, path)
        with contextlib.suppress(OSError):  # the rename itself durable (POSIX)
            dfd = os.open(path.parent, os.O_RDONLY)
            try:
                os.fsync(dfd)
            finally:
                os.close(dfd)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
    return path


def _format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix in (".parquet", ".pq"):
        return "parquet"
    if suffix == ".csv":
        return "csv"
    raise ValueError(f"out = {str(path)!r}: expected a .parquet, .pq or .csv file")


def remove_stale_temps(path: str | os.PathLike[str]) -> list[Path]:
    """Removes the temporary files that writers of the table ``path`` on this host left
    behind when they were killed mid-write (their process no longer exists)."""
    path = Path(path)
    removed: list[Path] = []
    if not path.parent.is_dir():
        return removed
    head = f".{path.name}.{socket.gethostname()}."
    for p in path.parent.glob(f".{path.name}.*.tmp"):
        if not p.name.startswith(head):
            continue
        pid_text = p.name[len(head) :].split(".", 1)[0]
        if not pid_text.isdigit():
            continue
        try:
            os.kill(int(pid_text), 0)
            continue  # its writer is alive
        except ProcessLookupError:
            pass
        except PermissionError:
            continue
        with contextlib.suppress(FileNotFoundError):
            p.unlink()
            removed.append(p)
    return removed


def write_table(df: pd.DataFrame, path: str | os.PathLike[str]) -> Path:
    """Writes df atomically (:func:`atomic_write`: readers see the old or the new table,
    never a partial one). Parquet (pyarrow) or CSV by extension."""
    path = Path(path)
    fmt = _format(path)

    def write(tmp: Path) -> None:
        with tmp.open("wb") as f:
            if fmt == "parquet":
                df.to_parquet(f, engine="pyarrow", index=False)
            else:
                f.write(df.to_csv(index=False).encode())

    return atomic_write(path, write)


def read_table(path: str | os.PathLike[str]) -> pd.DataFrame:
    """Reads a sweep table written by :func:`sweep` (Parquet or CSV by extension)."""
    import pandas as pd

    path = Path(path)
    if _format(path) == "parquet":
        df = pd.read_parquet(path, engine="pyarrow")
    else:
        df = pd.read_csv(path, dtype={"key": str, "error": str, "history": str, "name": str})
    for col in ("error", "history"):
        if col in df.columns:
            df[col] = df[col].fillna("").astype(str)
    return df


#: Columns placed last in the table, in this order.
_TRAILING = ("wall_s", "started_unix", "worker", "history", "params_json", "scenario_json", "touchless_version")


def _frame(rows: Sequence[Mapping[str, Any]]) -> pd.DataFrame:
    import pandas as pd

    df = pd.DataFrame(list(rows))
    df = df[[c for c in df.columns if c not in _TRAILING] + [c for c in _TRAILING if c in df.columns]]
    for col in df.columns:
        if col == "completed" or col.startswith("reached_"):
            df[col] = df[col].fillna(False).astype(bool)
    if "switches" in df.columns:
        df["switches"] = df["switches"].astype("Int64")
    for col in ("error", "history"):
        if col in df.columns:
            df[col] = df[col].fillna("").astype(str)
    return df
