"""``posecast view`` in a real browser: headless Chromium (Debian's ``chromium``) driven by playwright.

Skipped, with the reason, where chromium or the playwright package is missing (``.ci/run`` installs both).
"""

from __future__ import annotations

import io
import os
import shutil
import tempfile

import numpy as np
import pytest
from matplotlib.image import imread

from posecast.evaluation import list_protocols

CHROMIUM_FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def _chromium() -> str | None:
    return os.environ.get("POSECAST_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def browser():
    path = _chromium()
    if path is None:
        pytest.skip(
            "no chromium on PATH (apt-get install chromium, or set POSECAST_CHROMIUM): "
            "the viewer's browser tests need one"
        )
    sync_api = pytest.importorskip(
        "playwright.sync_api", reason="the playwright package is not installed (pip install -e '.[test]')"
    )
    profile = tempfile.mkdtemp(prefix="posecast-chromium-")
    with sync_api.sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            profile, executable_path=path, headless=True, args=CHROMIUM_FLAGS, viewport={"width": 900, "height": 560}
        )
        yield context
        context.close()
    shutil.rmtree(profile, ignore_errors=True)


def _open(browser, path):
    """A page opened from disk, once it says it is ready; console errors collected in ``tab.errors``."""
    tab = browser.new_page()
    tab.errors = []
    tab.on("console", lambda m: tab.errors.append(m.text) if m.type == "error" else None)
    tab.on("pageerror", lambda e: tab.errors.append(str(e)))
    tab.goto(path.resolve().as_uri())
    tab.wait_for_function(
        "window.posecastView && (window.posecastView.ready || window.posecastView.error)", timeout=60_000
    )
    assert tab.evaluate("window.posecastView.error") is None
    return tab


@pytest.fixture()
def page(browser, view_inputs):
    """The page of two checkpoints on 4 amass-spl windows, opened from disk; collects console errors."""
    tab = _open(browser, view_inputs["page"])
    yield tab
    tab.close()


def canvas_pixels(tab) -> np.ndarray:
    tab.wait_for_timeout(150)  # a few animation frames
    png = tab.locator("#scene").screenshot()
    return (imread(io.BytesIO(png))[..., :3] * 255).round().astype(int)


def count_colour(pixels: np.ndarray, hex_colour: str, tol: int = 8) -> int:
    rgb = np.array([int(hex_colour[i : i + 2], 16) for i in (1, 3, 5)])
    return int((np.abs(pixels - rgb).max(axis=-1) <= tol).sum())


def test_scene_draws_each_track_with_left_and_right_colours(page):
    tracks = {t["name"]: t["colors"] for t in page.evaluate("window.posecastView.tracks")}
    assert list(tracks) == ["seed", "ground truth", "zero-velocity", "rnn"]
    page.locator("#frame").focus()
    page.keyboard.press("End")  # the last predicted frame: every track in its own colours
    pixels = canvas_pixels(page)
    assert pixels.std() > 10  # not blank
    for name, (left, right, _centre) in tracks.items():
        assert count_colour(pixels, left) > 20, f"{name}: no left-limb pixels of {left}"
        assert count_colour(pixels, right) > 20, f"{name}: no right-limb pixels of {right}"
    assert page.errors == []


def test_scrubber_changes_the_frame_and_the_picture(page):
    assert page.evaluate("window.posecastView.frame") == 0
    assert page.locator("#time").inner_text() == "seed · -1983 ms"  # 119 frames before the last seed frame at 60 fps
    before = canvas_pixels(page)
    slider = page.locator("#frame")
    slider.focus()
    page.keyboard.press("End")
    assert page.evaluate("window.posecastView.frame") == 179 and slider.input_value() == "179"
    assert page.locator("#time").inner_text() == "prediction · +1000 ms"
    after = canvas_pixels(page)
    assert np.abs(after - before).max(axis=-1).astype(bool).sum() > 500  # the skeletons moved
    page.keyboard.press("ArrowLeft")
    assert page.evaluate("window.posecastView.frame") == 178
    assert page.errors == []


