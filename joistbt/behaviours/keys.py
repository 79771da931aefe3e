"""The blackboard keys of the leaf catalogue, written once so no leaf misspells one."""

from __future__ import annotations

from joistbt.behaviours.base import Key

JOIST = Key("/perception/joist",
            "JoistEstimate | None: the latest estimate, compensated to the present pose")
STAMP = Key("/perception/stamp", "float: capture stamp (s) of the latest processed frame")
AGE = Key("/perception/age_s", "float: now - the capture stamp of the latest processed frame")
PAIRED = Key("/perception/paired",
             "bool: the latest frame had an odometry sample within 0.2 s of its stamp")
POSE = Key("/odometry/pose", "StampedPose: the latest odometry sample")
OUTCOME = Key("/mission/outcome", "str: what the robot did (climbed, sidestepped, stopped, ...)")

PERCEPTION_KEYS = (JOIST, STAMP, AGE, PAIRED, POSE)
TRACKS = Key("/perception/tracks",
             "tuple[JoistTrack, ...]: every joist remembered, in the odometry frame "
             "(JoistTrack.seen_from(pose) puts one in base_footprint)")
TRACK_ID = Key("/perception/track_id",
               "int | None: the id of the track /perception/joist is (None: no joist)")
PAIRED_AGE = Key("/perception/paired_age_s",
                 "float: now - the capture stamp of the latest frame paired with odometry")
