"""Tests of estimator.data.layout: stems, single files, the writer, and that it needs no torch."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from estimator.data.layout import (EFFORT_NAMES, RobotStateWarning, efforts_from_state, format_stem, parse_stem,
                                      read_robot_state, write_sample)
from recording import T0_OLD, image_for, state_for, wrench_for


def test_parse_stem_both_styles():
    assert parse_stem("1663012345_123") == pytest.approx(1663012345.123, abs=1e-6)
    assert parse_stem("1658111180.8431635") == 1658111180.8431635
    assert parse_stem("1663012345_005") == pytest.approx(1663012345.005, abs=1e-6)
    # The authors' float("1663012345_123") gave milliseconds; both styles must be in seconds here.
    assert abs(parse_stem("1663012345_123") - parse_stem("1663012345.123")) < 1e-6


@pytest.mark.parametrize("stem", ["abc", "1663012345", "1663012345_", "_123", "1.2.3", "1663012345-123", "", "1e9"])
def test_parse_stem_rejects_other_stems_naming_them(stem):
    with pytest.raises(ValueError, match=repr(stem).replace(".", r"\.")):
        parse_stem(stem)


def test_write_sample_uses_the_authors_file_names(tmp_path):
    img, ft, st = write_sample(tmp_path / "s", 1663012345.1234, image_for(1), 1663012345.1314, wrench_for(1), state_for(1))
    assert img.relative_to(tmp_path).as_posix() == "s/cam/1663012345_123.jpg"
    assert ft.relative_to(tmp_path).as_posix() == "s/ft/1663012345_131.npy"
    assert st.relative_to(tmp_path).as_posix() == "s/robot_state/1663012345_131.txt"  # the F/T's stem
    arr = np.load(ft)
    assert arr.dtype == np.float32 and arr.shape == (6,)
    assert json.loads(st.read_text()) == state_for(1) and "\n" not in st.read_text()
    img2, ft2, _ = write_sample(tmp_path / "o", T0_OLD, image_for(1), 1658111180.849535, wrench_for(1), stem_style="old")
    assert img2.name == "1658111180.8431635.jpg" and ft2.name == "1658111180.849535.npy"
    assert format_stem(T0_OLD, "old") == repr(T0_OLD)
    with pytest.raises(FileExistsError):
        write_sample(tmp_path / "s", 1663012345.1234, image_for(1), 1663012346.0, wrench_for(1))

def test_read_robot_state_forms(tmp_path):
    p = tmp_path / "s.txt"
    p.write_text("null")
    assert read_robot_state(p) is None
    p.write_text('{"no_robot_state": null}')
    assert read_robot_state(p) is None
    p.write_text(json.dumps({"lift_effort": 12, "arm_effort": -3.1, "z": 0.75, "gripper": 150.0}))
    st = read_robot_state(p)
    assert st == {"lift_effort": 12.0, "arm_effort": -3.1, "z": 0.75, "gripper": 150.0}  # > 100 kept, unlike the authors
    assert all(type(v) is float for v in st.values())


def test_read_robot_state_reports_non_finite_as_nan(tmp_path):
    p = tmp_path / "bad_values.txt"
    p.write_text('{"lift_effort": NaN, "arm_effort": Infinity, "roll_effort": null, "pitch_effort": 1.5}')
    with pytest.warns(RobotStateWarning, match=r"bad_values\.txt.*lift_effort.*arm_effort.*roll_effort"):
        st = read_robot_state(p)
    assert math.isnan(st["lift_effort"]) and math.isnan(st["arm_effort"]) and math.isnan(st["roll_effort"])
    assert st["pitch_effort"] == 1.5


@pytest.mark.parametrize("text", ['{"lift_effort": 1.0', "", "[1, 2]"])
def test_read_robot_state_malformed_names_the_file(tmp_path, text):
    p = tmp_path / "malformed_1.txt"
    p.write_text(text)
    with pytest.raises(ValueError, match="malformed_1.txt"):
        read_robot_state(p)


def test_efforts_order_and_missing_values():
    state = {"gripper_effort": 6.0, "yaw_effort": 5.0, "lift_effort": 1.0, "z": 0.7,
             "pitch_effort": 4.0, "arm_effort": 2.0, "roll_effort": 3.0}
    np.testing.assert_array_equal(efforts_from_state(state), [1, 2, 3, 4, 5, 6])
    assert EFFORT_NAMES == ("lift_effort", "arm_effort", "roll_effort", "pitch_effort", "yaw_effort", "gripper_effort")
    partial = efforts_from_state({"arm_effort": 2.0})
    assert partial[1] == 2.0 and np.isnan(np.delete(partial, 1)).all()
    assert efforts_from_state(None).shape == (6,) and np.isnan(efforts_from_state(None)).all()


#: Run in a fresh interpreter: torch cannot be imported, yet the layout module writes and reads a sample.
_WITHOUT_TORCH = """
import sys

class NoTorch:
    def find_spec(self, name, path=None, target=None):
        if name == "torch" or name.startswith("torch."):
            raise ModuleNotFoundError(f"No module named {name!r} (blocked by the test)", name=name)
        return None

sys.meta_path.insert(0, NoTorch())
import numpy as np
from estimator.data.layout import load_wrench, parse_stem, read_robot_state, write_sample

img, ft, st = write_sample(sys.argv[1], 1663012345.0, np.zeros((8, 8, 3), np.uint8), 1663012345.008,
                           [1, 2, 3, 0.1, 0.2, 0.3], {"lift_effort": 1.5})
assert parse_stem(ft.stem) == 1663012345.008
assert load_wrench(ft).tolist() == np.float32([1, 2, 3, 0.1, 0.2, 0.3]).tolist()
assert read_robot_state(st) == {"lift_effort": 1.5}
assert not any(m == "torch" or m.startswith("torch.") for m in sys.modules), "torch was imported"
try:
    from estimator import VFTSNet
except ImportError as exc:
    assert "needs torch" in str(exc), exc
else:
    raise AssertionError("estimator.VFTSNet imported without torch")
print("ok")
"""


def test_the_layout_and_writer_work_without_torch(tmp_path):
    """A recorder on the robot writes datasets without torch installed."""
    root = Path(__file__).resolve().parents[1]
    done = subprocess.run([sys.executable, "-c", _WITHOUT_TORCH, str(tmp_path / "s")], cwd=root,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr
