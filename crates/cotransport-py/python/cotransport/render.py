"""Pictures of a mission: MuJoCo's offscreen renderer draws a finished run in its exported scene.

The payload's recorded path (``Run.trajectory``) is replayed kinematically in the scene of
``Scenario.to_mjcf()`` (vehicles, rotors, gripper rods, the payload's inertia box) and drawn from
one fixed camera that sees the whole path, with the path flown so far as a trail; a lost agent
turns red from its loss on. Under gravity a floor is drawn below the path.

- ``filmstrip(scenario, out)``: four frames side by side (start, just before the loss, after the
  loss, end; without a loss the start, a third, two thirds and the end) as one PNG;
- ``animation(scenario, out)``: the whole run as a GIF;
- ``frames(scenario, run, times)``: the frames as ``(height, width, 3)`` ``uint8`` arrays, and
  ``payload_pixels`` the payload's pixels in each (MuJoCo's segmentation rendering).

Needs MuJoCo's and Matplotlib's Python packages (``pip install "cotransport[render]"``) and an
OpenGL that works without a display: EGL (Debian's ``libegl1`` and ``libgl1-mesa-dri``, the
default here) or OSMesa (``MUJOCO_GL=osmesa``, Debian's ``libosmesa6``). ``MUJOCO_GL`` set
before the first import of ``mujoco`` chooses; this module sets ``egl`` when it is unset.
"""

from __future__ import annotations

import math
import os
import pathlib
from collections.abc import Callable, Sequence
from typing import Any, Optional, Union

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import cotransport as ct  # noqa: E402

__all__ = ["animation", "filmstrip", "frames", "key_times", "payload_pixels"]

_Path = Union[str, "os.PathLike[str]"]

#: A lost agent's colour (RGBA).
LOST_RGBA = (0.85, 0.15, 0.12, 1.0)
#: The trail of the path flown (RGBA) and its width, m.
TRAIL_RGBA = (0.95, 0.55, 0.05, 1.0)
TRAIL_WIDTH = 0.015
#: Camera: azimuth and elevation (degrees) and the margin around the path and the team.
AZIMUTH, ELEVATION, MARGIN = 135.0, -24.0, 0.62
#: Under gravity the floor's height below the lowest point of the team's path, m.
FLOOR_BELOW = 0.8


def _spec(scenario: ct.Scenario) -> Any:
    """The exported scene with a sky to draw against."""
    spec = mujoco.MjSpec.from_string(scenario.to_mjcf())
    spec.add_texture(
        name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.62, 0.75, 0.92], rgb2=[0.97, 0.98, 1.0], width=256, height=256,
    )
    return spec


def _losses(scenario: ct.Scenario) -> list[tuple[float, int]]:
    """Each agent-loss event's time (s) and agent, in time order."""
    return sorted(
        (float(e["at"]), int(e["agent"]))
        for e in scenario.to_dict()["events"]
        if e["kind"] == "agent-loss"
    )


def key_times(scenario: ct.Scenario) -> list[tuple[float, str]]:
    """The filmstrip's four times (s) and captions: start, just before the first loss, two
    seconds after it (or half-way to the end, if sooner), end; without a loss the start, a
    third, two thirds and the end."""
    end = scenario.duration
    losses = _losses(scenario)
    if not losses:
        return [(0.0, "start"), (end / 3, "a third"), (2 * end / 3, "two thirds"), (end, "end")]
    at, agent = losses[0]
    after = min(at + 2.0, (at + end) / 2)
    return [
        (0.0, "start"),
        (max(0.0, at - 0.1), "before the loss"),
        (after, f"agent {agent} lost at {at:g} s"),
        (end, "end"),
    ]


def _check_size(width: int, height: int) -> None:
    for name, value in (("width", width), ("height", height)):
        if not isinstance(value, int) or isinstance(value, bool) or not 16 <= value <= 4096:
            raise ValueError(f"{name}: {value!r} is not a whole number of pixels from 16 to 4096")


