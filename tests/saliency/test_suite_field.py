"""The suite file's `saliency` field: defaults, overrides, one-line errors, carried into describe()."""
import pytest

from rrl_bench.run.suites import SuiteError, validate_suite

BASE = dict(name="x", profile="smoke", tasks=["adroit/door"], methods=["random"], seeds=[0], conditions=["clean"])


def test_saliency_true_takes_the_defaults_and_a_table_overrides_them():
    assert validate_suite({**BASE}, "f.toml").saliency is None
    assert validate_suite({**BASE, "saliency": False}, "f.toml").saliency is None
    assert validate_suite({**BASE, "saliency": True}, "f.toml").saliency == {"episodes": 2, "steps": [0, 20]}
    suite = validate_suite({**BASE, "saliency": {"episodes": 1, "steps": [5]}}, "f.toml")
    assert suite.saliency == {"episodes": 1, "steps": [5]} and suite.describe()["saliency"] == suite.saliency


@pytest.mark.parametrize("value, field", [
    ({"episodes": 0}, "saliency.episodes"), ({"episodes": True}, "saliency.episodes"),
    ({"steps": [3, 1]}, "saliency.steps"), ({"steps": []}, "saliency.steps"), ({"frames": 2}, "saliency.frames"),
    ("yes", "saliency"),
])
def test_bad_saliency_values_name_the_field_in_one_line(value, field):
    with pytest.raises(SuiteError) as err:
        validate_suite({**BASE, "saliency": value}, "f.toml")
    msg = str(err.value)
    assert msg.startswith(f"f.toml: field '{field}'") and "\n" not in msg
