"""Random attics for the experiments and ``joistbt worlds --attic``: runs of real joists.

An attic is 3-6 long joists across the path (1.6-2.4 m: too long to walk around), 0.4 or
0.6 m on centre (one spacing an attic, each gap off it by up to 1 cm), 3.5-9 cm wide, as
high as the attic's lumber (6-20 cm) within 1 cm, square to the path within the attic's
3 deg and each joist's 1 deg; in a quarter of them the last joists are a run at 10-25 deg.
Some have a short high beam on the open floor before or after the run (to go around), some
clutter in the bays between joists, off the path. The goal line lies past them all.

Attic ``index`` of ``seed`` is drawn from its own generator, so it is the same however many
attics are asked for. Every attic passes the world-file checks by construction: an item
that would stand in another is left out, and ``attic`` checks the whole world again.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from joistbt.experiments.missions import CLIMB_LIMIT_M
from joistbt.world import Clutter, Joist, NoiseSettings, RobotStart, World, layout_problems
from joistbt.world_text import world_text

JOISTS = (3, 6)  # long joists an attic, fewest and most
SPACINGS_M = (0.4, 0.6)  # on centre: 16 in and 24 in framing
JITTER_M = 0.01  # each gap off the attic's spacing by up to this
HEIGHT_M = (0.06, 0.20)  # the attic's lumber, above the floor boards
HEIGHT_SPREAD_M = 0.01  # each joist off the attic's height by up to this
WIDTH_M = (0.035, 0.09)
LENGTH_M = (1.6, 2.4)
OFFSET_M = 0.2  # a joist's middle lies up to this far along it from the path line
SQUARE_DEG = 3.0  # the attic off square to the path by up to this
JOIST_DEG = 1.0  # each joist off the attic by up to this
RUN_DEG = (10.0, 25.0)  # a yawed run's angle, either way
RUN_SHARE = 0.25
BEAM_SHARE = 0.3
BEAM_HEIGHT_M = (0.15, 0.20)
BEAM_LENGTH_M = (0.5, 0.8)  # its nearer end within 0.35 m of the path: inside the lane
BEAM_WIDTH_M = (0.05, 0.09)
OPEN_M = (0.9, 1.1)  # open floor between a beam and the run
FIRST_M = (0.9, 1.3)  # the first near face ahead of the start, along the path
CLUTTER_SHARE = 0.5
CLUTTER_MOST = 3
CLUTTER_OFF_PATH_M = (0.5, 0.8)  # how far to the side of the path an item stands
GOAL_PAST_M = (0.5, 0.7)  # the goal line past the last far face
PATH_HALF_M = 0.6  # the path's half width: how far beside it a robot may pass
NOISE = NoiseSettings(depth_std_at_1m=0.0025, dropout=0.005, reflections=0.2,
                      flying_pixels=0.3)  # as the built-in attics
LATENCY_S = 0.35


@dataclass(frozen=True)
class Attic:
    """One random attic: its world, its spacing (m) and each joist's kind ("joist", a long
    one of the run, or "beam")."""

    seed: int
    index: int
    spacing: float
    world: World
    kinds: tuple[str, ...]

    @property
    def expected(self) -> tuple[str, ...]:
        """Per joist, what the robot should do: "climb" (under the 0.14 m climb threshold),
        "around" (a beam over it) or "blocked" (a long joist over it: no way on)."""
        return self.wants(CLIMB_LIMIT_M)

    def wants(self, climb_limit: float) -> tuple[str, ...]:
        """``expected`` for a robot that climbs joists under ``climb_limit`` (m)."""
        return tuple("climb" if j.height < climb_limit else
                     "around" if kind == "beam" else "blocked"
                     for j, kind in zip(self.world.joists, self.kinds, strict=True))

    @property
    def gaps(self) -> tuple[float, ...]:
        """Per joist, the floor (m) between its far face and the next one's near face along
        the path line, square to the next (what the robot measures once squared up to it);
        inf after the last."""
        js = self.world.joists
        out = []
        for a, b in itertools.pairwise(js):
            along = _near_face(b) - (_crossing(a) + (a.width / 2) / math.cos(a.yaw))
            out.append(along * math.cos(b.yaw))
        return (*out, math.inf)

    @property
    def passable(self) -> bool:
        """Whether the goal can be reached: no long joist over the climb threshold."""
        return "blocked" not in self.expected

    @property
    def file_name(self) -> str:
        return f"{self.world.name}.yaml"

    def text(self) -> str:
        """The world file, headed by what the attic is and what each joist asks for."""
        head = [f"A random attic: `joistbt worlds --attic --seed {self.seed}`, attic "
                f"{self.index} (joistbt.experiments.attics).", ""]
        for i, (j, want) in enumerate(zip(self.world.joists, self.expected, strict=True)):
            head.append(f"joists[{i}]: {self.kinds[i]}, {j.height * 100:.1f} cm high, "
                        f"{j.width * 100:.1f} cm wide, {j.length:.2f} m long, "
                        f"{math.degrees(j.yaw):+.1f} deg: {want}")
        return world_text(self.world, head)


def _deg(rng: np.random.Generator, half: float) -> float:
    return float(rng.uniform(-half, half))


def _rounded(x: float, y: float, yaw_deg: float, height: float, width: float,
             length: float) -> Joist:
    """A joist as a file writes it: millimetres and tenths of a degree."""
    return Joist(round(x, 3), round(y, 3), math.radians(round(yaw_deg, 1)), round(height, 3),
                 round(width, 3), round(length, 3))


def _crossing(j: Joist) -> float:
    """Where the joist's centre line crosses the path line y = 0 (m, world x)."""
    return j.x + j.y * math.tan(j.yaw)