def test_window_picker_and_track_toggle(page):
    rows = page.locator("#windows tbody tr")
    assert rows.count() == 4
    page.locator("#frame").focus()
    page.keyboard.press("End")
    first = canvas_pixels(page)
    rows.nth(2).click()
    assert page.evaluate("window.posecastView.window") == 2
    assert "selected" in rows.nth(2).get_attribute("class")
    assert np.abs(canvas_pixels(page) - first).max(axis=-1).astype(bool).sum() > 500
    rnn_right = page.evaluate("window.posecastView.tracks")[3]["colors"][1]
    shown = count_colour(canvas_pixels(page), rnn_right)
    assert shown > 20
    page.locator("input[data-track='rnn']").uncheck()
    # gone: at most a few anti-aliased edge pixels of other tracks (an error joint's orange on the floor) come close
    hidden = count_colour(canvas_pixels(page), rnn_right)
    assert hidden < shown / 10
    page.locator("input[name=layout][value=overlay]").check()
    assert canvas_pixels(page).std() > 10
    assert page.errors == []


def test_page_names_protocol_data_and_metric(page, view_inputs):
    names = page.locator("#names").inner_text()
    assert "protocol: amass-spl" in names and str(view_inputs["store"].path) in names and "positional error" in names
    assert "per-joint error" in page.locator("#legend").inner_text()
    assert page.errors == []


def test_play_advances_and_pause_stops(page):
    page.locator("#play").click()
    page.wait_for_function("window.posecastView.frame > 5", timeout=20_000)
    page.locator("#play").click()
    assert page.locator("#play").inner_text() == "play"
    frame = page.evaluate("window.posecastView.frame")
    page.wait_for_timeout(300)
    assert page.evaluate("window.posecastView.frame") == frame
    assert page.errors == []


def test_motion_file_page_draws_without_errors(browser, tmp_path):
    """A dataset file: one ground-truth window, no seed, no model, no error legend."""
    from posecast.data.formats.bvh import write_bvh
    from posecast.evaluation.viewer import view
    from posecast.skeleton import get_skeleton

    skel = get_skeleton("h36m")
    expmap = np.random.default_rng(2).normal(scale=0.2, size=(30, skel.num_joints, 3))
    out = view(
        [write_bvh(tmp_path / "walk.bvh", expmap, skeleton=skel, fps=25)], out=tmp_path / "v.html", echo=lambda _: None
    )
    tab = _open(browser, out)
    pixels = canvas_pixels(tab)
    truth_left, truth_right, _ = tab.evaluate("window.posecastView.tracks")[1]["colors"]
    assert count_colour(pixels, truth_left) > 20 and count_colour(pixels, truth_right) > 20
    assert tab.locator("#time").inner_text() == "frame 0 · 0 ms" and not tab.locator("#legend").is_visible()
    assert not tab.locator("#error-colours").is_visible()  # no prediction, no error colours
    assert tab.errors == []
    tab.close()


def _protocol_page(folder, name: str):
    """The page of the zero-velocity baseline on 2 small random windows of protocol ``name``, as
    ``posecast view --baseline`` writes it: thigh units for a rotation protocol, mm for a 3D one."""
    from posecast.evaluation import get_protocol
    from posecast.evaluation.runner import baseline_forecaster
    from posecast.evaluation.samples import ProtocolSamples
    from posecast.evaluation.viewer import forecasters_view_set
    from posecast.skeleton import get_skeleton
    from posecast.viz.view import write_view

    protocol = get_protocol(name)
    skel = get_skeleton(protocol.skeleton or "h36m")  # bvh-spl: the store's own skeleton, here H3.6M's
    motion = np.random.default_rng(3).normal(scale=0.15, size=(2, 12, skel.num_joints, 3)).astype(np.float32)
    motion[..., 0, :] = 0.0  # the root upright: a rotation protocol turns the body with it
    samples = ProtocolSamples(protocol, motion[:, :6], motion[:, 6:], np.array(["walking", "eating"]), skeleton=skel)
    forecaster = baseline_forecaster("zero-velocity", skeleton=skel, protocol=protocol)
    view_set = forecasters_view_set({"zero-velocity": forecaster}, samples, data="random windows")
    return write_view(folder / f"{name}.html", view_set), view_set


