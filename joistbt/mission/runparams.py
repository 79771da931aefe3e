"""Mission parameters that ``joistbt run`` reads itself, not only through a leaf's ``$name``.

A mission that declares one of these names hands its value to the run's joist detector,
so the declaration, every ``--set`` and the run check it against the same rule: a
finite number within the range the detector accepts (the crop window ahead ends where
the L515 sees, 9 m; a line-height filter above the crop's 0.4 m height keeps nothing).
"""

from __future__ import annotations

from joistbt.behaviours.base import Param

RUN_PARAMETERS: dict[str, Param] = {
    "crop_forward": Param("crop_forward", float, doc="the joist detector's crop window ahead, "
                          "m", minimum=0.1, maximum=9.0),
    "min_line_height": Param("min_line_height", float, doc="the joist detector's "
                             "line-height filter, m", minimum=0.0, maximum=0.4),
}
