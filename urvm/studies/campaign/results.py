"""Campaign results on disk: the part file of each finished run and the table of all runs.

* ``out_dir/parts/<run_id>.json`` -- one finished run (written then renamed, so a part is
  complete or absent); the runner reads them to resume (:func:`read_part`), and a part
  that is not a valid record of its run (:func:`check_part`) is computed again;
* ``out_dir/results.parquet`` -- one row per run (:func:`assemble_table`,
  :func:`write_table`), the campaign and the column lists in its metadata
  (:func:`read_results`).

The runner (:mod:`urvm.studies.campaign.runner`) writes them, the report
(:mod:`urvm.studies.campaign.report`) reads them; neither imports the other.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import uuid
from pathlib import Path

import urvm
from urvm.errors import UrvmError
from urvm.studies.campaign.spec import Campaign, RunSpec, campaign_to_dict, yaml_value
from urvm.studies.output import jsonable, write_json

__all__ = ["BadPart", "FolderInUse", "ID_COLUMNS", "LOCK_FILE", "STATUS_COLUMNS", "TABLE_SCHEMA", "assemble_table",
           "check_part", "flatten_metrics", "lock_folder", "parts_dir", "read_part", "read_results", "write_part", "write_table"]

#: Identifier of the layout of ``results.parquet`` (docs/campaigns.md), stored in its metadata.
TABLE_SCHEMA = "urvm.campaign/1"

#: Columns every row has, before the varied parameters and the metrics.
ID_COLUMNS = ("index", "run_id", "sample", "grid_index", "controller")
#: Columns after the metrics.
STATUS_COLUMNS = ("status", "error", "wall_s", "design_key", "design_s", "worker", "warnings", "overrides", "engine",
                  "engine_used")

_AXES = ("x", "y", "z")


# ------------------------------------------------------------------------------ metrics
def flatten_metrics(metrics: dict, prefix: str = "") -> dict:
    """``run_metrics`` as flat columns: nested keys joined by ``.``, 3-vectors as ``.x .y .z``.

    >>> flatten_metrics({"position_error": {"area_m_s": 1.0}, "position_axis_peak_m": [1, 2, 3]})
    {'position_error.area_m_s': 1.0, 'position_axis_peak_m.x': 1.0, 'position_axis_peak_m.y': 2.0, 'position_axis_peak_m.z': 3.0}
    """
    out = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten_metrics(value, f"{name}."))
        elif isinstance(value, (list, tuple)):
            labels = _AXES if len(value) == 3 else [str(i) for i in range(len(value))]
            for label, v in zip(labels, value):
                out[f"{name}.{label}"] = _float(v)
        elif isinstance(value, bool):
            out[name] = value
        elif isinstance(value, (int, float)) or value is None:
            out[name] = _float(value) if not isinstance(value, int) else int(value)
        else:
            out[name] = str(value)
    return out


def _float(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


# ------------------------------------------------------------------------------ rows and parts
def _param_value(value):
    if isinstance(value, bool) or isinstance(value, (int, float, str)):
        return value
    return yaml_value(value)


def _row(run: RunSpec, fragment: dict) -> dict:
    """The table row of a run from its spec (identity, parameters) and its task's fragment."""
    row = {"index": run.index, "run_id": run.run_id, "sample": run.sample, "grid_index": run.grid_index,
           "controller": run.controller}
    row.update({key: _param_value(v) for key, v in run.params.items()})
    metrics = fragment.get("metrics")
    if metrics:
        row.update(flatten_metrics(metrics))
    hinf = fragment.get("hinf")
    if hinf:
        row["hinf.gamma"] = _float(hinf.get("gamma"))
        row["hinf.order"] = _float(hinf.get("order"))
    row.update(status=fragment.get("status", "failed"), error=fragment.get("error") or "",
               wall_s=_float(fragment.get("wall_s")), design_key=fragment.get("design_key") or "",
               design_s=_float(fragment.get("design_s")),
               worker=fragment.get("worker") or "", warnings="\n".join(fragment.get("warnings") or ()),
               overrides=json.dumps(list(run.overrides)), engine=_engine(fragment),
               engine_used=fragment.get("engine_used") or "")
    return row


