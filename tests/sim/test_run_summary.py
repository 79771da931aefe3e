"""The run summary names the reference of every distance (the body centre or the camera) and,
in simulation, the estimator's error against ground truth."""

from __future__ import annotations

from joistbt.commands.run import camera_distance, summary

RESULT = {
    "mission": "cross_joist", "world": "paper-test-1", "backend": "pybullet",
    "status": "SUCCESS", "outcome": "climbed", "sim_time_s": 41.0, "wall_time_s": 4.1,
    "estimates": [
        {"t": 2.1, "distance": 0.95, "yaw_deg": 0.4, "height": 0.099,
         "p0": [0.95, 0.4], "p1": [0.95, -0.4]},
        {"t": 9.3, "distance": 0.8, "yaw_deg": -0.2, "height": 0.1,
         "p0": [0.8, 0.4], "p1": [0.8, -0.4]},
    ],
    "joists": [{"index": 0, "crossed": True, "touched_by_body": False, "shin_contacts": 0}],
    "fell": False, "final_pose": {"x": 1.6, "y": 0.0, "yaw_deg": 0.2},
    "estimator": {"final_position_m": 0.0123, "worst_position_m": 0.031,
                  "final_heading_deg": 0.44, "worst_heading_deg": 1.2},
}


def test_every_distance_names_its_reference():
    assert summary(RESULT, camera_x=0.25) == [
        "outcome: climbed (SUCCESS)",
        "time: 41.0 s simulated, 4.1 s wall, 10.0x real time",
        "first estimate at t 2.1 s: near edge 0.95 m from the body centre, 0.70 m from the "
        "camera; yaw +0.4 deg, height 0.099 m",
        "last of 2 estimates at t 9.3 s: near edge 0.80 m from the body centre, 0.55 m from "
        "the camera; yaw -0.2 deg, height 0.100 m",
        "joist 0: crossed, body never touched it, 0 shin contacts",
        "fell: no; final pose of the body centre (world frame, ground truth): x 1.6 m, "
        "y 0.0 m, yaw 0.2 deg",
        "estimator error against ground truth: final 0.012 m, 0.4 deg; worst 0.031 m, 1.2 deg",
    ]


def test_without_a_simulator_the_pose_is_the_estimate():
    result = {**RESULT, "fell": None, "joists": [], "estimates": [],
              "estimator": {"final_position_m": None}}
    assert summary(result)[-2:] == [
        "estimates: none",
        "final pose of the body centre (world frame, estimated): x 1.6 m, y 0.0 m, "
        "yaw 0.2 deg",
    ]


def test_the_camera_distance_is_perpendicular_to_a_yawed_edge():
    edge = {"distance": 0.5, "p0": [1.0, 0.0], "p1": [0.0, 1.0]}  # the line x + y = 1
    assert round(camera_distance(edge, 0.25), 6) == round(0.75 / 2 ** 0.5, 6)
    assert camera_distance({"distance": 0.5}, 0.25) is None
