"""stewart.Fis: evaluation equal bit for bit to `stewart fis eval`, I/O, errors, pickling."""

import pickle

import numpy as np
import pytest

import stewart
from conftest import CONFIGS

FIS_FILES = sorted((CONFIGS / "fis").glob("*.fis"))


def cli_eval(cli, path, fis, x):
    lines = [",".join(fis.inputs)] + [",".join(repr(float(v)) for v in row) for row in x]
    out = cli("fis", "eval", path, input="\n".join(lines) + "\n").stdout.splitlines()
    assert out[0].split(",") == fis.inputs + fis.outputs
    k = len(fis.inputs)
    return np.array([[float(v) for v in line.split(",")[k:]] for line in out[1:]])


def grid(fis, n=23):
    rng = np.random.default_rng(7)
    # A grid over (and beyond) the ranges, plus random points and the range ends.
    axes = [np.linspace(-1.3, 1.3, n) for _ in fis.inputs]
    mesh = np.stack(np.meshgrid(*axes), axis=-1).reshape(-1, len(fis.inputs))
    return np.vstack([mesh, rng.uniform(-1.1, 1.1, size=(200, len(fis.inputs))), -np.ones((1, len(fis.inputs)))])


@pytest.mark.parametrize("path", FIS_FILES, ids=lambda p: p.name)
def test_evaluate_equals_the_command_line_bit_for_bit(cli, path):
    fis = stewart.Fis.read(path)
    x = grid(fis)
    ours = fis.evaluate(x)
    assert ours.shape == (len(x), len(fis.outputs)) and ours.dtype == np.float64
    assert np.array_equal(ours, cli_eval(cli, path, fis, x))


@pytest.mark.parametrize("name", ["alpha", "gamma"])
def test_paper_systems_equal_the_exported_ones(cli, tmp_path, name):
    fis = stewart.Fis.paper(name)
    exported = tmp_path / f"{name}.fis"
    cli("fis", "export", "--system", name, "--out", exported)
    assert fis.to_fis() == exported.read_text()
    x = grid(fis)
    assert np.array_equal(fis.evaluate(x), cli_eval(cli, exported, fis, x))


def test_large_batches_run_in_parallel_with_the_same_values():
    fis = stewart.Fis.paper("gamma")
    x = np.random.default_rng(1).uniform(-1, 1, size=(50_000, 2))
    whole = fis.evaluate(x)
    rows = np.array([fis.evaluate(r) for r in x[:300]])
    assert np.array_equal(whole[:300], rows)
    assert np.array_equal(fis.evaluate(x[::-1])[::-1], whole)


def test_one_row_gives_one_vector():
    fis = stewart.Fis.paper("alpha")
    y = fis.evaluate(np.array([0.0, 0.0]))
    assert y.shape == (1,) and abs(y[0] - 5.0) < 1e-12
    assert fis.evaluate([0.0, 0.0])[0] == y[0]
    assert np.array_equal(fis.evaluate(np.array([[0.0, 0.0]])), y[None, :])


def test_write_and_read_round_trip(tmp_path):
    fis = stewart.Fis.paper("gamma")
    fis.write(tmp_path / "g.fis")
    again = stewart.Fis.read(tmp_path / "g.fis")
    assert again.to_fis() == fis.to_fis()
    assert again.inputs == ["e", "e_dot"] and len(again.outputs) == 1


def test_pickle_round_trip():
    fis = stewart.Fis.read(FIS_FILES[0])
    again = pickle.loads(pickle.dumps(fis))
    assert again.to_fis() == fis.to_fis()
    x = grid(fis, 5)
    assert np.array_equal(again.evaluate(x), fis.evaluate(x))


def test_bad_inputs_are_clear_exceptions(tmp_path):
    fis = stewart.Fis.paper("gamma")
    with pytest.raises(TypeError, match="float64"):
        fis.evaluate(np.zeros((3, 2), dtype=np.int64))
    with pytest.raises(TypeError, match="float64"):
        fis.evaluate(np.zeros((3, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="2 values per row"):
        fis.evaluate(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="2 values per row"):
        fis.evaluate(np.zeros(5))
    with pytest.raises(ValueError, match="dimensions"):
        fis.evaluate(np.zeros((2, 2, 2)))
    with pytest.raises(TypeError):
        fis.evaluate("nope")
    with pytest.raises(ValueError, match="alpha"):
        stewart.Fis.paper("beta")
    bad = tmp_path / "bad.fis"
    bad.write_text("[System]\nName='x'\nNumInputs=banana\n")
    with pytest.raises(stewart.FisError):
        stewart.Fis.read(bad)
    assert issubclass(stewart.FisError, ValueError)
    with pytest.raises(stewart.FisError):
        stewart.Fis.read(tmp_path / "missing.fis")


def test_strided_input_is_read_as_values():
    fis = stewart.Fis.paper("gamma")
    x = np.random.default_rng(3).uniform(-1, 1, size=(100, 4))
    assert np.array_equal(fis.evaluate(x[:, ::2]), fis.evaluate(np.ascontiguousarray(x[:, ::2])))
