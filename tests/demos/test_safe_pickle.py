import collections
import os
import pickle

import numpy as np
import pytest

from rrl_bench.demos.safe_pickle import UnsafePickleError, safe_load, safe_load_file


class _RunsCode:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):  # what a malicious demo file does
        return (os.system, (f"touch {self.marker}",))


def test_pickle_that_would_run_code_is_refused_without_running_it(tmp_path):
    marker = tmp_path / "ran"
    path = tmp_path / "evil.pickle"
    path.write_bytes(pickle.dumps([{"actions": np.zeros((2, 2))}, _RunsCode(marker)]))
    with pytest.raises(UnsafePickleError, match=r"refers to posix\.system.*refusing") as e:
        safe_load_file(path)
    assert "\n" not in str(e.value) and str(path) in str(e.value)
    assert not marker.exists()


@pytest.mark.parametrize("payload", [
    (eval, ("1+1",)), (getattr, (object, "__subclasses__")), (np.load, ("x.npy",)), (collections.namedtuple, ("X", "a")),
])
def test_other_callables_are_refused(payload):
    class Reduce:
        def __reduce__(self):
            return payload

    with pytest.raises(UnsafePickleError):
        safe_load(pickle.dumps(Reduce()))


@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
def test_numpy_and_plain_containers_load_in_every_protocol(protocol):
    data = [{"observations": np.arange(12.0).reshape(3, 4), "actions": np.ones((3, 2), np.float32),
             "init_state_dict": {"qpos": np.zeros(30), "door_body_pos": np.array([0.1, 0.2, 0.3])},
             "n": np.float64(2.5), "k": np.int32(3), "flags": np.array([True, False]), "raw": b"\x00\xff",
             "ordered": collections.OrderedDict(a=1), "tags": {"x", "y"}, "pair": (1, "a"), "none": None}]
    out = safe_load(pickle.dumps(data, protocol=protocol))
    np.testing.assert_array_equal(out[0]["observations"], data[0]["observations"])
    assert out[0]["actions"].dtype == np.float32 and out[0]["raw"] == b"\x00\xff"
    assert out[0]["init_state_dict"]["door_body_pos"][2] == 0.3 and out[0]["tags"] == {"x", "y"}
    assert out[0]["n"] == 2.5 and out[0]["ordered"] == {"a": 1} and out[0]["none"] is None


def test_codecs_encode_admits_only_latin1():
    import _codecs

    class Reduce:
        def __reduce__(self):
            return (_codecs.encode, ("abc", "rot13"))

    with pytest.raises(UnsafePickleError, match="only latin1"):
        safe_load(pickle.dumps(Reduce(), protocol=2))


def test_garbage_is_a_clear_error():
    with pytest.raises(UnsafePickleError, match="not a readable pickle"):
        safe_load(b"\x80\x04garbage", "demo.pickle")
