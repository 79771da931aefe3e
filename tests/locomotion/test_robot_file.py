"""The robot file's servo section: the compliance registers are optional, checked, located."""

from __future__ import annotations

from pathlib import Path

import pytest

import joistbt.locomotion.geometry as geometry
from joistbt.errors import SourceError
from joistbt.locomotion import load_robot

DEFAULT = Path(geometry.__file__).parent.parent / "robots" / "phantomx_ax18.yaml"


def _variant(tmp_path: Path, old: str, new: str) -> Path:
    text = DEFAULT.read_text()
    assert old in text
    path = tmp_path / "robot.yaml"
    path.write_text(text.replace(old, new))
    return path


def test_factory_compliance_registers_and_their_torques():
    spec = load_robot().servo
    assert (spec.compliance_margin, spec.compliance_slope, spec.punch) == (1, 32, 32)
    assert spec.punch_torque == pytest.approx(1.8 * 32 / 1023)
    assert spec.compliance_stiffness == pytest.approx(1.8 / (32 * spec.rad_per_count))


def test_compliance_registers_default_to_the_factory_values_when_left_out(tmp_path):
    path = _variant(tmp_path, "  punch: 32\n", "")
    assert load_robot(path).servo.punch == 32


def test_a_register_value_out_of_range_is_located_and_named(tmp_path):
    path = _variant(tmp_path, "  punch: 32\n", "  punch: 1100\n")
    line = path.read_text().splitlines().index("  punch: 1100") + 1
    with pytest.raises(SourceError) as err:
        load_robot(path)
    assert str(err.value) == (f"{path}:{line}:3: servo.punch: expected a register value "
                              "0..1023 (the AX-18A control table), found 1100")
