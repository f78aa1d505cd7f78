"""stewart.record: a run's Rerun recording read back with Rerun's own dataframe API, and
MCAP parity with `stewart record` (SPEC §16)."""

import csv
import os
import subprocess
import sys

import numpy as np
import pytest

import stewart
import stewart.record

from conftest import CONFIGS

rr = pytest.importorskip("rerun", reason="the .rrd tests need rerun-sdk[catalog]")
server = pytest.importorskip("rerun.server")


@pytest.fixture(scope="module")
def hardware_run(cli, tmp_path_factory):
    """configs/hardware.toml simulated by the binary: a run that stops at 2.288 s."""
    out = tmp_path_factory.mktemp("hw") / "run"
    cli("simulate", "--config", CONFIGS / "hardware.toml", "--out", out, check=False)
    assert (out / "PARTIAL").exists()
    return out


def log_columns(run):
    with open(run / "trajectory.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=np.float64)
    return {h: data[:, i] for i, h in enumerate(header)}


def read_rrd(path, contents):
    """The rows of `contents` (entity paths) of the .rrd at `path`, on the timeline t."""
    with server.Server(host="127.0.0.1", datasets={"run": [str(path)]}) as srv:
        ds = srv.client().get_dataset("run")
        return ds.filter_contents(contents).reader(index="t").to_pandas()


def same_cells(a, b, columns):
    """Whether the two frames hold the same values in `columns`, row by row."""

    def plain(v):
        if v is None:
            return None
        if hasattr(v, "tolist"):
            v = v.tolist()
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        return v

    def cells(df, col):
        return [plain(v) for v in df[col]]

    return len(a) == len(b) and all(cells(a, c) == cells(b, c) for c in columns)


def zyx(phi, theta, psi):
    def rx(a):
        return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])

    def ry(a):
        return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])

    def rz(a):
        return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])

    return rz(psi) @ ry(theta) @ rx(phi)


