"""The studio in a real browser: Playwright driving Debian's Chromium, headless."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from _browser import SONGS, chromium, studio_server  # noqa: E402

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    with studio_server(tmp_path_factory.mktemp("studio")) as url:
        yield url


@pytest.fixture(scope="module")
def browser():
    with chromium() as b:
        yield b


def test_build_save_reload_scenario(server, browser):
    page = browser.new_page(viewport={"width": 1400, "height": 900}, bypass_csp=True)
    page.goto(server)
    page.wait_for_selector("body[data-ready='1']")
    for name in ("box", "point_up_right", "head_updown"):
        page.click(f".gesture[data-gesture='{name}']")
    assert page.locator("#scenario-list li").count() == 3
    page.locator("#scenario-list li").nth(1).locator("input[type=checkbox]").check()
    page.fill("#scenario-name", "browser_scene")
    page.click("#save-scenario")
    page.wait_for_function(
        "document.getElementById('status').textContent.includes('saved scenario browser_scene')"
    )
    page.reload()
    page.wait_for_selector("body[data-ready='1']")
    assert page.locator("#scenario-list li").count() == 0
    page.select_option("#scenario-select", "browser_scene")
    page.click("#load-scenario")
    page.wait_for_function("document.querySelectorAll('#scenario-list li').length === 3")
    names = page.locator("#scenario-list li .name").all_inner_texts()
    assert names == ["box", "point_up_right", "head_updown"]
    assert page.locator("#scenario-list li").nth(1).locator("input[type=checkbox]").is_checked()
    page.close()


def test_upload_generate_play(server, browser, tmp_path):
    page = browser.new_page(viewport={"width": 1400, "height": 900}, bypass_csp=True)
    page.goto(server)
    page.wait_for_selector("body[data-ready='1']")
    page.set_input_files("#song-file", str(SONGS / "beethoven_5.mid"))
    page.wait_for_function(
        "document.getElementById('status').textContent.includes('beethoven_5.mid')", timeout=30000
    )
    page.click("#generate")
    page.wait_for_function(
        "document.getElementById('status').textContent.startsWith('performance')", timeout=30000
    )
    pose0 = page.get_attribute("#pose", "data-pose")
    head0 = float(page.get_attribute("#editor", "data-playhead"))
    page.check("#mute")
    page.click("#play")
    page.wait_for_function(
        f"parseFloat(document.getElementById('editor').dataset.playhead) > {head0 + 1.0}",
        timeout=20000,
    )
    pose1 = page.get_attribute("#pose", "data-pose")
    assert pose1 != pose0  # the robot moved
    page.click("#pause")
    renderer = page.get_attribute("#view", "data-renderer")
    assert renderer in ("3d", "2d")
    page.screenshot(path=str(tmp_path / "studio.png"), full_page=True)  # never into the repo
    page.close()


def test_the_page_runs_under_its_content_security_policy(server, browser):
    """The studio's CSP (no inline script, no eval, no framing) does not break the page itself."""
    page = browser.new_page(viewport={"width": 1200, "height": 800})  # CSP enforced
    violations = []
    page.on("console", lambda m: "Content Security Policy" in m.text and violations.append(m.text))
    resp = page.goto(server)
    assert "frame-ancestors 'none'" in resp.headers["content-security-policy"]
    page.wait_for_selector("body[data-ready='1']")
    page.wait_for_selector("#song option:has-text('mozart_k545.mid')", state="attached")
    assert violations == []
    page.close()
