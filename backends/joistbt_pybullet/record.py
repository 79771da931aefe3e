"""Third-person recording of a simulated run: RGB frames from a camera following the robot,
written as a GIF (Pillow) or an MP4 (OpenCV)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p

from joistbt.errors import JoistbtError


@dataclass(frozen=True)
class ChaseCamera:
    """Where the recording camera looks from: ``distance`` (m) from the body, ``yaw_deg``
    around it (0 = from behind, 90 = from the robot's left), ``pitch_deg`` down from level."""

    distance: float = 0.9
    yaw_deg: float = 60.0
    pitch_deg: float = 25.0
    width: int = 400
    height: int = 300
    fov_deg: float = 50.0


class Recorder:
    """Collects frames every ``every_s`` of simulated time when ``poll`` is called."""

    def __init__(self, backend: object, every_s: float = 0.1,
                 camera: ChaseCamera | None = None) -> None:
        self.backend = backend
        self.every_s = every_s
        self.camera = camera or ChaseCamera()
        self.frames: list[np.ndarray] = []
        self._next = 0.0
        self._target: np.ndarray | None = None

    def poll(self) -> None:
        """Grab a frame if one is due."""
        now = self.backend.now()  # type: ignore[attr-defined]
        if now + 1e-9 >= self._next:
            self._next = now + self.every_s
            self.frames.append(self.render())

    def render(self) -> np.ndarray:
        """One RGB frame (H, W, 3) looking at the robot's body (smoothed, so it does not shake)."""
        b = self.backend
        pos, orn = b.true_pose()  # type: ignore[attr-defined]
        yaw = p.getEulerFromQuaternion(orn)[2]
        target = np.array([pos[0], pos[1], 0.08])
        self._target = target if self._target is None else 0.8 * self._target + 0.2 * target
        cam = self.camera
        heading = yaw + math.pi + math.radians(cam.yaw_deg)
        pitch = math.radians(cam.pitch_deg)
        eye = self._target + cam.distance * np.array([math.cos(heading) * math.cos(pitch),
                                                      math.sin(heading) * math.cos(pitch),
                                                      math.sin(pitch)])
        c = b.client  # type: ignore[attr-defined]
        view = c.computeViewMatrix(eye.tolist(), self._target.tolist(), [0, 0, 1])
        proj = c.computeProjectionMatrixFOV(cam.fov_deg, cam.width / cam.height, 0.02, 20.0)
        img = c.getCameraImage(cam.width, cam.height, view, proj, renderer=p.ER_TINY_RENDERER,
                               flags=p.ER_NO_SEGMENTATION_MASK, lightDirection=[1, 1, 2],
                               shadow=1)
        rgba = np.asarray(img[2], dtype=np.uint8).reshape(cam.height, cam.width, 4)
        return rgba[:, :, :3].copy()

    def save(self, path: str | Path, fps: float | None = None) -> Path:
        """Write the frames as .gif or .mp4 (by suffix); the frame rate defaults to real time."""
        out = Path(path)
        if not self.frames:
            raise JoistbtError("no frames were recorded")
        fps = fps or 1.0 / self.every_s
        out.parent.mkdir(parents=True, exist_ok=True)
        if out.suffix.lower() == ".gif":
            from PIL import Image

            images = [Image.fromarray(f).quantize(colors=96, method=Image.Quantize.MEDIANCUT)
                      for f in self.frames]
            images[0].save(out, save_all=True, append_images=images[1:], loop=0,
                           duration=round(1000 / fps), optimize=True)
        elif out.suffix.lower() == ".mp4":
            import cv2

            h, w = self.frames[0].shape[:2]
            writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
            for f in self.frames:
                writer.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
            writer.release()
        else:
            raise JoistbtError(f"recording: expected a .gif or .mp4 file name, found '{out.name}'")
        return out