def _near_face(j: Joist) -> float:
    """Where the joist's near face crosses the path line y = 0 (m, world x)."""
    return _crossing(j) - (j.width / 2) / math.cos(j.yaw)


def _far_face(j: Joist) -> float:
    """The farthest x of the joist's far face within the path's half width of y = 0."""
    return (_crossing(j) + (j.width / 2) / math.cos(j.yaw)
            + PATH_HALF_M * abs(math.tan(j.yaw)))


def _line_gap(a: Joist, b: Joist) -> float:
    """A lower bound (m) on the distance between two joists' centre lines (segments): the
    least distance of either's ends from the other's line, when neither crosses the other."""
    def ends(j: Joist) -> list[tuple[float, float]]:
        _, (bx, by) = j.axes()
        h = j.length / 2
        return [(j.x + h * bx, j.y + h * by), (j.x - h * bx, j.y - h * by)]

    def across(j: Joist, p: tuple[float, float]) -> float:
        (ax, ay), _ = j.axes()
        return (p[0] - j.x) * ax + (p[1] - j.y) * ay

    from_a = [across(a, p) for p in ends(b)]
    from_b = [across(b, p) for p in ends(a)]
    if min(from_a) <= 0.0 or max(from_b) >= 0.0:  # b's ends beyond a, a's ends before b
        return 0.0
    return min(min(from_a), -max(from_b))


@dataclass(frozen=True)
class _Timber:
    """A long joist's drawn size (m) and where its middle lies along it from the path."""

    width: float
    length: float
    along: float

    def placed(self, crossing: float, yaw_deg: float, height: float) -> Joist:
        """The joist with its centre line crossing the path at x ``crossing``."""
        yaw = math.radians(yaw_deg)
        return _rounded(crossing - self.along * math.sin(yaw), self.along * math.cos(yaw),
                        yaw_deg, height, self.width, self.length)


def _timber(rng: np.random.Generator) -> _Timber:
    return _Timber(float(rng.uniform(*WIDTH_M)), float(rng.uniform(*LENGTH_M)),
                   float(rng.uniform(-OFFSET_M, OFFSET_M)))


def _beam(rng: np.random.Generator, near: float) -> Joist:
    """A short high beam whose near face crosses the path ``near`` m ahead, across it."""
    length = float(rng.uniform(*BEAM_LENGTH_M))
    width = float(rng.uniform(*BEAM_WIDTH_M))
    yaw = math.radians(_deg(rng, SQUARE_DEG))
    side = 1.0 if rng.random() < 0.5 else -1.0
    y = side * float(rng.uniform(0.05, length / 2 - 0.1))  # the path lies across it
    x = near + (width / 2) / math.cos(yaw) - y * math.tan(yaw)
    return _rounded(x, y, math.degrees(yaw), float(rng.uniform(*BEAM_HEIGHT_M)), width,
                    length)


def _run(rng: np.random.Generator, front: float, count: int, spacing: float) -> list[Joist]:
    """The long joists, the first near face crossing the path at ``front``."""
    lumber = float(rng.uniform(*HEIGHT_M))
    square = _deg(rng, SQUARE_DEG)
    yawed_from = int(rng.integers(1, count - 1)) if rng.random() < RUN_SHARE else count
    run = (1.0 if rng.random() < 0.5 else -1.0) * float(rng.uniform(*RUN_DEG))
    joists: list[Joist] = []
    for k in range(count):
        yaw_deg = (square if k < yawed_from else run) + _deg(rng, JOIST_DEG)
        height = float(np.clip(lumber + rng.uniform(-HEIGHT_SPREAD_M, HEIGHT_SPREAD_M),
                               *HEIGHT_M))
        timber = _timber(rng)
        if not joists:  # its near face at ``front``
            crossing = front + (timber.width / 2) / math.cos(math.radians(yaw_deg))
            joists.append(timber.placed(crossing, yaw_deg, height))
            continue
        prev = joists[-1]
        gap = spacing + float(rng.uniform(-JITTER_M, JITTER_M))
        crossing = _crossing(prev) + gap / math.cos(prev.yaw)
        j = timber.placed(crossing, yaw_deg, height)
        while k == yawed_from and _line_gap(prev, j) < gap:  # a turn: its ends as far apart
            crossing += 0.01
            j = timber.placed(crossing, yaw_deg, height)
        joists.append(j)
    return joists


