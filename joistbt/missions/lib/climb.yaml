# Subtrees for crossing one joist, shared by missions (include: [lib/climb.yaml]).
# The stages follow the report's Figure 2.12: stop and plan, front legs over, middle
# legs over, back legs over; each stage re-plans from a fresh perception estimate.
name: climb
description: Climbing over a joist, stage by stage, and getting past one too high to climb.

parameters:
  max_climb_height:
    type: number
    default: 0.14
    minimum: 0.0
    maximum: 0.4
    doc: joists lower than this are climbed, higher ones sidestepped (m)
  yaw_tolerance_deg:
    type: number
    default: 2.0
    minimum: 0.0
    maximum: 45.0
    doc: how square to the joist the robot turns before climbing (deg)
  back_up_m:
    type: number
    default: 0.3
    minimum: 0.0
    maximum: 1.0
    doc: farthest the robot backs off to see a joist it squared up to too close (m; 0 never);
      nothing looks behind, so keep it shorter than the clear floor behind (in an attic, the
      gap to the joist just crossed)
  min_gap:
    type: number
    default: 0.50
    minimum: 0.0
    maximum: 3.0
    doc: narrowest floor between the joist climbed and the next one in the path that the
      robot stands on (m); a shorter gap is refused before the climb
  lane_half_width:
    type: number
    default: 2.5
    minimum: 0.0
    maximum: 10.0
    doc: farthest the body steps aside from the line the run started on to go around a
      joist too high to climb (m); a joist whose end lies farther out blocks the way
  fresh_wait_ms:
    type: integer
    default: 6000
    minimum: 500
    maximum: 600000
    doc: longest wait for a fresh grid map between climbing stages (ms)

subtrees:
  # Wait (RUNNING) until a grid map paired with odometry is fresh; fail after fresh_wait_ms.
  wait_for_fresh_map:
    timeout:
      name: FreshMapOrGiveUp
      msec: $fresh_wait_ms
      child:
        failure_is_running:
          child:
            PerceptionFresh: {max_age_s: 4.0}

  climb_over:
    sequence:
      name: ClimbOver
      memory: true
      children:
        - JoistClimbable: {max_height_m: $max_climb_height}
        - AlignYaw: {tolerance_deg: $yaw_tolerance_deg}
        # squared up close, the joist may lie under the camera's view: back off and see it
        - BackUpToSee: {max_m: $back_up_m}
        - subtree: wait_for_fresh_map
        - ApproachJoist: {stop_distance_m: 0.05}
        # square up again: the approach walk turns the robot a few degrees, and a joist
        # met askew rotates it further while the middle legs cross
        - AlignYaw: {tolerance_deg: $yaw_tolerance_deg}
        # between two joists the robot stands on its own feet: refuse a gap too short for
        # them (joists 0.4 m on centre) before the first leg moves
        - selector:
            name: RoomOrRefuse
            memory: true
            children:
              - RoomBeyondJoist: {min_gap_m: $min_gap}
              - inverter:
                  child:
                    SetOutcome: {outcome: refused}
        - ClimbFront
        - subtree: wait_for_fresh_map
        - ClimbMiddle
        - ClimbBack
        - SetOutcome: {outcome: climbed}

  sidestep_past:
    sequence:
      name: SidestepPast
      memory: true
      children:
        - inverter:
            child:
              JoistClimbable: {max_height_m: $max_climb_height}
        - SidestepUntilClear: {margin_m: 0.15, direction: auto, lane_m: $lane_half_width}
        - SetOutcome: {outcome: sidestepped}
