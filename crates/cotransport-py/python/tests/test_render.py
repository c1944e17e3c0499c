"""Pictures of the default mission from MuJoCo's offscreen renderer (EGL, no display): the
frames are not blank, the payload is in every one of them and moves between them (its pixels,
from MuJoCo's segmentation rendering, shift), the lost agent is drawn red only from its loss
on, and the filmstrip and the animation are whole image files of the size asked for. The
movement check reports no movement for the same instant rendered twice."""

from __future__ import annotations

import pathlib

import matplotlib.image
import numpy as np
import pytest
from PIL import Image

import cotransport as ct
import cotransport.render as render

#: Smallest shift of the payload's pixel centroid between two key frames, pixels (the payload
#: moves 0.5-2 m between them, tens of pixels at this size).
MOVES = 5.0


@pytest.fixture(scope="module")
def recorded() -> tuple[ct.Scenario, ct.Run]:
    scenario = ct.Scenario()
    return scenario, ct.run(scenario)


def centroid(mask: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean(), ys.mean()])


def red(frame: np.ndarray) -> int:
    """Pixels of the lost agent's colour."""
    r, g, b = (frame[..., c].astype(int) for c in range(3))
    return int(np.sum((r > 140) & (g < 90) & (b < 90)))


def test_key_frames_show_the_payload_moving(recorded) -> None:
    scenario, run = recorded
    keys = render.key_times(scenario)
    assert [c for _, c in keys] == ["start", "before the loss", "agent 0 lost at 10 s", "end"]
    times = [t for t, _ in keys]
    frames = render.frames(scenario, run, times)
    for f in frames:
        assert f.shape == (360, 480, 3) and f.dtype == np.uint8
        assert f.std() > 20, "blank frame"
        assert len(np.unique(f.reshape(-1, 3), axis=0)) > 500, "flat frame"
    masks = render.payload_pixels(scenario, run, times)
    for m in masks:
        assert 0.005 < m.mean() < 0.5, m.mean()
    shifts = [np.linalg.norm(centroid(a) - centroid(b)) for a, b in zip(masks, masks[1:])]
    assert min(shifts) > MOVES, shifts
    # Agent 0 is drawn red from its loss on, and only then.
    assert [red(f) > 200 for f in frames] == [False, False, True, True], [red(f) for f in frames]


def test_the_same_instant_twice_does_not_move(recorded) -> None:
    scenario, run = recorded
    a, b = render.payload_pixels(scenario, run, [5.0, 5.0])
    assert np.array_equal(a, b)
    assert np.linalg.norm(centroid(a) - centroid(b)) < MOVES


def test_the_filmstrip_is_one_png_of_four_frames(recorded, tmp_path: pathlib.Path) -> None:
    scenario, run = recorded
    out = render.filmstrip(scenario, tmp_path / "pictures" / "strip.png", run=run, width=320, height=240)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(out)
    assert image.shape[1] == 4 * 320 and image.shape[0] >= 240, image.shape
    assert image.std() > 0.05
    assert not list(out.parent.glob("*.partial"))


def test_the_animation_is_a_gif_of_the_whole_run(recorded, tmp_path: pathlib.Path) -> None:
    scenario, run = recorded
    out = render.animation(scenario, tmp_path / "mission.gif", run=run, fps=0.5, width=160, height=120)
    with Image.open(out) as gif:
        assert gif.format == "GIF" and gif.size == (160, 120)
        assert gif.n_frames == 16  # 0, 2, …, 30 s
        first = np.asarray(gif.convert("RGB"))
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB"))
    assert np.abs(first.astype(int) - last.astype(int)).mean() > 1.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"width": 0}, "width: 0 is not a whole number of pixels"),
        ({"height": 1.5}, "height: 1.5 is not a whole number of pixels"),
    ],
)
def test_bad_sizes_are_refused_naming_the_argument(recorded, kwargs, message) -> None:
    scenario, run = recorded
    with pytest.raises(ValueError, match=message):
        render.frames(scenario, run, [0.0], **kwargs)


def test_a_bad_frame_rate_is_refused(recorded, tmp_path: pathlib.Path) -> None:
    scenario, run = recorded
    with pytest.raises(ValueError, match="fps: 0"):
        render.animation(scenario, tmp_path / "x.gif", run=run, fps=0)
    assert not list(tmp_path.iterdir())
