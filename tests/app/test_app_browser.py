"""The app in Debian's Chromium through Playwright: open a clip, play, rate with the keyboard, trim,
a second labeller changing the average, calibrate, the model view.

Every run takes screenshots into pytest's temporary folder; with ``RS2V_UPDATE_SCREENSHOTS=1`` they
also replace ``docs/images/app_*.png`` (the README's pictures), so an ordinary test run leaves the
work tree clean.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from roadscene2vec.sources.original import labels as label_files

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run", "--disable-quic", "--disable-dev-shm-usage"]
SHOTS = Path(__file__).parents[2] / "docs" / "images"
HIGHWAY = "0_highway-lanechange"

if not CHROMIUM.exists() or shutil.which("chromium") is None:
    if os.environ.get("CI"):
        raise RuntimeError("CI: /usr/bin/chromium is missing; scripts/system-deps.sh installs it")
    pytest.skip("Debian's chromium is not installed (scripts/system-deps.sh installs it)", allow_module_level=True)


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=ARGS)
        yield chromium
        chromium.close()


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1280, "height": 860})
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda exc: errors.append(str(exc)))
    pg.on("console", lambda msg: errors.append(msg.text) if msg.type == "error" else None)
    pg.set_default_timeout(15000)
    yield pg
    context.close()
    assert not errors, errors


@pytest.fixture(scope="module")
def shots(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("screenshots")


def shot(pg, name: str, folder: Path) -> None:
    path = folder / f"app_{name}.png"
    pg.screenshot(path=str(path), full_page=True)
    assert path.stat().st_size > 10_000
    if os.environ.get("RS2V_UPDATE_SCREENSHOTS") == "1":
        SHOTS.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, SHOTS / path.name)


def frame_of(pg) -> int:
    return int(pg.get_attribute("[data-testid=frame-label]", "data-frame"))


def test_clips_table_filters_and_opens_a_clip(live, page, shots):
    page.goto(live.url)
    page.wait_for_selector("table.clips tbody tr")
    assert page.locator("table.clips tbody tr").count() == 4
    page.select_option("#scenario-filter", "urban")
    assert page.locator("table.clips tbody tr").count() == 2
    page.select_option("#scenario-filter", "")
    page.click("th[data-key=clip_id]")  # sort descending
    assert page.locator("table.clips tbody tr").first.get_attribute("data-clip").startswith("3_")
    page.wait_for_function("[...document.querySelectorAll('table.clips img')].every(i => i.complete && i.naturalWidth > 0)")
    shot(page, "clips", shots)
    page.click(f"a[href='#/clip/{HIGHWAY}']")
    page.wait_for_selector("[data-testid=frame-label]")
    assert page.locator("h2").inner_text() == f"Clip {HIGHWAY}"


def test_player_plays_steps_and_shows_the_graph(live, page, shots):
    page.goto(f"{live.url}#/clip/{HIGHWAY}")
    page.wait_for_selector(".graph .node")
    first = frame_of(page)
    page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowRight")
    assert frame_of(page) == first + 2
    page.keyboard.press("ArrowLeft")
    assert frame_of(page) == first + 1
    page.click("[data-testid=play]")
    page.wait_for_function(f"+document.querySelector('[data-testid=frame-label]').dataset.frame >= {first + 4}",
                           timeout=5000)  # 5 fps: about 0.2 s per frame
    page.keyboard.press(" ")  # pause
    playing_at = frame_of(page)
    page.wait_for_timeout(500)
    assert frame_of(page) == playing_at
    page.fill("[data-testid=scrub]", "7")
    page.dispatch_event("[data-testid=scrub]", "input")
    assert frame_of(page) == first + 7
    dash = page.get_attribute("[data-testid=dashcam]", "src")
    top = page.get_attribute("[data-testid=topdown]", "src")
    assert dash.endswith(f"{first + 7:08d}.jpg") and top.endswith(f"{first + 7:08d}.jpg")  # in step
    page.wait_for_selector(".graph .node[data-id=ego]")
    page.hover(".graph .node[data-id=ego] circle")
    tip = page.inner_text("#tooltip")
    assert "ego (ego)" in tip and "velocity" in tip and "position" in tip
    page.locator(".graph .node[data-id=ego] circle").click()
    assert page.locator(".graph .edge.hl").count() >= 1 and page.locator(".graph .edge.dim").count() >= 1
    edges = page.eval_on_selector_all(".graph .edge", "els => els.map(e => [e.dataset.relation, e.getAttribute('stroke')])")
    palette = page.evaluate("fetch('/api/info').then(r => r.json()).then(i => i.relation_colors)")
    assert edges and all(color == palette[relation] for relation, color in edges)  # coloured by relation
    assert page.locator("[data-testid=timeline] .event").count() >= 1
    page.mouse.move(5, 5)
    shot(page, "player", shots)


def _label(dataset: Path):
    return label_files.read_labels(dataset / HIGHWAY)


def rate_as(pg, url: str, name: str, rating: int) -> None:
    """Open the annotator in a fresh profile, enter the labeller's name, press the rating key."""
    pg.goto(f"{url}#/annotate/{HIGHWAY}")
    pg.fill("[data-testid=labeller-input]", name)
    pg.click("[data-testid=labeller-form] button")
    pg.wait_for_selector("[data-testid=label-mean]")
    pg.keyboard.press(str(rating))
    pg.wait_for_function(f"document.querySelector('.stars button.sel')?.dataset.rating === '{rating}'")