def quat_matrix(q):
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@pytest.fixture(scope="module")
def rrd(hardware_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("rrd") / "run.rrd"
    rows = stewart.record.record(hardware_run, out)
    assert rows == len(log_columns(hardware_run)["t"])
    return out


def test_the_rrd_has_one_pose_per_logged_row_equal_to_the_log(hardware_run, rrd):
    log = log_columns(hardware_run)
    df = read_rrd(rrd, ["/platform"])
    df = df[df["/platform:Transform3D:translation"].notna()]
    t = df["t"].dt.total_seconds().to_numpy() if hasattr(df["t"], "dt") else df["t"].to_numpy()
    assert len(df) == len(log["t"])
    np.testing.assert_allclose(t, log["t"], rtol=0, atol=1e-9)
    trans = np.array([v[0] for v in df["/platform:Transform3D:translation"]])
    quats = np.array([v[0] for v in df["/platform:Transform3D:quaternion"]])
    want = np.stack([log["q_x"], log["q_y"], log["q_z"]], axis=1)
    # Rerun stores a transform in float32: equal to the log to float32 rounding.
    np.testing.assert_allclose(trans, want.astype(np.float32), rtol=0, atol=0)
    for k in range(0, len(quats), 97):
        r = zyx(log["q_phi"][k], log["q_theta"][k], log["q_psi"][k])
        np.testing.assert_allclose(quat_matrix(quats[k].astype(np.float64)), r, atol=2e-7)


def test_the_rrd_has_the_legs_the_stop_event_and_the_signals(hardware_run, rrd):
    log = log_columns(hardware_run)
    n = len(log["t"])
    df = read_rrd(rrd, ["/platform/legs", "/events", "/signals/force/**", "/signals/pose/**"])
    legs = df[df["/platform/legs:LineStrips3D:strips"].notna()]
    assert len(legs) == n
    for k in (0, n // 2, n - 1):
        strips = legs["/platform/legs:LineStrips3D:strips"].iloc[k]
        assert len(strips) == 6
        # Each strip is a leg: its length is the logged leg length (float32 points).
        lengths = [np.linalg.norm(np.asarray(s[1]) - np.asarray(s[0])) for s in strips]
        want = [log[f"leg_{i}"][k] for i in range(1, 7)]
        np.testing.assert_allclose(lengths, want, atol=2e-6)
    events = df[df["/events:TextLog:text"].notna()]
    assert len(events) == 1
    reason = (hardware_run / "PARTIAL").read_text().strip()
    assert events["/events:TextLog:text"].iloc[0][0] == f"run stopped: {reason}"
    assert events["/events:TextLog:level"].iloc[0][0] == "ERROR"
    stop_t = events["t"].iloc[0].total_seconds()
    assert abs(stop_t - log["t"][-1]) < 1e-9
    # Scalars are float64: the log's values exactly.
    for col, path in (("force_3", "/signals/force/3"), ("q_psi", "/signals/pose/psi")):
        s = df[f"{path}:Scalars:scalars"].dropna()
        got = np.array([v[0] for v in s])
        np.testing.assert_array_equal(got, log[col])


def test_the_rrd_holds_the_config_and_unit_names(hardware_run, rrd):
    df = read_rrd(rrd, ["/config", "/signals/sigma/z", "/signals/tau/1"])
    text = df["/config:TextDocument:text"].dropna().iloc[0][0]
    assert (hardware_run / "config.toml").read_text() in text
    assert df["/signals/sigma/z:SeriesLines:names"].dropna().iloc[0][0] == "sigma_z [m/s]"
    assert df["/signals/tau/1:SeriesLines:names"].dropna().iloc[0][0] == "tau_1 [N]"


def test_recording_twice_gives_the_same_data(hardware_run, rrd, tmp_path):
    again = tmp_path / "again.rrd"
    stewart.record.record(hardware_run, again)
    # Same recording ID, same data; only Rerun's chunk and row IDs differ (the SDK draws
    # them) and how the SDK batched rows into chunks, which `rerun rrd compare --unordered`
    # ignores.
    a = read_rrd(rrd, ["/**"])
    b = read_rrd(again, ["/**"])
    assert list(a.columns) == list(b.columns)
    assert a["rerun_segment_id"].iloc[0] == b["rerun_segment_id"].iloc[0]
    assert same_cells(a, b, [c for c in a.columns if c.startswith(("/platform", "/events", "/signals/tau/"))])
    rerun_cli = os.path.join(os.path.dirname(sys.executable), "rerun")
    if os.path.exists(rerun_cli):
        done = subprocess.run([rerun_cli, "rrd", "compare", "--unordered", str(rrd), str(again)], capture_output=True)
        assert done.returncode == 0, done.stderr


def test_the_cli_writes_rrd_through_the_package(cli, stewart_bin, hardware_run, rrd, tmp_path):
    out = tmp_path / "cli.rrd"
    done = subprocess.run(
        [str(stewart_bin), "record", "--run", str(hardware_run), "--out", str(out)],
        capture_output=True,
        text=True,
        env={**os.environ, "STEWART_PYTHON": sys.executable},
    )
    assert done.returncode == 0, done.stderr
    n = len(log_columns(hardware_run)["t"])
    assert f"({n} rows)" in done.stdout
    a = read_rrd(rrd, ["/platform", "/signals/error/**"])
    b = read_rrd(out, ["/platform", "/signals/error/**"])
    assert list(a.columns) == list(b.columns)
    assert same_cells(a, b, [c for c in a.columns if c.startswith(("/platform", "/signals"))])


def test_mcap_from_python_is_the_clis_bytes(cli, hardware_run, tmp_path):
    a, b = tmp_path / "cli.mcap", tmp_path / "py.mcap"
    cli("record", "--run", hardware_run, "--out", a)
    assert stewart.record.record(hardware_run, b) == len(log_columns(hardware_run)["t"])
    assert a.read_bytes() == b.read_bytes()
    mcap = pytest.importorskip("mcap.reader")
    with open(b, "rb") as f:
        summary = mcap.make_reader(f).get_summary()
    topics = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert topics["/platform/pose"] == "foxglove.FrameTransform"
    assert topics["/platform/legs"] == "foxglove.SceneUpdate"
    assert topics["/events"] == "foxglove.Log"


def test_bad_recordings_are_clear_errors(hardware_run, tmp_path):
    with pytest.raises(ValueError, match=r"\.mcap \(MCAP, for Foxglove\) or \.rrd"):
        stewart.record.record(hardware_run, tmp_path / "x.txt")
    with pytest.raises(ValueError, match="every must be an int"):
        stewart.record.record(hardware_run, tmp_path / "x.rrd", every=0)
    with pytest.raises(ValueError, match="not a run folder"):
        stewart.record.record(tmp_path / "nothing", tmp_path / "x.rrd")
    link = tmp_path / "log.rrd"
    link.symlink_to(hardware_run / "trajectory.csv")
    with pytest.raises(ValueError, match="would replace the input"):
        stewart.record.record(hardware_run, link)
    assert not list(tmp_path.glob(".*.partial"))


def test_every_keeps_the_last_row(hardware_run):
    full = stewart.record.recording(hardware_run)
    sparse = stewart.record.recording(hardware_run, every=50)
    n = len(full["t"])
    idx = sorted(set(range(0, n, 50)) | {n - 1})
    np.testing.assert_array_equal(sparse["t"], full["t"][idx])
    np.testing.assert_array_equal(sparse["translation"], full["translation"][idx])
