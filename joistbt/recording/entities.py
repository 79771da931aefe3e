"""The entities of a run recording: their paths, rerun archetypes, how often each is logged
and what it shows (docs/records.md's table is printed from this list)."""

from __future__ import annotations

from dataclasses import dataclass

APP_ID = "joistbt"
SIM_TIME = "sim_time"  # the backend's clock (s): simulated time, or monotonic on hardware
TICK = "tick"  # the tree's tick number (0 during the standing calibration)
LOG_TIME = "log_time"  # rerun's wall-clock timeline: when a row was logged

WORLD = "world"
JOISTS = "world/joists"
CLUTTER = "world/clutter"
GOAL = "world/goal"
TRUE = "world/robot/true"
TRUE_BODY = "world/robot/true/body"
TRUE_LEGS = "world/robot/true/legs"
EST = "world/robot/estimated"
EST_BODY = "world/robot/estimated/body"
EST_LEGS = "world/robot/estimated/legs"
EST_JOIST = "world/robot/estimated/joist"
CAMERA = "world/robot/estimated/camera"
DEPTH = "world/robot/estimated/camera/depth"
CLOUD = "world/robot/estimated/cloud"
LINES_3D = "world/robot/estimated/lines"
DETECTED = "world/robot/estimated/detected_joist"
PATH_TRUE = "world/path/true"
PATH_EST = "world/path/estimated"
FOOTHOLDS = "world/plan/footholds"
SWINGS = "world/plan/swings"
GRID_RAW = "perception/grid/raw"
GRID_FILLED = "perception/grid/filled"
GRID_LINES = "perception/grid/filled/lines"
ESTIMATE = "perception/estimate"
TORQUE = "servos/torque"
TEMPERATURE = "servos/temperature"
TREE_GRAPH = "tree/graph"
TREE_TEXT = "tree/text"
BLACKBOARD = "tree/blackboard"
TREE_NODES = "tree/nodes"  # one child per node: tree/nodes/<label>
EVENTS = "events"
INFO = "run/info"
RESULT = "run/result"

ESTIMATE_SERIES = ("distance_m", "yaw_deg", "height_m")


@dataclass(frozen=True)
class Entity:
    """One entity: its path, the archetype logged there, how often, and what it shows."""

    path: str
    archetype: str
    rate: str  # static, tick, frame, paired frame, detection, motion, 1 s, change, end
    shows: str


ENTITIES: tuple[Entity, ...] = (
    Entity(WORLD, "ViewCoordinates", "static", "the world frame: x ahead of the start, z up (m)"),
    Entity(JOISTS, "Boxes3D", "static", "the world's joists (labelled with their height)"),
    Entity(CLUTTER, "Boxes3D", "static", "the world's clutter (boxes; cylinders by their "
                                         "bounding box)"),
    Entity(GOAL, "LineStrips3D", "static", "the goal line, when the world has one"),
    Entity(TRUE, "Transform3D", "tick", "the simulator's true body pose (base_link, 3D; "
                                        "simulator only)"),
    Entity(TRUE_LEGS, "LineStrips3D", "tick", "the legs from the servos' reported joints, "
                                              "on the true body (simulator)"),
    Entity(EST, "Transform3D", "tick", "the state estimator's pose of base_footprint "
                                       "(x, y, heading) in the world"),
    Entity(EST_LEGS, "LineStrips3D", "tick", "the same legs on the estimated body at its "
                                             "nominal standing height, when there is no "
                                             "true body (hardware)"),
    Entity(EST_JOIST, "LineStrips3D", "tick", "the joist the tree reads: the held estimate's "
                                              "near edge moved to the present pose (cleared "
                                              "when none)"),
    Entity(PATH_TRUE, "LineStrips3D", "1 s", "the true path so far, a point a second"),
    Entity(PATH_EST, "LineStrips3D", "1 s", "the estimated path so far, a point a second"),
    Entity(CAMERA, "Transform3D (+ Pinhole static)", "frame", "the camera pose the frame was "
                                                              "turned into points with; its "
                                                              "intrinsics"),
    Entity(DEPTH, "DepthImage", "frame", "each depth frame (mm), at its capture stamp; under "
                                         "the pinhole the viewer also shows it as points"),
    Entity(CLOUD, "Points3D", "frame", "the frame's points in base_footprint (every 8th pixel "
                                       "each way), coloured by height"),
    Entity(GRID_RAW, "Image", "paired frame", "the elevation grid as measured (top-down, "
                                              "far edge up, unknown cells black)"),
    Entity(GRID_FILLED, "Image", "paired frame", "the grid after the NaN fill"),
    Entity(GRID_LINES, "LineStrips2D", "paired frame", "the merged edge lines on the grid: "
                                                       "kept blue, rejected red, the chosen "
                                                       "near edge thick"),
    Entity(LINES_3D, "LineStrips3D", "paired frame", "the same lines in 3D at their heights, "
                                                     "seen from the capture pose"),
    Entity(DETECTED, "LineStrips3D", "detection", "the frame's joist estimate (near edge at "
                                                  "its height)"),
    Entity(ESTIMATE, "Scalars", "detection", "the estimate as time series: distance (m), "
                                             "yaw (deg), height (m)"),
    Entity(FOOTHOLDS, "Points3D", "motion", "where each planned step puts a foot down, in "
                                            "the world (from the estimated pose at its start)"),
    Entity(SWINGS, "LineStrips3D", "motion", "each lifted foot's planned path"),
    Entity(TORQUE, "Scalars", "tick", "the 18 servos' reported torques (N m)"),
    Entity(TEMPERATURE, "Scalars", "tick", "the servos' temperatures (deg C), when the "
                                           "backend reports them (the Dynamixel robot and the "
                                           "co-simulation; the PyBullet simulator has no "
                                           "thermal model)"),
    Entity(TREE_GRAPH, "GraphNodes + GraphEdges", "tick", "the tree laid out top-down, each "
                                                          "node coloured by its status"),
    Entity(TREE_TEXT, "TextDocument", "tick", "the tree as text: each node's status and its "
                                              "feedback message"),
    Entity(BLACKBOARD, "TextDocument", "tick", "the blackboard keys the ticked leaves read, "
                                               "their values and who reads them"),
    Entity(TREE_NODES + "/<node>", "StateChange", "change", "each node's status as a lane of "
                                                            "the state timeline"),
    Entity(EVENTS, "TextLog", "change", "the running leaf and its feedback, faults, lost "
                                        "sensors, the outcome"),
    Entity(INFO, "TextDocument", "static", "mission, world, backend and parameters (JSON)"),
    Entity(RESULT, "TextDocument", "end", "the run's result JSON (absent when the run was "
                                          "killed)"),
)
