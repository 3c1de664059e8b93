"""The viewer in a real browser: what a person sees in headless Chromium.

The module's pages are drawn in one headless Chromium (Debian's ``chromium`` under its
``chromedriver``, :func:`scara.viz.live_browser.chromium_driver`: the flags of
:func:`scara.viz.browser.screenshot`, SwiftShader software WebGL, every other host
refused), photographed once each has stopped changing, and the PNG is read back with
Pillow; scripts/screenshot.py renders with ``chromium --screenshot``
(:func:`scara.viz.browser.screenshot`), and the two ways draw one scene alike. The
checks find the report's Figure 1 colours of link 1 (purple) and link 2 (yellow) twice:
saturated (the solid arm) and pale (the ghost). Then, independently of the picture, each
branch's elbow is computed by the closed-form IK and projected through the viewer's
camera (position, field of view, window size): the solid colour must be at the solid
branch's elbow and the pale one at the ghost's. A page without the ghost, and an empty
one, fail the same checks.

The README's picture (docs/img/scara_view.png, by scripts/screenshot.py) is current when
a fresh render has the same inputs (docs/img/scara_view.json) and the same 3D view
(tests/pictures.py): every pixel but meshcat's controls button, the page's one piece of
HTML text, drawn in the machine's font.

No skip: without chromium or chromedriver these tests fail, saying how to install them
(`make test` and `.ci/run` install both with apt-get when missing).
"""

from __future__ import annotations

import io
import math
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pictures
import pytest
from helpers import load_script, run_python
from PIL import Image
from test_viewer import free_port

from scara.errors import ViewerError
from scara.kinematics.closed_form import default_geometry, inverse_kinematics
from scara.viz import meshcat_viewer
from scara.viz.browser import INSTALL_HINT, find_chromium
from scara.viz.live_browser import chromium_driver, find_chromedriver, still_picture

#: On one xdist worker, whole: the pages are rendered once for the module (its fixture).
pytestmark = pytest.mark.xdist_group("viewer_browser")
ROOT = Path(__file__).resolve().parents[1]
SIZE = (1280, 800)  # [px] window and picture
DATA1 = np.array([-4.4469e-3, 494.7289e-3, -361.5398e-3, 1.9087])  # report data 1 [m, rad]
DATA2 = np.array([429.4391e-3, -191.7026e-3, 4.7430e-3, -0.8045 + 0.6966 + 0.8351])
ISSUE_TARGET = np.array([0.300, 0.200, -0.100, 0.5])

#: Hue windows [deg] of link 1's purple (rgba hue 276) and link 2's yellow (hue 49):
#: Phong shading changes a face's brightness, not its hue; the floor, the annulus
#: (hue 211), the base (220), the triad and the labels (grey) lie outside both.
HUES = {"purple": (262.0, 292.0), "yellow": (40.0, 60.0)}
#: Saturation of a lit solid face: the report's colours have 0.67 (purple) and 0.89
#: (yellow); measured on lit faces 0.6 to 0.9.
SOLID_SATURATION = (0.5, 1.0)
#: A ghost face: the colour 35 % of the way to white and 45 % opaque over the light
#: floor; measured 0.25 to 0.40. Both windows leave a gap around 0.5.
GHOST_SATURATION = (0.15, 0.47)
#: Darker pixels (shadowed edges, grid lines) are not classified.
VALUE_MIN = 0.3
#: A colour region counts when this many pixels remain after two erosions (which remove
#: the 1-2 px anti-aliased rims where a solid edge blends into the background and passes
#: through the ghost's saturation). The smallest real region, data 1's ghost link 2
#: half-hidden by the solid arm, has about 1,000.
MIN_REGION_PX = 300
#: Around each projected elbow (the joint-2 axis on link 2's top face, a hub of radius
#: 32 mm, about 20 px in the picture) this fraction of a disc must be the arm's colour.
#: Measured: 0.96 at the solid elbows, 0.63 to 0.82 at the ghost's (its see-through rim
#: and the label's leader line cross it), 0.00 where the arm is missing.
SPOT_RADIUS_PX = 5
SPOT_FRACTION = 0.4
#: Mean |difference| of two pictures [0-255 per channel]: one scene rendered twice (the
#: CLI's page and scripts/screenshot.py's, which differ only in meshcat's object ids;
#: software WebGL is deterministic, up to the labels' texture filtering) stays below
#: SAME_PAGE_DIFF; two different targets move both arms and exceed DIFFERENT_PAGE_DIFF.
SAME_PAGE_DIFF = 0.5
DIFFERENT_PAGE_DIFF = 3.0
#: meshcat's controls button ("Open Controls", black, at the top right): dat.GUI's
#: DEFAULT_WIDTH by the height its close button's CSS gives it (meshcat's bundled viewer).
CONTROLS_PX = (245, 20)  # [px] width, height
#: Still pictures of the live page at most: the scene comes over the websocket once the
#: page has connected, within a second or two; a bound for a hang, not an expectation.
LIVE_PICTURES = 20


