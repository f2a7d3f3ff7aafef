"""The static preview drawn by a real browser: headless Chromium screenshots of the file.

Checks that the arm is drawn (pixels of FANUC yellow, none in an empty scene), that
``?t=SECONDS`` pauses the recorded animation at that time — the frame at t matches a
one-pose preview of q(t) and differs from the frame at another time — and that the arm
turns the way joint 1 does. Only file:// URLs are opened, with Chromium's background
networking off.
"""

import shutil
import subprocess

import numpy as np
import pytest

from planner.viz import meshcat as preview

FANUC = "fanuc_lrmate200ic"
WIDTH, HEIGHT = 640, 480
DURATION = 2.0   # s
# FANUC yellow (1.0, 0.78, 0.0), shaded: red and green high, blue low, red ≥ green.
YELLOW = dict(r_min=0.45, g_min=0.30, b_max=0.25)


def chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


pytestmark = pytest.mark.skipif(
    chromium() is None,
    reason="no Chromium found (Debian: apt-get install chromium); the browser test needs "
           "a real headless browser")


def path_q(t):
    """Joint 1 swings from -0.6 to +0.6 rad over DURATION (cosine), the wrist bent."""
    t = np.atleast_1d(t)
    q = np.zeros((t.size, 6))
    q[:, 0] = -0.6 * np.cos(np.pi * t / DURATION)
    q[:, 4] = -1.2
    return q


def screenshot(url: str, out, profile) -> np.ndarray:
    from matplotlib.image import imread

    cmd = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", "--disable-extensions", "--mute-audio", "--hide-scrollbars",
           f"--user-data-dir={profile}", f"--screenshot={out}",
           f"--window-size={WIDTH},{HEIGHT}", "--virtual-time-budget=2500", url]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and out.is_file(), result.stderr[-2000:]
    return imread(out)[..., :3]


def yellow(image: np.ndarray) -> np.ndarray:
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (r > YELLOW["r_min"]) & (g > YELLOW["g_min"]) & (b < YELLOW["b_max"]) & (r >= g) \
        & (r - b > 0.35)


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max((a | b).sum(), 1))


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    folder = tmp_path_factory.mktemp("browser")
    t = np.linspace(0.0, DURATION, 201)
    animated = folder / "animated.html"
    preview.write_preview_html(animated, FANUC, t, path_q(t))
    poses = {}
    for when in (0.0, DURATION):
        still = folder / f"still_{when:g}.html"
        preview.write_preview_html(still, FANUC, [0.0], path_q(when))
        poses[when] = still
    empty = folder / "empty.html"
    server = preview._new_meshcat()
    server.SetProperty("/Axes", "visible", False)
    server.SetProperty("/Grid", "visible", False)
    server.SetCameraPose(np.array(preview.CAMERA_POSITION), np.array(preview.CAMERA_TARGET))
    empty.write_text(server.StaticHtml(), encoding="utf-8")
    del server
    images = {}
    jobs = {"empty": empty.as_uri(),
            "anim_0": animated.as_uri() + "?t=0",
            "anim_end": animated.as_uri() + f"?t={DURATION:g}",
            "still_0": poses[0.0].as_uri(),
            "still_end": poses[DURATION].as_uri()}
    for key, url in jobs.items():
        images[key] = screenshot(url, folder / f"{key}.png", folder / f"profile_{key}")
    return images


def test_the_arm_is_drawn_and_an_empty_scene_has_no_arm(shots):
    assert yellow(shots["empty"]).sum() < 20
    for key in ("anim_0", "anim_end", "still_0", "still_end"):
        assert yellow(shots[key]).sum() > 0.005 * WIDTH * HEIGHT, key
        assert np.abs(shots[key] - shots["empty"]).max() > 0.3, key


def test_the_animation_at_t_shows_the_pose_at_t(shots):
    # Frame at 0 s is the pose q(0), frame at the end the pose q(end), and the two differ.
    assert iou(yellow(shots["anim_0"]), yellow(shots["still_0"])) > 0.9
    assert iou(yellow(shots["anim_end"]), yellow(shots["still_end"])) > 0.9
    assert iou(yellow(shots["anim_0"]), yellow(shots["anim_end"])) < 0.8


def test_the_arm_turns_the_way_joint_1_does(shots):
    # q1 from -0.6 to +0.6 rad turns the arm towards +y, which the default camera (at
    # -y, +x) sees as a move to the right of the image.
    def centroid_x(image):
        return np.nonzero(yellow(image))[1].mean()

    assert centroid_x(shots["anim_end"]) > centroid_x(shots["anim_0"]) + 10
