# Cross two joists at two headings with one subtree: `cross_at` takes the heading as an
# argument, so the second crossing changes one number instead of copying the subtree.
# Check it:  joistbt validate patrol
# Export it: joistbt convert patrol patrol.xml   (BehaviorTree.CPP v4 XML)
name: patrol
description: Cross the joist ahead, then the one to the left, each at its own heading.

include:
  - lib/climb.yaml

parameters:
  approach_distance:
    type: number
    default: 0.55
    minimum: 0.2
    maximum: 1.0
    doc: stop walking when a joist's near edge is this close to the camera (m)

subtrees:
  cross_at:
    description: face a heading, walk up to the next joist, then climb or sidestep it
    parameters:
      heading_deg:
        type: number
        minimum: -180.0
        maximum: 180.0
        doc: the heading to cross at, in the odometry frame (deg); every call gives it
    tree:
      sequence:
        name: CrossAt
        memory: true
        children:
          - TurnToHeading: {heading_deg: $heading_deg}
          - selector:
              name: WalkUntilNear
              memory: false
              children:
                - JoistWithin: {distance_m: $approach_distance}
                - WalkStraight: {distance_m: 0.0, stride_m: 0.10, perception_timeout_s: 4.0}
          - selector:
              name: ClimbOrSidestep
              memory: true
              children:
                - subtree: sidestep_past
                - subtree: climb_over

tree:
  sequence:
    name: Patrol
    memory: false                # UpdatePerception runs first on every tick; the task decides
    children:
      - UpdatePerception
      - sequence:
          name: Crossings
          memory: true
          children:
            - subtree: {id: cross_at, name: Ahead, heading_deg: 0.0}
            - subtree: {id: cross_at, name: ToTheLeft, heading_deg: 90.0}