# ------------------------------------------------------------------ the checker


def load(png):
    image = Image.open(png).convert("RGB")
    hsv = np.asarray(image.convert("HSV"), dtype=float) / 255.0
    return np.asarray(image, dtype=float), hsv


def colour_masks(hsv):
    """{(colour, kind): (H, W) bool} for colour in purple, yellow and kind in solid, ghost."""
    hue, sat, val = hsv[..., 0] * 360.0, hsv[..., 1], hsv[..., 2]
    masks = {}
    for colour, (h0, h1) in HUES.items():
        for kind, (s0, s1) in (("solid", SOLID_SATURATION), ("ghost", GHOST_SATURATION)):
            masks[colour, kind] = (
                (hue >= h0) & (hue <= h1) & (sat >= s0) & (sat <= s1) & (val >= VALUE_MIN)
            )
    return masks


def erode(mask, times=2):
    for _ in range(times):
        inner = mask.copy()
        inner[1:] &= mask[:-1]
        inner[:-1] &= mask[1:]
        inner[:, 1:] &= mask[:, :-1]
        inner[:, :-1] &= mask[:, 1:]
        inner[[0, -1]] = False
        inner[:, [0, -1]] = False
        mask = inner
    return mask


def project(point, size=SIZE):
    """Pixel (u, v) of a base-frame point [m] through the viewer's camera (three.js
    perspective: vertical field of view CAMERA_FOV, aspect from the window, up = base z)."""
    width, height = size
    eye = meshcat_viewer.camera_position()
    forward = np.array(meshcat_viewer.CAMERA_TARGET) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = np.asarray(point, dtype=float) - eye
    depth = d @ forward
    half = math.tan(math.radians(meshcat_viewer.CAMERA_FOV) / 2)
    ndc = np.array([(d @ right) / (depth * half * width / height), (d @ up) / (depth * half)])
    return (ndc[0] + 1) / 2 * width, (1 - ndc[1]) / 2 * height


def elbow_top(q):
    """The joint-2 axis on link 2's top face (z = h = 58 mm), from the DH lengths [m]."""
    g = default_geometry()
    return np.array([g.a1 * math.cos(q[0]), g.a1 * math.sin(q[0]), g.h])


def spot_fraction(mask, uv):
    height, width = mask.shape
    v, u = np.mgrid[0:height, 0:width]
    disc = (u - uv[0]) ** 2 + (v - uv[1]) ** 2 <= SPOT_RADIUS_PX**2
    return float(mask[disc].mean())


def two_arm_problems(png, target):
    """What is wrong with the picture of the two-branch page of ``target`` (empty: fine)."""
    _, hsv = load(png)
    masks = colour_masks(hsv)
    problems = []
    for (colour, kind), mask in masks.items():
        count = int(erode(mask).sum())
        if count < MIN_REGION_PX:
            problems.append(f"{kind} {colour}: {count} px < {MIN_REGION_PX}")
    solid_q, ghost_q = (s.q for s in inverse_kinematics(target))
    for kind, q in (("solid", solid_q), ("ghost", ghost_q)):
        uv = project(elbow_top(q))
        fraction = spot_fraction(masks["yellow", kind], uv)
        if fraction < SPOT_FRACTION:
            problems.append(
                f"{kind} elbow at pixel ({uv[0]:.0f}, {uv[1]:.0f}): only "
                f"{fraction:.0%} {kind} yellow"
            )
    return problems


def mean_difference(png_a, png_b):
    return float(np.mean(np.abs(load(png_a)[0] - load(png_b)[0])))


# ------------------------------------------------------------------ pages and pictures


@pytest.fixture(scope="module")
def chromium():
    try:
        return find_chromium()
    except ViewerError as e:
        pytest.fail(f"{e}. The browser tests are not optional.")


