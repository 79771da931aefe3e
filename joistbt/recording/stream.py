"""Where a recording goes: a .rrd file, a live viewer, or both; and the viewer's layout.

A live view is one of three things. ``--view`` streams to the viewer already listening on
127.0.0.1:9876 if there is one; else, with a display, it spawns rerun's native viewer, and
without one (a robot's computer, CI) it serves the recording over gRPC on 127.0.0.1 for a
viewer to connect to (``rerun --connect URL``). ``--view URL`` streams to a viewer that is
already running elsewhere, e.g. ``rerun+http://laptop:9876/proxy`` from the robot.
"""

from __future__ import annotations

import os
import shutil
import socket
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from joistbt.errors import JoistbtError
from joistbt.recording import entities as E

DEFAULT_PORT = 9876
BATCHER_TICK_S = 0.2  # rerun's batcher sends what was logged to the sinks this often (s)
URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")


def rerun_executable() -> str:
    """The ``rerun`` viewer the SDK installed beside this Python (or the one on PATH)."""
    beside = Path(sys.executable).with_name("rerun")
    exe = str(beside) if beside.exists() else shutil.which("rerun")
    if exe is None:
        raise JoistbtError("the live view and replay need rerun's viewer: "
                           "pip install 'joistbt[viewer]'")
    return exe


def has_display(env: Mapping[str, str] | None = None) -> bool:
    """Whether a native viewer window can open (an X11 or Wayland display is set)."""
    environ: Mapping[str, str] = os.environ if env is None else env
    return bool(environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"))


@dataclass(frozen=True)
class LiveView:
    """How ``--view`` streams: ``spawn`` a native viewer, ``serve`` gRPC, or ``connect``."""

    mode: str  # spawn, serve, connect
    url: str  # the viewer's or the server's gRPC URL


def live_view(target: str | None, env: dict[str, str] | None = None,
              port: int = DEFAULT_PORT) -> LiveView | None:
    """The live view ``--view [URL]`` asks for: None (no view), "" (this machine), or a URL."""
    if target is None:
        return None
    if target:
        if not target.startswith(URL_SCHEMES) or not target.rstrip("/").endswith("/proxy"):
            raise JoistbtError(f"--view: expected a viewer URL like "
                               f"rerun+http://HOST:{DEFAULT_PORT}/proxy, found '{target}'")
        return LiveView("connect", target)
    url = f"rerun+http://127.0.0.1:{port}/proxy"
    if listening(port):  # a viewer (or a run serving one) is already there: stream to it
        return LiveView("connect", url)
    return LiveView("spawn" if has_display(env) else "serve", url)


def listening(port: int, host: str = "127.0.0.1") -> bool:
    """Whether something accepts connections on ``host:port`` (a running viewer)."""
    with socket.socket() as s:
        s.settimeout(0.5)
        return s.connect_ex((host, port)) == 0


def blueprint() -> Any:
    """The viewer's default layout: the 3D world beside the depth frame and the grid, the tree
    as a graph with its text and blackboard, the torques and estimates, the status lanes."""
    import rerun.blueprint as rrb

    eye = rrb.EyeControls3D(position=[0.0, 0.6, 0.4], look_target=[0.7, 0.0, 0.05],
                            eye_up=[0.0, 0.0, 1.0], tracking_entity=E.EST)
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                # the depth frame's own points (dense, to the horizon) stay in its 2D view;
                # the 3D view shows the sparser cloud coloured by height
                rrb.Spatial3DView(origin=E.WORLD, name="world", eye_controls=eye,
                                  contents=["+ $origin/**", f"- /{E.DEPTH}"]),
                rrb.Horizontal(
                    rrb.Spatial2DView(origin=E.CAMERA, name="depth frame"),
                    rrb.Spatial2DView(origin=E.GRID_RAW, name="grid as measured"),
                    rrb.Spatial2DView(origin=E.GRID_FILLED, name="grid filled, lines"),
                ),
                row_shares=[3, 2],
            ),
            rrb.Vertical(
                rrb.GraphView(origin=E.TREE_GRAPH, name="tree"),
                rrb.Tabs(
                    rrb.TextDocumentView(origin=E.TREE_TEXT, name="tree (text)"),
                    rrb.TextDocumentView(origin=E.BLACKBOARD, name="blackboard"),
                    rrb.StateTimelineView(origin=E.TREE_NODES, name="node status"),
                    rrb.TextLogView(origin=E.EVENTS, name="events"),
                ),
                rrb.Tabs(
                    rrb.TimeSeriesView(origin=E.TORQUE, name="servo torque (N m)"),
                    rrb.TimeSeriesView(origin=E.ESTIMATE, name="joist estimate"),
                    rrb.TimeSeriesView(origin=E.TEMPERATURE, name="servo temperature (C)"),
                ),
                row_shares=[3, 2, 2],
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=E.SIM_TIME),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


def open_stream(path: Path | None, view: LiveView | None, recording_id: str | None = None
                ) -> Any:
    """A RecordingStream writing to ``path`` and/or streaming to ``view``, layout included."""
    try:
        import rerun as rr
    except ImportError as exc:
        raise JoistbtError("recording a run needs the rerun SDK: "
                           "pip install 'joistbt[viewer]'") from exc
    rec = rr.RecordingStream(E.APP_ID, recording_id=recording_id,
                             batcher_config=rr.ChunkBatcherConfig(flush_tick=BATCHER_TICK_S))
    sinks: list[Any] = []
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with path.open("wb"):
                pass
        except OSError as exc:
            raise JoistbtError(f"--record: cannot write '{path}' ({exc.strerror})") from exc
        sinks.append(rr.FileSink(str(path)))
    if view is not None:
        if view.mode == "spawn":  # the viewer beside this Python, whatever PATH says
            rr.Viewer.spawn(port=int(view.url.rsplit(":", 1)[1].split("/")[0]),
                            executable_path=rerun_executable(), hide_welcome_screen=True)
            sinks.append(rr.GrpcSink(view.url))
        elif view.mode == "serve":
            port = int(view.url.rsplit(":", 1)[1].split("/")[0])
            sinks.append(rr.GrpcServerSink(bind_ip="127.0.0.1", port=port))
        else:
            sinks.append(rr.GrpcSink(view.url))
    try:
        rec.set_sinks(*sinks, default_blueprint=blueprint())
    except RuntimeError as exc:  # e.g. the port taken between the check and the bind
        where = f"--view {view.url}" if view is not None else f"--record {path}"
        raise JoistbtError(f"{where}: {str(exc).splitlines()[0]}") from exc
    return rec