class _Scene:
    """The scene of a run and what draws it: model, data, renderer and camera."""

    def __init__(
        self, scenario: ct.Scenario, trajectory: dict[str, np.ndarray], width: int, height: int, shadows: bool
    ):
        _check_size(width, height)
        self.scenario = scenario
        self.t = trajectory["t"]
        self.p = np.stack([trajectory[f"p_{c}"] for c in "xyz"], axis=1)
        self.q = np.stack([trajectory[f"q_{c}"] for c in "wxyz"], axis=1)
        spec = _spec(scenario)
        model = spec.compile()
        # The team's reach about P_s per axis: its farthest geoms, from a forward pass at the start.
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, 0)
        mujoco.mj_forward(model, data)
        reach = np.max(np.abs(data.geom_xpos - data.qpos[:3]), axis=0) + 0.2
        low, high = self.p.min(axis=0) - reach, self.p.max(axis=0) + reach
        if model.opt.gravity[2] != 0.0:
            spec.add_texture(
                name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                rgb1=[0.86, 0.87, 0.88], rgb2=[0.76, 0.78, 0.80], width=512, height=512,
            )
            grid = spec.add_material(name="grid", texrepeat=[12, 12], reflectance=0.05)
            grid.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
            centre = (low + high) / 2
            half = float(np.max(high - low))
            spec.worldbody.add_geom(
                type=mujoco.mjtGeom.mjGEOM_PLANE, pos=[centre[0], centre[1], low[2] - FLOOR_BELOW],
                size=[2 * half, 2 * half, 0.1], material="grid", contype=0, conaffinity=0,
            )
            model = spec.compile()
        model.vis.headlight.ambient[:] = 0.45
        model.vis.headlight.diffuse[:] = 0.55
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        if not shadows:
            # Shadows (and multisampling) are most of a software renderer's time per frame.
            model.vis.quality.shadowsize = 0
            model.vis.quality.offsamples = 0
        self.model = model
        self.data = mujoco.MjData(model)
        self.renderer = mujoco.Renderer(model, height, width)
        self.camera = mujoco.MjvCamera()
        self.camera.lookat[:] = (low + high) / 2
        self.camera.azimuth, self.camera.elevation = AZIMUTH, ELEVATION
        fovy = math.radians(model.vis.global_.fovy)
        self.camera.distance = MARGIN * float(np.linalg.norm(high - low)) / 2 / math.tan(fovy / 2)
        self.base_rgba = model.geom_rgba.copy()
        self.losses = _losses(scenario)
        self.agent_geoms = [
            np.flatnonzero(model.geom_bodyid == model.body(f"agent{i}").id) for i in range(scenario.agents)
        ]
        self.payload_geoms = np.flatnonzero(model.geom_bodyid == model.body("payload").id)

    def close(self) -> None:
        self.renderer.close()

    def _pose(self, time: float) -> int:
        """Puts the scene at the recorded tick nearest `time`; that tick's index."""
        k = int(np.clip(np.searchsorted(self.t, time - 1e-9), 0, len(self.t) - 1))
        self.data.qpos[:3], self.data.qpos[3:7] = self.p[k], self.q[k]
        self.data.qvel[:] = 0.0
        self.model.geom_rgba[:] = self.base_rgba
        for at, agent in self.losses:
            if self.t[k] >= at - 1e-9:
                self.model.geom_rgba[self.agent_geoms[agent]] = LOST_RGBA
        mujoco.mj_forward(self.model, self.data)
        return k

    def _trail(self, k: int, segments: int = 120) -> None:
        """The path of P_s up to tick `k` as capsules added to the scene."""
        scene = self.renderer.scene
        idx = np.unique(np.linspace(0, k, min(segments, k) + 1).astype(int)) if k > 0 else np.array([0])
        for a, b in zip(idx[:-1], idx[1:]):
            if scene.ngeom >= scene.maxgeom:
                break
            g = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
                                np.array(TRAIL_RGBA, dtype=np.float32))
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, TRAIL_WIDTH, self.p[a], self.p[b])
            scene.ngeom += 1

    def render(self, time: float) -> np.ndarray:
        k = self._pose(time)
        self.renderer.update_scene(self.data, camera=self.camera)
        self._trail(k)
        return self.renderer.render().copy()

    def segment(self, time: float) -> np.ndarray:
        """Per pixel, whether it shows the payload (MuJoCo's segmentation rendering)."""
        self._pose(time)
        self.renderer.enable_segmentation_rendering()
        try:
            self.renderer.update_scene(self.data, camera=self.camera)
            ids = self.renderer.render()
        finally:
            self.renderer.disable_segmentation_rendering()
        geom = ids[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
        return geom & np.isin(ids[..., 0], self.payload_geoms)


def _draw(
    scenario: ct.Scenario, run: Optional[Any], times: Optional[Sequence[float]], width: int, height: int,
    shadows: bool, draw: Callable[[_Scene, float], np.ndarray],
) -> list[np.ndarray]:
    """`draw` of `run` (default: ``cotransport.run`` of the scenario) at each of `times`
    (default: ``key_times``), in one scene."""
    times = [t for t, _ in key_times(scenario)] if times is None else list(times)
    trajectory = (run if run is not None else ct.run(scenario)).trajectory
    scene = _Scene(scenario, trajectory, width, height, shadows)
    try:
        return [draw(scene, t) for t in times]
    finally:
        scene.close()


def frames(
    scenario: Optional[ct.Scenario] = None,
    run: Optional[Any] = None,
    times: Optional[Sequence[float]] = None,
    width: int = 480,
    height: int = 360,
    shadows: bool = True,
) -> list[np.ndarray]:
    """The frames (``(height, width, 3)`` ``uint8``) of `run` (default: ``cotransport.run`` of
    the scenario, itself the default mission by default) at `times` (s; default: the
    filmstrip's ``key_times``); without `shadows` a frame costs a software renderer about a
    quarter of the time."""
    return _draw(ct.Scenario(scenario), run, times, width, height, shadows, _Scene.render)


def payload_pixels(
    scenario: Optional[ct.Scenario] = None,
    run: Optional[Any] = None,
    times: Optional[Sequence[float]] = None,
    width: int = 480,
    height: int = 360,
) -> list[np.ndarray]:
    """Per frame of ``frames`` (same arguments), a ``(height, width)`` boolean mask of the
    pixels that show the payload."""
    return _draw(ct.Scenario(scenario), run, times, width, height, False, _Scene.segment)


def filmstrip(
    scenario: Optional[ct.Scenario] = None,
    out: _Path = "filmstrip.png",
    run: Optional[Any] = None,
    width: int = 480,
    height: int = 360,
) -> pathlib.Path:
    """Writes the four ``key_times`` frames of `run` side by side, captioned with their times,
    as one PNG at `out` (written whole or not at all); returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenario = ct.Scenario(scenario)
    keys = key_times(scenario)
    images = frames(scenario, run, [t for t, _ in keys], width, height)
    dpi = 100
    fig, axes = plt.subplots(1, len(images), figsize=(len(images) * width / dpi, (height + 40) / dpi), dpi=dpi)
    for ax, image, (t, caption) in zip(axes, images, keys):
        ax.imshow(image)
        ax.set_title(f"t = {t:.1f} s: {caption}", fontsize=10)
        ax.set_axis_off()
    fig.subplots_adjust(left=0.005, right=0.995, bottom=0.005, top=0.9, wspace=0.02)
    return _save(fig, out, "png")


def animation(
    scenario: Optional[ct.Scenario] = None,
    out: _Path = "mission.gif",
    run: Optional[Any] = None,
    fps: float = 10.0,
    width: int = 320,
    height: int = 240,
) -> pathlib.Path:
    """Writes the whole of `run` as a GIF played in real time, `fps` frames per second (one
    frame per ``1/fps`` s of the mission, without shadows), written whole or not at all;
    returns its path."""
    from PIL import Image

    scenario = ct.Scenario(scenario)
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps: {fps} is not a positive number of frames per second")
    times = np.arange(0.0, scenario.duration + 1e-9, 1.0 / fps)
    images = [Image.fromarray(f) for f in frames(scenario, run, times, width, height, shadows=False)]
    return _write_whole(
        out,
        lambda path: images[0].save(
            path, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0
        ),
    )


def _save(fig: Any, out: _Path, fmt: str) -> pathlib.Path:
    import matplotlib.pyplot as plt

    try:
        return _write_whole(out, lambda path: fig.savefig(path, format=fmt, metadata={"Software": None}))
    finally:
        plt.close(fig)


def _write_whole(out: _Path, write: Callable[[pathlib.Path], Any]) -> pathlib.Path:
    """Writes `out` through `write` into a ``.partial`` file beside it, renamed only once whole."""
    target = pathlib.Path(out)
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.with_name(target.name + ".partial")
    try:
        write(partial)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    partial.replace(target)
    return target
