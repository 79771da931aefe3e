# The report's mission: walk ahead until the closest joist is within 0.55 m of the
# camera, then climb it when it is lower than 0.14 m, else sidestep past it.
# Check it:   joistbt validate cross_joist
# Look at it: joistbt dump cross_joist --format png -o cross_joist.png
# Run it:     joistbt run cross_joist --set approach_distance=0.6
# (crop_forward and min_line_height configure perception: joistbt run reads them too)
name: cross_joist
description: Approach the closest joist, then climb over it or sidestep past it.

include:
  - lib/climb.yaml

parameters:
  approach_distance:
    type: number
    default: 0.55
    minimum: 0.2
    maximum: 1.0
    doc: stop walking when the joist's near edge is this close to the camera (m)
  max_climb_height:
    type: number
    default: 0.14
    minimum: 0.0
    maximum: 0.4
    doc: joists lower than this are climbed, higher ones sidestepped (m)
  crop_forward:
    type: number
    default: 1.0
    minimum: 0.3
    maximum: 4.0
    doc: perception's crop window ahead of the camera's ground projection (m); Test 7 uses 3.0
  min_line_height:
    type: number
    default: 0.05
    minimum: 0.0
    maximum: 0.4
    doc: perception keeps edge lines whose stripe is at least this high (m)
  yaw_tolerance_deg:
    type: number
    default: 2.0
    minimum: 0.0
    maximum: 45.0
    doc: how square to the joist the robot turns before climbing (deg)

tree:
  sequence:
    name: CrossJoist
    memory: false                # UpdatePerception runs first on every tick; the task decides
    children:
      - UpdatePerception
      - sequence:
          name: Task
          memory: true
          children:
            - selector:
                name: WalkUntilNear
                memory: false    # re-check the distance every tick while walking
                children:
                  - JoistWithin: {distance_m: $approach_distance}
                  - WalkStraight: {distance_m: 0.0, stride_m: 0.10, perception_timeout_s: 4.0}
            - selector:
                name: ClimbOrSidestep
                memory: true
                children:
                  - subtree: sidestep_past
                  - subtree: climb_over
