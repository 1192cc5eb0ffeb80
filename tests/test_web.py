"""The web page in a real headless Chromium: load the bundled example, complete it, see the preview, the point
cloud and the downloads; a bad upload shows its error on the page. `make docs-screenshot` keeps the
screenshot for the docs."""

from __future__ import annotations

import json
import os
import shutil
import socket
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

gr = pytest.importorskip("gradio")
sync_api = pytest.importorskip("playwright.sync_api")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if CHROMIUM is None:
    pytest.skip("no Chromium on this machine (make setup installs Debian's)", allow_module_level=True)

from aispo.bundled import bundled  # noqa: E402
from aispo.infer import DepthCompleter  # noqa: E402
from aispo.web import build_app, complete_files, example_files  # noqa: E402

# Chromium's background services try the network at start; this machine has none (refused connections).
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _painted_fraction(png: bytes) -> float:
    """The share of a screenshot's pixels that are not the page's white (a blank panel has only its label)."""
    image = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR).astype(np.int16)
    return float(((255 - image).max(axis=2) > 40).mean())


def _wait_for_painted(locator, fraction: float, timeout_s: float) -> float:
    """Poll `locator`'s screenshot until more than `fraction` of it is painted (the 3-D viewer draws the cloud
    a moment after its canvas appears); returns the last fraction seen."""
    deadline = time.monotonic() + timeout_s
    while True:
        seen = _painted_fraction(locator.screenshot())
        if seen > fraction or time.monotonic() > deadline:
            return seen
        time.sleep(0.5)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def completer():
    # The bundled model run as `aispo serve` runs it, so the page (and the docs' screenshot) shows what a user gets.
    return DepthCompleter.from_pretrained(bundled("aispo-tiny-synth"), segmenter=None, flip_average=True,
                                          support_plane=True)


@pytest.fixture(scope="module")
def server(completer):
    port = _free_port()
    app = build_app(completer)
    app.launch(server_name="127.0.0.1", server_port=port, prevent_thread_lock=True, quiet=True)
    yield f"http://127.0.0.1:{port}"
    app.close()


def test_the_request_function_writes_an_output_set_and_a_cloud(completer):
    files = example_files()
    shown = complete_files(completer, files["rgb"], files["depth"], files["mask"], files["intrinsics"], None)
    names = {Path(p).name for p in shown["files"]}
    assert {"depth.png", "depth.npy", "preview.png", "cloud.ply", "camera_info.yaml", "summary.json"} <= names
    assert Path(shown["cloud"]).stat().st_size > 100_000 and "1280x720" in shown["summary"]
    assert "mirrored frame" in shown["summary"] and "support-plane cap on" in shown["summary"]
    recorded = json.loads(next(Path(p) for p in shown["files"] if p.endswith("summary.json")).read_text())
    assert recorded["flip_average"] is True and recorded["support_plane"] is True


def test_the_page_completes_the_example_in_a_real_browser(server, tmp_path):
    shot = tmp_path / "web.png"
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS, headless=True)
        page = browser.new_page(viewport={"width": 1400, "height": 1300})
        page.goto(server, wait_until="networkidle")
        page.click("#load-example")
        page.wait_for_function("document.querySelector('#rgb').innerText.includes('rgb-img')", timeout=30_000)
        page.click("#complete")
        page.wait_for_selector("#preview img", timeout=120_000)
        page.wait_for_function("document.querySelector('#summary').innerText.includes('1280x720')", timeout=30_000)
        summary = page.inner_text("#summary")
        outputs = page.inner_text("#outputs").replace("\n", "")  # the page breaks a name before its suffix
        src = page.get_attribute("#preview img", "src")
        page.wait_for_selector("#cloud canvas", timeout=60_000)  # the 3-D viewer was given the cloud
        cloud_painted = _wait_for_painted(page.locator("#cloud"), 0.03, timeout_s=60)  # blank: 0.2 %, drawn: ~9 %
        page.screenshot(path=str(shot), full_page=True)
        browser.close()
    assert "your mask" in summary and "filled or corrected" in summary
    assert "depth.png" in outputs and "cloud.ply" in outputs
    assert src and ("preview" in src or src.startswith("data:image"))
    assert cloud_painted > 0.03, f"the point-cloud panel stayed blank ({cloud_painted:.1%} painted)"
    assert shot.stat().st_size > 50_000
    if os.environ.get("AISPO_DOCS_SCREENSHOT") == "1":  # `make docs-screenshot`: a test run leaves the tree clean
        shutil.copyfile(shot, Path(__file__).resolve().parents[1] / "docs" / "img" / "web.png")


def test_a_bad_upload_shows_its_error_on_the_page(server, tmp_path):
    text = tmp_path / "notes.txt"
    text.write_text("not an image")
    files = example_files()
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS, headless=True)
        page = browser.new_page()
        page.goto(server, wait_until="networkidle")
        page.set_input_files("#rgb input[type=file]", str(text))
        page.set_input_files("#depth input[type=file]", files["depth"])
        page.click("#complete")
        page.wait_for_selector("text=notes.txt", timeout=60_000)
        body = page.inner_text("body")
        browser.close()
    assert "notes.txt" in body and ("colour image" in body or "image" in body.lower())