@pytest.mark.parametrize("name", sorted(list_protocols()))
def test_every_protocol_page_draws_left_and_right_limbs(browser, tmp_path, name):
    """Whatever the unit (thigh units, LTD units, mm: a body ~1800 high), the camera frames the figures:
    the truth and the prediction each show their left- and right-limb colours, over the floor's grid."""
    path, view_set = _protocol_page(tmp_path, name)
    tab = _open(browser, path)
    tab.locator("#frame").focus()
    tab.keyboard.press("End")
    pixels = canvas_pixels(tab)
    for track in tab.evaluate("window.posecastView.tracks")[1:]:
        left, right, _centre = track["colors"]
        assert count_colour(pixels, left) > 20, f"{name} ({view_set.units}): no left-limb pixels of {track['name']}"
        assert count_colour(pixels, right) > 20, f"{name} ({view_set.units}): no right-limb pixels of {track['name']}"
    assert count_colour(pixels, "#e5e7eb", tol=3) > 200, f"{name}: no floor grid"
    assert tab.errors == []
    tab.close()


def test_the_picture_does_not_depend_on_the_unit(browser, tmp_path):
    """The same windows in thigh units and ×1000 (as mm against thigh units) draw the same picture."""
    import dataclasses

    from posecast.viz.view import ViewWindow, write_view

    _, view_set = _protocol_page(tmp_path, "h36m-256")
    pictures = []
    for scale in (1.0, 1000.0):
        windows = [
            ViewWindow(
                w.action, w.index, w.seed * scale, w.truth * scale, {k: p * scale for k, p in w.predictions.items()}
            )
            for w in view_set.windows
        ]
        path = write_view(tmp_path / f"scaled-{scale:g}.html", dataclasses.replace(view_set, windows=windows))
        tab = _open(browser, path)
        pictures.append(canvas_pixels(tab))
        tab.close()
    changed = np.abs(pictures[0] - pictures[1]).max(axis=-1) > 24
    assert pictures[0].std() > 10 and changed.mean() < 0.002, f"{changed.sum()} pixels differ"


def test_k_futures_draw_faint_beside_the_best_and_the_ground_truth(browser, futures_inputs):
    """A stochastic model's page: its best future and the ground truth in their full colours, its 50 futures faint in
    its place (a checkbox of their own), the baseline of one future without any."""
    tab = _open(browser, futures_inputs["page"])
    tracks = {t["name"]: t for t in tab.evaluate("window.posecastView.tracks")}
    assert list(tracks) == ["seed", "ground truth", "stars (best of 50)", "zero-velocity", "stars: 50 futures"]
    tab.locator("#frame").focus()
    tab.keyboard.press("End")  # the last frame: the futures spread most
    shown = canvas_pixels(tab)
    for name in ("ground truth", "stars (best of 50)"):
        left, right, _ = tracks[name]["colors"]
        assert count_colour(shown, left) > 20 and count_colour(shown, right) > 20, name
    tab.locator("input[data-track='stars: 50 futures']").uncheck()
    hidden = canvas_pixels(tab)
    changed = np.abs(shown - hidden).max(axis=-1) > 12
    assert changed.sum() > 500
    # faint: most of what the futures add lies nearer the background than the model's own colour does
    background = np.array([0xF3, 0xF4, 0xF6])
    model = np.array([int(tracks["stars (best of 50)"]["colors"][0][i : i + 2], 16) for i in (1, 3, 5)])
    added = np.abs(shown[changed] - background).mean(-1)
    assert np.median(added) < 0.5 * np.abs(model - background).mean()
    # the best future is drawn whole over its siblings: its pixels barely change when they go
    left = tracks["stars (best of 50)"]["colors"][0]
    assert count_colour(hidden, left) == pytest.approx(count_colour(shown, left), rel=0.35)
    assert tab.errors == []
    tab.close()