@pytest.fixture(scope="module")
def browser(chromium):
    """One browser for the module's pages: started once (about 2 core-seconds), a page
    then costs about half of a ``chromium --screenshot`` run, which starts a browser and
    sets up its software WebGL for each picture (measured 2.5 against 5.5 core-s)."""
    try:
        find_chromedriver()
    except ViewerError as e:
        pytest.fail(f"{e}. The browser tests are not optional.")
    with chromium_driver(SIZE) as driver:
        yield driver


def photograph(driver, page, png):
    """Open ``page`` (a file or a URL), save its PNG once it stopped changing, and leave
    it for a blank page: meshcat redraws its scene every frame, which would keep the
    browser busy while the tests read the picture."""
    text = str(page)
    driver.get(text if "://" in text else Path(text).resolve().as_uri())
    try:
        Path(png).write_bytes(still_picture(driver))
    finally:
        driver.get("about:blank")
    return Path(png)


@pytest.fixture(scope="module")
def rendered(browser, tmp_path_factory):
    """The PNG of each page, rendered once for the module."""
    out = tmp_path_factory.mktemp("browser")
    pages = {
        "data1": meshcat_viewer.branch_scene(DATA1),
        "data2": meshcat_viewer.branch_scene(DATA2),
        # One arm only: the solid branch of data 1, as `scara view --q` draws it.
        "one_arm": meshcat_viewer.configuration_scene(inverse_kinematics(DATA1)[0].q),
    }
    pngs = {}
    for name, scene in pages.items():
        html = meshcat_viewer.write_html(scene, out / f"{name}.html")
        pngs[name] = photograph(browser, html, out / f"{name}.png")
    # The viewer with nothing drawn: meshcat's static page of an empty scene.
    with meshcat_viewer.MeshcatServer(port=0) as server:
        (out / "empty.html").write_text(server.visualizer().static_html(), encoding="utf-8")
    pngs["empty"] = photograph(browser, out / "empty.html", out / "empty.png")
    return pngs


@pytest.fixture(scope="module")
def target_pictures(browser, tmp_path_factory):
    """The issue's target, x = 300, y = 200, z = -100 mm, yaw = 0.5 rad, drawn twice:
    the static page `scara view 300 200 -100 0.5 --html out.html` writes, photographed
    here, and the README's picture as scripts/screenshot.py makes it (its own page and
    its own ``chromium --screenshot`` run). Two renders of one scene: their pictures must
    agree (test_data1_and_data2_look_different)."""
    out = tmp_path_factory.mktemp("target")
    exe = Path(sys.executable).parent / "scara"
    subprocess.run(
        [str(exe), "view", "300", "200", "-100", "0.5", "--html", "out.html"],
        cwd=out,
        check=True,
        capture_output=True,
    )
    cli = photograph(browser, out / "out.html", out / "out.png")
    script = out / "scara_view.png"
    run_python(ROOT / "scripts" / "screenshot.py", "--out", script, check=True)
    return {"cli": cli, "script": script}