def _clutter(rng: np.random.Generator, joists: list[Joist], placed: list[Clutter]) -> list[Clutter]:
    """Up to CLUTTER_MOST items in the bays between parallel joists, off the path; an item
    that would stand in a joist or another item is left out (its draws still taken)."""
    bays = [k for k in range(len(joists) - 1)
            if abs(joists[k].yaw - joists[k + 1].yaw) < math.radians(2 * JOIST_DEG + 0.2)]
    if not bays or rng.random() >= CLUTTER_SHARE:
        return placed
    for _ in range(int(rng.integers(1, CLUTTER_MOST + 1))):
        k = int(rng.choice(bays))
        a, b = joists[k], joists[k + 1]
        side = 1.0 if rng.random() < 0.5 else -1.0
        y = side * float(rng.uniform(*CLUTTER_OFF_PATH_M))
        middle = sum(_crossing(j) - y * math.tan(j.yaw) for j in (a, b)) / 2
        if rng.random() < 0.5:
            size = (float(rng.uniform(0.05, 0.12)), float(rng.uniform(0.05, 0.12)),
                    float(rng.uniform(0.03, 0.08)))
            item = Clutter("box", round(middle, 3), round(y, 3),
                           math.radians(round(_deg(rng, 90.0), 1)),
                           size=(round(size[0], 3), round(size[1], 3), round(size[2], 3)))
        else:
            item = Clutter("cylinder", round(middle, 3), round(y, 3),
                           radius=round(float(rng.uniform(0.02, 0.05)), 3),
                           height=round(float(rng.uniform(0.03, 0.10)), 3))
        ends_ok = all(abs((item.x - j.x) * -math.sin(j.yaw) + (item.y - j.y) * math.cos(j.yaw))
                      <= j.length / 2 - 0.15 for j in (a, b))
        if ends_ok and not layout_problems(World("candidate", tuple(joists),
                                                 clutter=(*placed, item))):
            placed.append(item)
    return placed


def attic(seed: int, index: int) -> Attic:
    """Attic ``index`` of ``seed``: valid, or a RuntimeError naming what is wrong (a bug)."""
    rng = np.random.default_rng([seed, 17, index])
    count = int(rng.integers(JOISTS[0], JOISTS[1] + 1))
    spacing = float(rng.choice(SPACINGS_M))
    beam_at = ("before" if rng.random() < 0.5 else "after") if rng.random() < BEAM_SHARE \
        else None
    front = float(rng.uniform(*FIRST_M))
    before: list[Joist] = []
    if beam_at == "before":
        before = [_beam(rng, front)]
        front = _far_face(before[0]) + float(rng.uniform(*OPEN_M))
    joists = _run(rng, front, count, spacing)
    after: list[Joist] = []
    if beam_at == "after":
        after = [_beam(rng, _far_face(joists[-1]) + float(rng.uniform(*OPEN_M)))]
    clutter = _clutter(rng, joists, [])
    every = (*before, *joists, *after)
    goal = round(_far_face(every[-1]) + float(rng.uniform(*GOAL_PAST_M)), 3)
    kinds = ("beam",) * len(before) + ("joist",) * len(joists) + ("beam",) * len(after)
    name = f"attic-{seed}-{index:03d}"
    beam = f", a beam {beam_at} the run" if beam_at else ""
    yawed = [math.degrees(j.yaw) for j in joists if abs(j.yaw) > math.radians(5)]
    run = f", the last {len(yawed)} at {np.mean(yawed):+.0f} deg" if yawed else ""
    things = (f", {len(clutter)} clutter item{'s' if len(clutter) > 1 else ''}" if clutter
              else "")
    low, high = (round(f(j.height for j in joists) * 100) for f in (min, max))
    world = World(name=name, joists=every, robot=RobotStart(), clutter=tuple(clutter),
                  goal_x=goal, noise=NOISE, latency_s=LATENCY_S,
                  description=(f"Random attic: {count} joists {spacing:.1f} m on centre, "
                               f"{low if low == high else f'{low}-{high}'} cm high"
                               f"{run}{beam}{things}"))
    problems = layout_problems(world)
    if problems:
        raise RuntimeError(f"{name}: the attic generator made a world the loader refuses: "
                           + "; ".join(problems))
    return Attic(seed, index, spacing, world, kinds)


def attics(count: int, seed: int) -> list[Attic]:
    """The first ``count`` attics of ``seed``."""
    return [attic(seed, i) for i in range(count)]