def _engine(fragment: dict) -> str:
    """The engine a run was computed for; a part written before the choice existed: ``python``;
    a run not computed (lost by the cluster, not run): empty."""
    if "engine" in fragment:
        return fragment["engine"] or ""
    return "python" if "schema" in fragment else ""


#: The lock file of a campaign folder (``out_dir/.urvm-campaign.lock``), held while a campaign writes there.
LOCK_FILE = ".urvm-campaign.lock"


class FolderInUse(UrvmError):
    """Another campaign holds the output folder (its ``folder`` and the holder's ``pid``)."""

    def __init__(self, folder: Path, pid: int | None):
        self.folder, self.pid = Path(folder), pid
        holder = f"process {pid}" if pid is not None else "another process"
        super().__init__(f"folder {folder}: in use by another campaign ({holder} holds {folder / LOCK_FILE}); "
                         "wait for it to finish or choose another --out")


@contextlib.contextmanager
def lock_folder(out_dir: Path):
    """Hold the campaign folder ``out_dir`` for this process for the duration of the block.

    An exclusive ``fcntl.flock`` on ``out_dir/.urvm-campaign.lock``, which then holds this
    process's pid. The kernel releases it when the process ends, however it ends, so a killed
    campaign leaves no stale lock; a file left behind is only a name.

    Raises
    ------
    FolderInUse
        At once (no waiting) if another process holds it, naming the folder and its pid.
    """
    import fcntl

    path = Path(out_dir) / LOCK_FILE
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise FolderInUse(Path(out_dir), _lock_holder(fd)) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield path
    finally:
        os.close(fd)  # releases the lock


def _lock_holder(fd: int) -> int | None:
    with contextlib.suppress(OSError, ValueError):
        return int(os.pread(fd, 32, 0).decode().split()[0])
    return None


def parts_dir(out_dir: Path) -> Path:
    """The folder of a campaign's part files, ``out_dir/parts``."""
    return Path(out_dir) / "parts"


def write_part(out_dir: Path, fragment: dict) -> None:
    """Store a finished run at once (written then renamed, so a part is complete or absent)."""
    parts = parts_dir(out_dir)
    parts.mkdir(parents=True, exist_ok=True)
    write_json(parts / f"{fragment['run_id']}.json",
               {"schema": TABLE_SCHEMA, "urvm_version": urvm.__version__, **fragment},
               indent=None, newline=False, atomic=True)


def read_part(out_dir: Path, run_id: str) -> dict | None:
    """The stored fragment of run ``run_id``, or None (absent: run it).

    Raises
    ------
    BadPart
        The file is there but is not a whole, valid part of this run (:func:`check_part`):
        it is computed again, never trusted.
    """
    path = parts_dir(out_dir) / f"{run_id}.json"
    try:
        text = path.read_text()
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as exc:
        raise BadPart(path, f"unreadable ({type(exc).__name__}: {exc})") from None
    try:
        part = json.loads(text)
    except ValueError as exc:
        raise BadPart(path, f"not valid JSON ({exc})") from None
    check_part(part, run_id, path)
    return part


class BadPart(UrvmError):
    """A part file that is not a whole, valid record of its run (its ``path`` and ``why``)."""

    def __init__(self, path: Path, why: str):
        self.path, self.why = Path(path), why
        super().__init__(f"file {path}: {why}")


#: Numbers every finished run's metrics hold (``urvm.sim.metrics.run_metrics``), by dotted path.
_REQUIRED_NUMBERS = ("duration_s", "position_error.area_m_s", "orientation_error.area_rad_s")


