"""The report's seven integrated tests (its Table 2.5) as simulated runs.

One place for what each test is (the built-in world ``paper-test-N``, its setup,
what the robot should do and what the report's robot did, its detector crop)
and for the fault variant (30 % of frames dropped, 2 s perception
delay, a camera mounted 2 deg off its nominal pitch and a larger gyro offset, neither
known to the robot), so ``joistbt experiments`` (the results page) and
``joistbt bench mission`` (the throughput benchmark) run exactly the same worlds.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from joistbt.world import World, load_world

WIDE_CROP = {"forward": 3.0}  # Test 7: the report's 3 m x 1.2 m x 0.4 m crop

# The faults: a stalled pipeline, the report's grid-map delay, and sensors worse than
# the robot believes: the camera knocked 2 deg off its nominal pitch, and a gyro offset five
# times the calibrated residual the worlds give.
FAULT_DROP_RATE = 0.3
FAULT_LATENCY_S = 2.0
FAULT_MOUNT_PITCH_ERROR_DEG = 2.0
FAULT_GYRO_BIAS_DPS = 0.5
FAULTS_WORDS = (f"{FAULT_DROP_RATE * 100:.0f} % of frames dropped, {FAULT_LATENCY_S:g} s "
                f"perception delay, the camera mounted {FAULT_MOUNT_PITCH_ERROR_DEG:g} deg off "
                f"its nominal pitch and a {FAULT_GYRO_BIAS_DPS:g} deg/s gyro offset (std), "
                "neither known to the robot")


@dataclass(frozen=True)
class PaperTest:
    """One row of Table 2.5: ``setup`` as the report gives it (distance, yaw, height),
    ``should`` ('climb' or 'sidestep') and ``report``, what the report's robot did
    (its section 2.5.4)."""

    number: int
    setup: str
    should: str
    report: str

    @property
    def world(self) -> str:
        """The built-in world of this test."""
        return f"paper-test-{self.number}"

    @property
    def detector(self) -> dict[str, Any]:
        """DetectorConfig overrides of this test (the 3 m crop for Test 7, else none)."""
        return dict(WIDE_CROP) if self.number == 7 else {}


TESTS: tuple[PaperTest, ...] = (
    PaperTest(1, "1 m, 0 deg, 10 cm", "climb", "climbed; detected at 0.65 m"),
    PaperTest(2, "1.5 m, 0 deg, 10 cm", "climb", "climbed; detected at 0.95, 0.56, 0.35 m"),
    PaperTest(3, "1 m, 0 deg, 18 cm", "sidestep",
              "sidestepped; detected at 0.68 m, height 0.15 m"),
    PaperTest(4, "1 m, 45 deg, 10 cm", "climb", "climbed; 0.5 m, yaw 41.5 deg"),
    PaperTest(5, "1 m, 60 deg, 10 cm", "climb",
              "climbed; 0.59 m / 41.5 deg, then 0.53 m / 58.9 deg"),
    PaperTest(6, "1 m, 75 deg, 10 cm", "climb",
              "climbed; 0.66 m / 73.9 deg, then 0.46 m / 72.5 deg"),
    PaperTest(7, "2.7 m, 0 deg, 18 cm", "sidestep",
              "moved left after 1.8 m; six distance readings, error -0.07..+0.16 m"),
)


def paper_test(world: str) -> PaperTest | None:
    """The paper test whose world is ``world`` (``paper-test-N``), None for any other world."""
    return next((t for t in TESTS if t.world == world), None)


def detector_for(world: str) -> dict[str, Any]:
    """DetectorConfig overrides for ``world``: a paper test's own, none for other worlds."""
    test = paper_test(world)
    return test.detector if test is not None else {}


def faulty_world(world: str | World) -> World:
    """``world`` with the faults; the name is kept, so ground truth and figures find
    the same joists."""
    w = load_world(world)
    return dataclasses.replace(
        w, camera=dataclasses.replace(w.camera, drop_rate=FAULT_DROP_RATE,
                                      mount_pitch_error=math.radians(FAULT_MOUNT_PITCH_ERROR_DEG)),
        latency_s=FAULT_LATENCY_S,
        imu=dataclasses.replace(w.imu, gyro_bias=math.radians(FAULT_GYRO_BIAS_DPS)))
