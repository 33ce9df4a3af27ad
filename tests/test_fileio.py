"""``posecast.fileio``: the one JSON writer refuses what is no JSON; readers' failures in posecast's words."""

from __future__ import annotations

import json

import numpy as np
import pytest

from posecast.errors import InputError
from posecast.fileio import load_npz, load_torch_file, write_json


@pytest.mark.parametrize("bad", [float("inf"), float("-inf"), float("nan"), 1e200 * 1e200])
def test_write_json_refuses_non_finite_numbers_and_keeps_the_old_file(tmp_path, bad):
    path = tmp_path / "result.json"
    write_json(path, {"average": [1.5, 2.0]})
    with pytest.raises(InputError, match=r"result\.json: not written: the result holds NaN or infinite numbers"):
        write_json(path, {"average": [1.5, bad]})
    assert json.loads(path.read_text()) == {"average": [1.5, 2.0]}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]  # no temporary file left


def test_an_object_array_or_a_json_file_read_as_npz_says_what_it_is(tmp_path):
    pickled = tmp_path / "p.npz"
    np.savez(pickled, pred=np.array([np.zeros(3), None], dtype=object))
    with pytest.raises(InputError, match="holds pickled Python objects, which posecast never loads") as err:
        load_npz(pickled)
    assert "allow_pickle" not in str(err.value)
    text = tmp_path / "p.json"
    text.write_text('{"pred": [1, 2]}\n')
    with pytest.raises(InputError, match="neither a zip of arrays nor an .npy array") as err:
        load_npz(text)
    assert "allow_pickle" not in str(err.value)


def test_an_npz_read_as_a_torch_file_names_no_torch_internals(tmp_path):
    path = tmp_path / "weights.pth"
    with open(path, "wb") as f:
        np.savez(f, weight=np.zeros(3))
    with pytest.raises(InputError, match=r"an \.npz archive of numpy arrays, not a torch file") as err:
        load_torch_file(path)
    assert "inline_container" not in str(err.value)


@pytest.mark.parametrize("save", [np.savez, np.savez_compressed])
def test_load_npz_maps_stored_arrays_and_reads_the_rest(tmp_path, save):
    path = tmp_path / "p.npz"
    arrays = {
        "pred": np.arange(24, dtype=np.float32).reshape(2, 3, 4),
        "fortran": np.asfortranarray(np.arange(6.0).reshape(2, 3)),
        "actions": np.array(["walking", "eating"]),
        "empty": np.zeros((0, 3)),
    }
    save(path, **arrays)
    loaded = load_npz(path)
    assert set(loaded) == set(arrays)
    for key, value in arrays.items():
        np.testing.assert_array_equal(loaded[key], value)
        assert type(loaded[key]) is np.ndarray and loaded[key].dtype == value.dtype
    mapped = isinstance(loaded["pred"].base, np.memmap)
    assert mapped == (save is np.savez)  # stored members are mapped, compressed ones read
    loaded["pred"][0, 0, 0] = -1.0  # copy-on-write: the file keeps its values
    np.testing.assert_array_equal(np.load(path)["pred"], arrays["pred"])
