# The mission the report's attic needs and did not attempt: reach a goal line through
# several joists of mixed heights and orientations. Low joists are climbed (the report's
# stages), high ones are gone around (sidestep until the joist's end is clear, then on);
# a joist is only ever climbed after JoistClimbable said it is under max_climb_height.
# Check it:  joistbt validate traverse_attic
# Run it:    joistbt run traverse_attic --world attic-low-high
name: traverse_attic
description: Walk to the goal line, climbing low joists and going around high ones.

include:
  - lib/climb.yaml

parameters:
  approach_distance:
    type: number
    default: 0.55
    minimum: 0.2
    maximum: 1.0
    doc: stop walking when a joist's near edge in the path is this close to the camera (m)
  path_half_width:
    type: number
    # the feet reach 0.24 m to each side; SidestepUntilClear stops when the joist's end is
    # 0.15 m past them (0.39 m): narrower here, so a joist gone around is out of the path
    # and is not taken up again (at 0.40 the two overlapped and the robot stood sidestepping)
    default: 0.32
    minimum: 0.1
    maximum: 1.5
    doc: a joist is in the path when its near edge crosses |y| <= this ahead (m)
  lane_half_width:
    type: number
    # an attic's joists run wall to wall: the robot goes around a short beam whose end lies
    # within 0.35 m of the path (the body then stands 0.39 m past that end), never around
    # the end of a long joist
    default: 0.85
    minimum: 0.0
    maximum: 10.0
    doc: farthest the body steps aside from the line the run started on to go around a
      joist too high to climb (m); a joist whose end lies farther out blocks the way
  min_line_height:
    type: number
    default: 0.05
    minimum: 0.0
    maximum: 0.4
    doc: perception keeps edge lines whose stripe is at least this high (m)

tree:
  sequence:
    name: TraverseAttic
    memory: false                # UpdatePerception runs first on every tick; the task decides
    children:
      - UpdatePerception
      - selector:
          name: UntilGoal
          memory: false          # the goal is checked before every tick of the crossing
          children:
            - sequence:
                name: AtGoal
                memory: true
                children:
                  - GoalReached
                  - SetOutcome: {outcome: reached_goal}
            - success_is_running:     # one joist dealt with: on to the next
                child:
                  sequence:
                    name: NextJoist
                    memory: true
                    children:
                      # back onto the line the run started on once a joist gone around
                      # is behind (stays put while one is beside)
                      - ReturnToPath
                      - selector:
                          name: WalkUntilJoistInPath
                          memory: false
                          children:
                            - JoistWithin: {distance_m: $approach_distance, corridor_m: $path_half_width}
                            - GoalReached
                            - WalkStraight: {distance_m: 0.0, stride_m: 0.10, perception_timeout_s: 4.0}
                      - selector:
                          name: ClimbOrGoAround
                          memory: true
                          children:
                            - GoalReached
                            - sequence:
                                name: GoAround
                                memory: true
                                children:
                                  - subtree: sidestep_past
                                  - WalkPast
                            - subtree: climb_over
                      # squaring up to a yawed joist turned the robot: face the goal again
                      - TurnToHeading: {heading_deg: 0.0}