def check_part(part, run_id: str, path: Path = Path("part")) -> None:
    """Refuse a part that is not what :func:`write_part` writes for run ``run_id``.

    A part is a JSON object with this ``schema``, this ``run_id``, a ``status`` of ``"ok"``
    or ``"failed"``; an ``ok`` part holds the metrics of a finished run (``duration_s`` and
    the error areas as finite numbers, ``command``), a ``failed`` one its ``error`` text.

    Raises
    ------
    BadPart
        Naming the file and what is wrong.
    """
    if not isinstance(part, dict):
        raise BadPart(path, f"expected a JSON object, got {type(part).__name__}")
    if part.get("schema") != TABLE_SCHEMA:
        raise BadPart(path, f"field 'schema' is {_short(part.get('schema'))}, expected {TABLE_SCHEMA!r}")
    if part.get("run_id") != run_id:
        raise BadPart(path, f"field 'run_id' is {_short(part.get('run_id'))}, expected {run_id!r}")
    status = part.get("status")
    if status not in ("ok", "failed"):
        raise BadPart(path, f"field 'status' is {_short(status)}, expected 'ok' or 'failed'")
    if status == "failed":
        if not isinstance(part.get("error"), str) or not part["error"]:
            raise BadPart(path, "a failed run without its 'error' text")
        return
    metrics = part.get("metrics")
    if not isinstance(metrics, dict):
        raise BadPart(path, "an 'ok' run without its 'metrics'")
    for name in _REQUIRED_NUMBERS:
        value = metrics
        for key in name.split("."):
            value = value.get(key) if isinstance(value, dict) else None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise BadPart(path, f"field 'metrics.{name}' is {_short(value)}, expected a finite number")
    if not isinstance(metrics.get("command"), dict):
        raise BadPart(path, f"field 'metrics.command' is {_short(metrics.get('command'))}, expected an object")


def _short(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def assemble_table(runs: list[RunSpec], fragments: dict[str, dict], campaign: Campaign):
    """One row per run (in run order) as a :class:`pandas.DataFrame`; columns in a fixed order."""
    import pandas as pd

    rows = [_row(run, fragments.get(run.run_id) or {"status": "failed", "error": "not run"}) for run in runs]
    params = list(dict.fromkeys(k for run in runs for k in run.params))
    metric_cols = list(dict.fromkeys(k for r in rows for k in r if k not in ID_COLUMNS and k not in params
                                     and k not in STATUS_COLUMNS))
    columns = list(ID_COLUMNS) + params + metric_cols + list(STATUS_COLUMNS)
    df = pd.DataFrame(rows, columns=columns)
    for col in metric_cols:
        df[col] = pd.to_numeric(df[col], errors="coerce")
    df.attrs["param_columns"] = params
    df.attrs["metric_columns"] = metric_cols
    df.attrs["campaign"] = campaign.name
    return df


def write_table(df, path: Path, campaign: Campaign, extra: dict) -> None:
    """Write the table as ``results.parquet`` (written then renamed), the campaign, the column
    lists and ``extra`` in its metadata under ``urvm``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[b"urvm"] = json.dumps({
        "schema": TABLE_SCHEMA, "campaign": campaign_to_dict(campaign), "source": campaign.source,
        "param_columns": df.attrs.get("param_columns", []), "metric_columns": df.attrs.get("metric_columns", []),
        "urvm_version": urvm.__version__, **extra,
    }, default=jsonable).encode()
    table = table.replace_schema_metadata(meta)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def read_results(path):
    """``results.parquet`` (or its folder) as a DataFrame, with ``attrs`` from the file's metadata.

    ``attrs`` holds ``param_columns``, ``metric_columns``, ``campaign`` (the campaign as plain
    data) and ``scenario_arg`` (the base scenario as the reproduce commands name it).
    """
    import pyarrow.parquet as pq

    path = Path(path)
    if path.is_dir():
        path = path / "results.parquet"
    if not path.is_file():
        raise UrvmError(f"file {path}: no campaign results here (run the campaign first)")
    table = pq.read_table(path)
    df = table.to_pandas()
    meta = json.loads((table.schema.metadata or {}).get(b"urvm", b"{}"))
    df.attrs.update(meta)
    return df


