"""The climb's leg groups by index (``LEG_NAMES`` order) and the crawl's step orders."""

from __future__ import annotations

from joistbt.locomotion.geometry import LEG_NAMES

_L = {name: k for k, name in enumerate(LEG_NAMES)}
FRONT = (_L["left_front"], _L["right_front"])
MIDDLE = (_L["left_middle"], _L["right_middle"])
BACK = (_L["left_back"], _L["right_back"])
STEP_ORDER = (_L["right_back"], _L["left_back"], _L["right_middle"], _L["left_middle"],
              _L["right_front"], _L["left_front"])
# the same back to front, left before right: crawl cycles alternate the two, as a fixed side
# first turned the body a few degrees one way over a stage
MIRRORED_ORDER = (_L["left_back"], _L["right_back"], _L["left_middle"], _L["right_middle"],
                  _L["left_front"], _L["right_front"])
