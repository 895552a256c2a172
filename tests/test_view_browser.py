"""The exported scene in a real headless browser (Chromium): is the robot drawn, and does it move?

Skipped when Chromium is missing (``make test`` installs it when it can: apt-get install chromium).
"""

from __future__ import annotations

import contextlib
import io

import numpy as np
import pytest

from sixplusthree.view.screenshot import colour_pixel_count, find_chromium, load_rgb

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(
        find_chromium() is None,
        reason="headless Chromium not found: install it with `apt-get install chromium` (make test does when run as root)",
    ),
]

# URDF materials (xacro/parts.xacro) and the viewer's highlight colour, RGB in [0, 1]
PLATFORM_BLUE = (0.20, 0.45, 0.85)
MOTOR_ORANGE = (0.85, 0.45, 0.10)
HIGHLIGHT_MAGENTA = (1.0, 0.0, 1.0)


def _scene_only(img: np.ndarray) -> np.ndarray:
    """The picture with the colour key (lower left, with a magenta and a blue swatch of its own) painted white."""
    out = img.copy()
    out[-200:, :460] = 255
    return out


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    """Screenshots through the command line (in process): reference, a 60 deg tilt, a colliding torsion."""
    from sixplusthree.cli import main

    d = tmp_path_factory.mktemp("shots")
    cases = {
        "reference": [],
        "tilt": ["--rpy-deg", "0", "60", "0"],
        "torsion": ["--rpy-deg", "0", "0", "90"],
    }
    out = {}
    for name, extra in cases.items():
        png = d / f"{name}.png"
        with contextlib.redirect_stdout(io.StringIO()) as stdout:
            assert main(["view", *extra, "--png", str(png)]) == 0
        assert f"wrote {png}" in stdout.getvalue()
        out[name] = (_scene_only(load_rgb(png)), stdout.getvalue())
    return out


def test_screenshot_has_the_window_size_and_the_robot_colours(shots):
    for name in ("reference", "tilt"):
        img, _ = shots[name]
        assert img.shape == (900, 1200, 3)
        assert colour_pixel_count(img, PLATFORM_BLUE) > 1000, name  # the platform triangle
        assert colour_pixel_count(img, MOTOR_ORANGE) > 5000, name  # nine motor housings
        assert colour_pixel_count(img, HIGHLIGHT_MAGENTA) == 0, name  # nothing collides
        # not a blank page: the background is light, the carbon links are dark
        assert (img.max(axis=-1) < 80).sum() > 3000, name


def test_two_poses_give_different_pictures(shots):
    a, b = shots["reference"][0].astype(int), shots["tilt"][0].astype(int)
    changed = (np.abs(a - b).max(axis=-1) > 40).mean()
    assert changed > 0.02
    # the platform rises and turns on the picture: its blue pixels move
    ya = np.argwhere(np.all(np.abs(a - np.array(PLATFORM_BLUE) * 255) < 60, axis=-1)).mean(axis=0)
    yb = np.argwhere(np.all(np.abs(b - np.array(PLATFORM_BLUE) * 255) < 60, axis=-1)).mean(axis=0)
    assert np.linalg.norm(ya - yb) > 10


def test_the_picture_carries_the_colour_key(tmp_path):
    """The legend of the view's colours is drawn in the lower left corner: its magenta swatch is there."""
    from sixplusthree.cli import main

    png = tmp_path / "key.png"
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["view", "--png", str(png)]) == 0
    img = load_rgb(png)
    assert colour_pixel_count(img[-200:, :460], HIGHLIGHT_MAGENTA) > 50
    assert colour_pixel_count(_scene_only(img), HIGHLIGHT_MAGENTA) == 0


def test_colliding_links_are_highlighted(shots):
    img, stdout = shots["torsion"]
    assert "violation         collision: links leg1_link3 and platform" in stdout
    assert colour_pixel_count(img, HIGHLIGHT_MAGENTA) > 2000
