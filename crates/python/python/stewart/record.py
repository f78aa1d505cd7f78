"""Recordings of a run for robotics viewers (SPEC §16): Rerun (``.rrd``) and MCAP (``.mcap``).

``record(run, out)`` reads a run folder (what ``stewart simulate``, ``experiment`` and
``deploy`` write) and writes ``out``:

- ``.mcap``: MCAP with Foxglove's schemas, the same bytes as ``stewart record`` (the Rust
  writer, through the extension);
- ``.rrd``: a Rerun recording written with Rerun's SDK (``pip install 'stewart[rerun]'``,
  ``rerun-sdk`` pinned to :data:`RERUN_VERSION`).

The Rerun recording holds, on the timeline ``t`` (seconds):

- ``platform``: a ``Transform3D`` per row (translation in m, the quaternion of SPEC §2's ZYX
  angles), ``platform/body`` its outline and ``platform/legs`` the six legs (from each base
  anchor to its platform anchor, in the platform's frame), coloured by force: blue in
  compression, grey at 0, red in tension, on ±``force_range`` N (the 95th percentile of
  the legs' |force|);
- ``reference`` the reference pose, with its outline as a ghost; ``base`` the base outline;
- ``signals/<group>/<channel>``: one ``Scalars`` entity per channel, named with its unit;
- ``config``: the run's config as a text document; ``events``: the stop of a partial run, a
  ``TextLog`` at its time; ``latency``: a realtime run's statistics and histogram, and
  ``signals/realtime`` each step's applied command (seq, age, outage, latency in µs).

The recording's ID is fixed by the run (its name and config), so the same run gives the same
data; the file still differs between writes in Rerun's chunk and row IDs (time-ordered
random IDs that the SDK draws), and it has no ``log_time`` or ``log_tick`` timeline.

Run as ``python -m stewart.record --run DIR --out FILE``: what ``stewart record --out
FILE.rrd`` runs.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
from typing import Any, Dict, Optional

from ._stewart import _record_check, _record_mcap, _recording

__all__ = ["RERUN_VERSION", "record", "recording"]

#: The Rerun SDK version the ``.rrd`` writer is tested with (``stewart[rerun]`` pins it).
RERUN_VERSION = "0.46.1"

# Colours of the bodies: the base, the platform, the reference ghost.
_BASE = (90, 90, 98, 255)
_BODY = (31, 94, 160, 255)
_GHOST = (235, 235, 235, 110)


def recording(run: "os.PathLike[str] | str", every: int = 1) -> Dict[str, Any]:
    """The arrays of the recording of the run folder ``run``: every ``every``-th row."""
    return _recording(os.fspath(run), every)


def _import_rerun():
    try:
        import rerun as rr  # noqa: PLC0415
    except ImportError as e:
        raise ImportError(
            "writing .rrd needs Rerun's SDK: pip install 'stewart[rerun]' "
            f"(rerun-sdk=={RERUN_VERSION}), or write .mcap instead"
        ) from e
    if rr.__version__ != RERUN_VERSION:
        raise ImportError(
            f"stewart writes .rrd with rerun-sdk {RERUN_VERSION}; this Python has "
            f"{rr.__version__}: pip install 'rerun-sdk=={RERUN_VERSION}'"
        )
    return rr


def _partial_path(out: str) -> str:
    """Where ``out`` is written before it is renamed: ``.NAME.partial`` beside it, as the Rust
    writer does."""
    return os.path.join(os.path.dirname(out) or ".", "." + os.path.basename(out) + ".partial")


def _recording_id(data: Dict[str, Any]) -> str:
    digest = hashlib.sha256((data["name"] + "\0" + data["config"]).encode()).hexdigest()
    return f"stewart-{digest[:32]}"


# The time series the default layout shows, in this order, where the run has them.
_SHOWN = ("error", "sigma", "alpha", "gamma", "force", "tau", "legs", "estimate", "realtime")


def _blueprint(rr, data: Dict[str, Any]):
    """The default layout: the platform in 3D with the events and the config below it, and
    the main signal groups beside it, one plot per group (every entity stays in the
    streams panel)."""
    import rerun.blueprint as rrb  # noqa: PLC0415

    names = [g["name"] for g in data["groups"]]
    shown = [g for g in _SHOWN if g in names]
    if "force" in shown and "tau" in shown:
        shown.remove("tau")
    plots = [rrb.TimeSeriesView(origin=f"signals/{g}", name=g) for g in shown]
    scene = rrb.Spatial3DView(
        origin="/", contents=["/base", "/platform/**", "/reference/**"], name="platform"
    )
    below = rrb.Tabs(
        rrb.TextLogView(origin="events", name="events"),
        rrb.TextDocumentView(origin="config", name="config"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(scene, below, row_shares=[3, 1]),
            rrb.Grid(*plots),
            column_shares=[2, 3],
        ),
        collapse_panels=True,
    )


def _write_rrd(data: Dict[str, Any], out: str) -> None:
    import numpy as np  # noqa: PLC0415

    rr = _import_rerun()
    rec = rr.RecordingStream("stewart", recording_id=_recording_id(data), send_properties=False)
    tmp = _partial_path(out)
    rec.save(tmp, default_blueprint=_blueprint(rr, data))
    rec.set_log_time_enabled(False)
    rec.send_recording_name(data["name"])
    t = np.asarray(data["t"], dtype=np.float64)
    n = len(t)
    times = [rr.TimeColumn("t", duration=t)]

    rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(
        "base",
        rr.LineStrips3D([data["base_outline"]], colors=[_BASE], radii=[0.002]),
        static=True,
    )
    rec.log(
        "platform/body",
        rr.LineStrips3D([data["platform_outline"]], colors=[_BODY], radii=[0.002]),
        static=True,
    )
    rec.log(
        "reference/body",
        rr.LineStrips3D([data["platform_outline"]], colors=[_GHOST], radii=[0.0015]),
        static=True,
    )
    rec.send_columns(
        "platform",
        indexes=times,
        columns=rr.Transform3D.columns(
            translation=data["translation"], quaternion=data["quaternion"]
        ),
    )
    rec.send_columns(
        "reference",
        indexes=times,
        columns=rr.Transform3D.columns(
            translation=data["reference_translation"],
            quaternion=data["reference_quaternion"],
        ),
    )
    # Six strips a row, each from the base end (in the platform frame) to the platform anchor.
    tips = np.broadcast_to(data["platform_anchors"], (n, 6, 3))
    strips = np.stack([data["base_ends"], tips], axis=2).reshape(n * 6, 2, 3)
    colours = data["leg_colours"].reshape(n * 6, 4)
    packed = (
        (colours[:, 0].astype(np.uint32) << 24)
        | (colours[:, 1].astype(np.uint32) << 16)
        | (colours[:, 2].astype(np.uint32) << 8)
        | colours[:, 3].astype(np.uint32)
    )
    rec.send_columns(
        "platform/legs",
        indexes=times,
        columns=rr.LineStrips3D.columns(
            strips=list(strips), colors=packed, radii=np.full(n * 6, 0.003, dtype=np.float32)
        ).partition([6] * n),
    )
    for group in data["groups"]:
        values = group["values"]
        for c, (name, unit) in enumerate(zip(group["channels"], group["units"])):
            path = f"signals/{group['name']}/{name}"
            label = f"{group['columns'][c]} [{unit}]" if unit else group["columns"][c]
            rec.log(path, rr.SeriesLines(names=label), static=True)
            rec.send_columns(path, indexes=times, columns=rr.Scalars.columns(scalars=values[:, c]))
    rec.log(
        "config",
        rr.TextDocument("```toml\n" + data["config"] + "\n```", media_type=rr.MediaType.MARKDOWN),
        static=True,
    )
    if data["latency"] is not None:
        lines = [f"| {k} | {v} |" for k, v in data["latency"].items()]
        rec.log(
            "latency/statistics",
            rr.TextDocument(
                "| metric | value |\n|:--|--:|\n" + "\n".join(lines),
                media_type=rr.MediaType.MARKDOWN,
            ),
            static=True,
        )
        bins = data["latency_histogram"] or []
        if bins:
            rec.log(
                "latency/histogram",
                rr.BarChart(
                    np.array([c for (_, _, c) in bins], dtype=np.float64),
                    abscissa=np.array([lo for (lo, _, _) in bins], dtype=np.float64),
                ),
                static=True,
            )
    if data["stop"] is not None:
        stop_t, reason = data["stop"]
        rec.set_time("t", duration=stop_t)
        rec.log("events", rr.TextLog(f"run stopped: {reason}", level=rr.TextLogLevel.ERROR))
    rec.flush()
    rec.disconnect()
    os.replace(tmp, out)


def record(run: "os.PathLike[str] | str", out: "os.PathLike[str] | str", every: int = 1) -> int:
    """Write the recording of the run folder ``run`` to ``out`` (``.rrd`` or ``.mcap``, by
    its extension), recording every ``every``-th row of the log and its last; returns the
    number of rows recorded.

    ``out`` may not be one of the files the recording reads, and its folder must exist.
    """
    run_s, out_s = os.fspath(run), os.fspath(out)
    if not isinstance(every, int) or isinstance(every, bool) or every < 1:
        raise ValueError(f"every must be an int ≥ 1, got {every!r}")
    fmt = _record_check(run_s, out_s, "out")
    if fmt == "mcap":
        return _record_mcap(run_s, out_s, every)
    data = recording(run_s, every)
    try:
        _write_rrd(data, out_s)
    except BaseException:
        tmp = _partial_path(out_s)
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    return len(data["t"])


def _main(argv: Optional[list] = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m stewart.record", description="Write a run's recording (.rrd or .mcap)."
    )
    parser.add_argument("--run", required=True, help="the run folder")
    parser.add_argument("--out", required=True, help="FILE.rrd or FILE.mcap")
    parser.add_argument("--every", type=int, default=1, help="record every N-th row")
    args = parser.parse_args(argv)
    try:
        rows = record(args.run, args.out, args.every)
    except (ValueError, OSError, ImportError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(f"rows {rows}")
    return 0


if __name__ == "__main__":
    sys.exit(_main())