def test_chromium_is_there_or_the_failure_says_how_to_install(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(ViewerError) as info:
        find_chromium()
    assert str(info.value) == INSTALL_HINT
    assert "apt-get install chromium" in INSTALL_HINT


@pytest.mark.parametrize(("name", "target"), [("data1", DATA1), ("data2", DATA2)])
def test_both_arms_are_seen(rendered, name, target):
    assert two_arm_problems(rendered[name], target) == []


def test_a_page_without_the_ghost_fails_the_check(rendered):
    problems = two_arm_problems(rendered["one_arm"], DATA1)
    assert any(p.startswith("ghost yellow") for p in problems), problems
    assert any(p.startswith("ghost elbow") for p in problems), problems
    assert not any(
        p.startswith(("solid yellow", "solid purple", "solid elbow")) for p in problems
    ), problems  # the solid arm itself is found


def test_an_empty_page_fails_the_check(rendered):
    problems = two_arm_problems(rendered["empty"], DATA1)
    assert len(problems) == 6, problems  # four colour regions and both elbows missing


def test_data1_and_data2_look_different(rendered, target_pictures):
    # One scene rendered twice (two pages, two Chromium runs) against two scenes.
    same = mean_difference(target_pictures["cli"], target_pictures["script"])
    different = mean_difference(rendered["data1"], rendered["data2"])
    assert same < SAME_PAGE_DIFF, same
    assert different > DIFFERENT_PAGE_DIFF, different
    # And data 2's arms are not where data 1's are: data 1's elbows show no solid arm
    # in data 2's picture, and the other way round.
    for png, other in ((rendered["data2"], DATA1), (rendered["data1"], DATA2)):
        masks = colour_masks(load(png)[1])
        solid_q = inverse_kinematics(other)[0].q
        assert spot_fraction(masks["yellow", "solid"], project(elbow_top(solid_q))) < 0.1


def test_the_static_page_of_a_target_shows_two_arms(target_pictures):
    """`scara view 300 200 -100 0.5 --html out.html` draws both branches."""
    assert two_arm_problems(target_pictures["cli"], ISSUE_TARGET) == []


def test_live_server_page_shows_two_arms(browser, tmp_path):
    """The live viewer: the scene arrives over meshcat's websocket, after the page has
    loaded (a still page without it is photographed again, a bounded number of times)."""
    port = free_port()
    stop, log = threading.Event(), io.StringIO()
    worker = threading.Thread(
        target=meshcat_viewer.serve,
        args=(meshcat_viewer.branch_scene(ISSUE_TARGET),),
        kwargs={"port": port, "open_browser": False, "stop": stop, "out": log},
    )
    worker.start()
    png = tmp_path / "live.png"
    try:
        deadline = time.monotonic() + 60
        while "meshcat viewer at" not in log.getvalue() and time.monotonic() < deadline:
            time.sleep(0.05)
        browser.get(f"http://127.0.0.1:{port}/static/")
        for _ in range(LIVE_PICTURES):
            png.write_bytes(still_picture(browser))
            if not two_arm_problems(png, ISSUE_TARGET):
                break
    finally:
        browser.get("about:blank")
        stop.set()
        worker.join(timeout=30)
    assert two_arm_problems(png, ISSUE_TARGET) == []


def view_without_controls(size=SIZE):
    """(H, W) bool: the picture's pixels that WebGL draws (all but the controls button)."""
    width, height = size
    view = np.ones((height, width), dtype=bool)
    view[: CONTROLS_PX[1], width - CONTROLS_PX[0] :] = False
    return view


def test_readme_screenshot_is_made_by_the_script_and_current(target_pictures):
    fresh = target_pictures["script"]
    committed = ROOT / "docs" / "img" / "scara_view.png"
    assert two_arm_problems(fresh, ISSUE_TARGET) == []
    assert two_arm_problems(committed, ISSUE_TARGET) == []
    assert Image.open(committed).size == Image.open(fresh).size == SIZE
    # The button left out is where the page draws it: black, in both pictures.
    for png in (committed, fresh):
        button = load(png)[0][: CONTROLS_PX[1], SIZE[0] - CONTROLS_PX[0] :]
        assert (button.sum(axis=2) == 0).mean() > 0.8, png
    problems = pictures.stale_problems(
        load(committed)[0],
        pictures.read_inputs(committed),
        load(fresh)[0],
        pictures.read_inputs(fresh),
        view_without_controls(),
    )
    assert problems == [], (
        "docs/img/scara_view.png is stale: run `.venv/bin/python scripts/screenshot.py`\n"
        + "\n".join(problems)
    )


def test_a_picture_of_another_target_is_stale(rendered):
    """The README's check against the picture and inputs of data 1's page (another
    target): both halves of the check, the inputs and the 3D view, say so on its own."""
    screenshot_script = load_script("screenshot")
    committed = ROOT / "docs" / "img" / "scara_view.png"
    other = screenshot_script.inputs(meshcat_viewer.branch_scene(DATA1), SIZE)
    committed_inputs = pictures.read_inputs(committed)
    problems = pictures.stale_problems(
        load(committed)[0],
        committed_inputs,
        load(rendered["data1"])[0],
        other,
        view_without_controls(),
    )
    assert any(p.startswith("3D view") for p in problems), problems
    inputs = pictures.input_differences(committed_inputs, other)
    assert problems[: pictures.SHOWN] == inputs[: pictures.SHOWN]
    assert any(p.startswith("arms[0].q_rad_rad_rad_m[0]: committed") for p in inputs)
    assert any(p.startswith("title: committed") for p in inputs)
    pixels_only = pictures.stale_problems(
        load(committed)[0],
        committed_inputs,
        load(rendered["data1"])[0],
        committed_inputs,
        view_without_controls(),
    )
    assert pixels_only and all(p.startswith("3D view") for p in pixels_only), pixels_only


def test_screenshot_script_small_size(chromium, tmp_path):
    done = run_python(
        ROOT / "scripts" / "screenshot.py",
        "--out",
        tmp_path / "s.png",
        "--width",
        "640",
        "--height",
        "400",
        check=True,
    )
    assert "640 x 400 px" in done.stdout
    assert Image.open(tmp_path / "s.png").size == (640, 400)
