"""Tunables of every move in one place, so the simulator and the real robot can be tuned
without touching planning code. Units: m, s, rad, rad/s, m/s."""

from __future__ import annotations

import math
from dataclasses import dataclass

# m the body rises over planted feet and falls back so all six feet carry the load: stiff
# position servos leave the feet set down last hovering a fraction of a millimetre, so one
# tripod carries the robot after a walk (measured in the simulator: 2 mm spreads the load)
BODY_PRESS = 0.002

@dataclass(frozen=True)
class PoseParams:
    """How stand_up / sit_down / body_move move: slowly, feet repositioned by small steps."""

    body_speed: float = 0.03  # m/s of body raise/lower/shift
    body_turn_rate: float = math.radians(15.0)  # rad/s of body roll/pitch/yaw
    joint_speed: float = 0.6  # rad/s peak joint speed of joint-space moves (unknown start)
    step_height: float = 0.03  # m foot lift when repositioning feet on the spot
    step_time: float = 0.6  # s: shortest repositioning step of one tripod
    foot_speed: float = 0.08  # m/s mean foot speed of a repositioning step
    footprint_tolerance: float = 0.001  # m: feet closer than this to the target are not moved
    min_phase_time: float = 0.3  # s: shortest body move


@dataclass(frozen=True)
class GaitParams:
    """Walking: ``stride`` is the body travel per gait cycle (m), ``step_height`` the foot lift."""

    stride: float = 0.10  # m per cycle (tripod); the turn/sidestep equivalents below
    step_height: float = 0.045  # m foot lift above the ground it left
    cycle_time: float = 1.0  # s per full gait cycle
    turn_per_cycle: float = math.radians(20.0)  # rad of yaw per cycle when turning in place
    sidestep_per_cycle: float = 0.06  # m lateral per cycle
    settle_press: float = BODY_PRESS  # m: end by raising the body this much and back
    settle_time: float = 0.25  # s for each half of the press