def test_rating_with_the_keyboard_trim_and_a_second_labeller(live, browser, page, shots):
    before = _label(live.dataset)
    rate_as(page, live.url, "alice", 4)
    after_alice = _label(live.dataset)
    assert after_alice.risk_count == before.risk_count + 1
    assert after_alice.risk_mean == pytest.approx((before.risk_mean * before.risk_count + 4) / (before.risk_count + 1))
    first = frame_of(page)
    for _ in range(2):
        page.keyboard.press("ArrowRight")
    page.keyboard.press("[")
    page.wait_for_function("document.querySelector('[data-testid=trim]').innerText.includes('kept frames')")
    page.keyboard.press("End")
    page.keyboard.press("ArrowLeft")
    page.keyboard.press("]")
    page.wait_for_function(f"document.querySelector('[data-testid=trim]').innerText.includes('{first + 2}–{first + 13}')")
    meta = json.loads((live.dataset / HIGHWAY / "metadata.txt").read_text())
    assert meta["rs2v_trim"] == {"first_frame": first + 2, "last_frame": first + 13}
    assert page.locator("[data-testid=timeline] .trim-out").count() == 2
    page.keyboard.press("Home")

    second = browser.new_context(viewport={"width": 1280, "height": 860}).new_page()  # another browser profile
    rate_as(second, live.url, "bob", 1)
    both = _label(live.dataset)
    expected = (before.risk_mean * before.risk_count + 4 + 1) / (before.risk_count + 2)
    assert both.risk_count == before.risk_count + 2 and both.risk_mean == pytest.approx(expected)
    second.context.close()
    page.reload()
    page.wait_for_selector("[data-testid=label-mean]")
    page.wait_for_function(f"document.querySelector('[data-testid=label-mean]').dataset.mean === '{expected:.4f}'")
    assert "alice 4" in page.inner_text("[data-testid=votes]") and "bob 1" in page.inner_text("[data-testid=votes]")
    assert page.inner_text("[data-testid=labeller]") == "alice"  # the name was entered once
    shot(page, "annotator", shots)
    page.keyboard.press("n")
    page.wait_for_function(f"!location.hash.includes('{HIGHWAY}')")
    assert location_clip(page) != HIGHWAY


def location_clip(page) -> str:
    return page.evaluate("decodeURIComponent(location.hash.split('/')[2])")


def test_calibration_by_clicking_lane_lines(live, page, shots):
    from roadscene2vec.images.bev_loader import load_bev
    from roadscene2vec.images.calibrate import calibrate

    page.goto(f"{live.url}#/calibrate/{HIGHWAY}")
    canvas = page.wait_for_selector("[data-testid=calib-canvas]")
    page.wait_for_function("document.querySelector('[data-testid=calib-canvas]').width === 320")
    box = canvas.bounding_box()
    points = [(100, 170), (150, 110), (220, 170), (170, 110), (160, 120), (160, 140)]
    for x, y in points:
        page.mouse.click(box["x"] + x * box["width"] / 320, box["y"] + y * box["height"] / 180)
    page.wait_for_function("document.querySelector('[data-testid=calib-preview]').naturalWidth > 0")
    assert "proj_ratio" in page.inner_text("[data-testid=calib-result]")
    page.click("[data-testid=calib-save]")
    page.wait_for_function("document.getElementById('status').textContent.includes('saved')")
    expected = calibrate(320, 180, (100, 170, 150, 110), (220, 170, 170, 110), (160, 120, 160, 140)).bev
    saved = load_bev(live.dataset / "bev.json")
    # clicks land on the nearest screen pixel of the scaled canvas, so allow a pixel or so of error
    assert abs(saved.cropped_height - expected.cropped_height) <= 2 and saved.width == 320
    assert saved.xscale == pytest.approx(expected.xscale, rel=0.05) and saved.yscale == pytest.approx(expected.yscale, rel=0.1)
    shot(page, "calibration", shots)


def test_model_view_shows_risk_attention_and_node_scores(live, page, shots):
    page.goto(f"{live.url}#/model/{HIGHWAY}")
    page.wait_for_selector("[data-testid=risk-prob]")
    prob = float(page.inner_text("[data-testid=risk-prob]"))
    assert 0.0 <= prob <= 1.0
    page.wait_for_selector("[data-testid=timeline] polyline.prob")  # drawn once the player has loaded
    assert page.locator("[data-testid=timeline] polyline.prob").count() == 1
    assert page.locator("[data-testid=timeline] rect.attention").count() >= 7  # 15 frames, every 2nd seen (frame_stride 2)
    page.wait_for_selector(".graph .node.kept")
    fills = set(page.eval_on_selector_all(".graph .node circle", "els => els.map(e => e.getAttribute('fill'))"))
    assert any(f.startswith("rgb(") for f in fills)  # scored nodes use the score colours
    assert page.inner_text("[data-testid=kept-nodes]") not in ("", "–")
    page.keyboard.press("ArrowRight")
    page.hover(".graph .node.kept circle")
    assert "pooling score" in page.inner_text("#tooltip")
    page.mouse.move(5, 5)
    shot(page, "model", shots)
