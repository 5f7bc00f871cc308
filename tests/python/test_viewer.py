"""The viewer page in headless Chromium: it loads from file:// without console errors, and its
screenshot shows the robot where the model puts it. The expected pixels come from the Python module
(softshape.Robot.frame_pose and backbone of the logged state), independent of the page: the page
is opened in its orthographic front view (camera on the -y side, right = +x, up = +z) with the
centre and the visible height (span) given in the URL, so the world point (x, z) is at pixel
(W/2 + (x - cx) H/span, H/2 - (z - cz) H/span) of the W x H canvas. Switching cases by the URL hash
is checked the same way."""
import csv
import io
import json
import os
import shutil
import subprocess
import tempfile

import numpy as np
import pytest

import softshape

selenium = pytest.importorskip("selenium", reason="python3-selenium is not installed")
from selenium import webdriver  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402

Image = pytest.importorskip("PIL.Image", reason="python3-pil is not installed")

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
TIP = (255, 0, 255)  # the tip marker's colour (web/viewer.js TIP_COLOUR)
CENTRE_LINE = (0x20, 0x32, 0x4A)  # the backbone's centre line
WINDOW = (1280, 860)


def work_dir(name):
    path = os.path.join(os.environ.get("SOFTSHAPE_TEST_DIR", tempfile.gettempdir()), name)
    os.makedirs(path, exist_ok=True)
    return path


@pytest.fixture(scope="module")
def browser():
    if not (os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)):
        pytest.skip("chromium and chromium-driver are not installed")
    profile = tempfile.mkdtemp(prefix="softshape-viewer-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                "--no-first-run", "--disable-background-networking", "--disable-component-update",
                "--disable-sync", "--enable-unsafe-swiftshader", "--force-device-scale-factor=1",
                f"--window-size={WINDOW[0]},{WINDOW[1]}", f"--user-data-dir={profile}"]:
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    yield driver
    driver.quit()
    shutil.rmtree(profile, ignore_errors=True)


def cli(*args):
    done = subprocess.run([os.environ["SOFTSHAPE_CLI"], *args], capture_output=True, text=True)
    return done


def open_page(driver, url, case=None):
    driver.get("about:blank")  # a new document even when only the hash differs
    driver.get(url)
    return wait_ready(driver, case)


def wait_ready(driver, case=None):
    def ready(d):
        body = d.find_element(By.TAG_NAME, "body")
        if body.get_attribute("data-ready") != "1":
            return False
        return case is None or body.get_attribute("data-case") == str(case)
    WebDriverWait(driver, 30).until(ready)
    shown = driver.find_element(By.TAG_NAME, "body").get_attribute("data-time")
    return float(shown) if shown else None  # empty for a case without a log


def console_errors(driver):
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def canvas_pixels(driver):
    png = driver.find_element(By.CSS_SELECTOR, "#view canvas").screenshot_as_png
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def log_state(log_path, t, coordinates):
    with open(log_path, newline="") as f:
        rows = list(csv.DictReader(f))
    times = np.array([float(r["t"]) for r in rows])
    k = int(np.argmin(np.abs(times - t)))
    assert abs(times[k] - t) < 1e-6
    return np.array([float(rows[k]["q_" + c.replace(".", "_")]) for c in coordinates])


def to_pixel(point, shape, centre, span):
    h, w = shape[:2]
    return np.array([w / 2 + (point[0] - centre[0]) * h / span,
                     h / 2 - (point[2] - centre[2]) * h / span])


def tip_centroid(pixels):
    mask = (pixels[:, :, 0] >= 230) & (pixels[:, :, 1] <= 40) & (pixels[:, :, 2] >= 230)
    ys, xs = np.nonzero(mask)
    assert len(xs) > 20, "the tip marker is not in the screenshot"
    return np.array([xs.mean(), ys.mean()])


def near_colour(pixels, at, colour, radius=2):
    """Whether a pixel within `radius` of `at` shows `colour` over the white background (at least
    30 % of it: a 1-pixel line is anti-aliased), and not another colour."""
    x, y = int(round(at[0])), int(round(at[1]))
    patch = pixels[max(0, y - radius):y + radius + 1, max(0, x - radius):x + radius + 1]
    d = 255 - patch.reshape(-1, 3).astype(float)
    e = 255 - np.array(colour, dtype=float)
    alpha = d @ e / (e @ e)
    residual = np.abs(d - alpha[:, None] * e).sum(axis=1)
    return bool(np.any((alpha > 0.3) & (residual < 25)))


CENTRE = (0.1, 0.0, 0.2)  # [m]
SPAN = 0.6  # [m]: the visible height of the orthographic view


def front_url(page, t, case=None, extra=""):
    query = (f"view=front&ortho=1&t={t}&center={CENTRE[0]},{CENTRE[1]},{CENTRE[2]}&span={SPAN}"
             f"&ghost=0&tendons=0&tubes=0&platforms=0{extra}")
    if case is not None:
        query = f"case={case}&" + query
    return "file://" + os.path.abspath(page) + "#" + query


def test_the_run_page_shows_the_robot_where_the_model_puts_it(browser):
    folder = work_dir("viewer_run")
    log = os.path.join(folder, "run.csv")
    done = cli("simulate", "--robot", "sv2", "--passive-target", "0.3,0", "--duration", "3",
               "--out", log, "--force", "--viewer")
    assert done.returncode == 0, done.stderr
    page = os.path.join(folder, "run.html")
    assert os.path.exists(page)
    robot = softshape.Robot("sv2")
    for t in (0.0, 1.0, 2.0):
        shown = open_page(browser, front_url(page, t))
        assert shown == pytest.approx(t, abs=1e-9)
        assert console_errors(browser) == []
        pixels = canvas_pixels(browser)
        q = log_state(log, shown, robot.coordinates)
        tip, _ = robot.frame_pose(q, 1)
        expected = to_pixel(tip, pixels.shape, CENTRE, SPAN)
        assert np.linalg.norm(tip_centroid(pixels) - expected) < 2.0, (t, tip)
        # The centre line passes through the model's backbone points (away from the base, where
        # the z axis is drawn over it, and from the tip, which the marker covers).
        points = robot.backbone(q, 8)
        for p in points[3:-3]:
            assert near_colour(pixels, to_pixel(p, pixels.shape, CENTRE, SPAN), CENTRE_LINE), (t, p)
        # ... and not where the robot is not: the mirror image of its bend.
        mirrored = points[-4].copy()
        mirrored[0] = -mirrored[0]
        if abs(points[-4][0]) > 0.02:
            assert not near_colour(pixels, to_pixel(mirrored, pixels.shape, CENTRE, SPAN),
                                   CENTRE_LINE)


def test_cases_switch_by_the_url_hash_and_failed_cases_are_marked(browser):
    folder = work_dir("viewer_experiment")
    spec = os.path.join(folder, "switch.yaml")
    with open(spec, "w", encoding="utf-8") as f:
        # M1's PD of Table IV diverges at 100 Hz (tests/control/sampled_stability_test.cpp).
        f.write("id: SWITCH\nrobot: sv1\nduration: 1.0\n"
                "reference: [{time: 0, target: [0.3, -0.2, 0]}]\ncontrollers:\n"
                '  - {label: "PD+ 15", law: pdplus, kp: 15, kd: 1}\n'
                '  - {label: "PD 32/3", law: pd, kp: 32, kd: 3}\n'
                '  - {label: "PD+ 30", law: pdplus, kp: 30, kd: 1}\n')
    out = os.path.join(folder, "out")
    done = cli("experiment", spec, "--robot", "sv1", "--out", out, "--force", "--no-plots")
    assert done.returncode in (0, 1), done.stderr
    assert "viewer in" in done.stdout, done.stdout
    results = os.path.join(out, "sv1", "switch")
    page = os.path.join(results, "viewer.html")
    logs = sorted(n for n in os.listdir(os.path.join(results, "logs")) if n.endswith(".csv"))
    robot = softshape.Robot("sv1")

    def check_tip(case, shown):
        pixels = canvas_pixels(browser)
        q = log_state(os.path.join(results, "logs", logs[case]), shown, robot.coordinates)
        tip, _ = robot.frame_pose(q, 0)
        expected = to_pixel(tip, pixels.shape, CENTRE, SPAN)
        assert np.linalg.norm(tip_centroid(pixels) - expected) < 2.0, (case, shown, tip)

    shown = open_page(browser, front_url(page, 0.5, case=2), case=2)
    assert console_errors(browser) == []
    check_tip(2, shown)
    items = browser.find_elements(By.CSS_SELECTOR, "#case-list li")
    assert [li.text.splitlines()[0] for li in items] == ["PD+ 15", "PD 32/3", "PD+ 30"]
    assert "current" in items[2].get_attribute("class")
    assert "failed" in items[1].get_attribute("class")
    assert "diverged" in items[1].text
    assert "failed" not in items[0].get_attribute("class")
    # Switch to case 0 and then the diverged case through the hash alone.
    for case in (0, 1):
        browser.execute_script("window.location.hash = arguments[0]",
                               front_url(page, 0.5, case=case).split("#", 1)[1])
        shown = wait_ready(browser, case)
        check_tip(case, shown)
        assert "current" in browser.find_elements(By.CSS_SELECTOR, "#case-list li")[case] \
            .get_attribute("class")
    status = browser.find_element(By.ID, "case-status").text
    assert "PD 32/3" in status and "diverged" in status
    assert console_errors(browser) == []


def test_a_case_without_a_log_is_listed_and_nothing_is_drawn_for_it(browser):
    folder = work_dir("viewer_nolog")
    log = os.path.join(folder, "logs", "000_pd.csv")
    os.makedirs(os.path.dirname(log), exist_ok=True)
    done = cli("simulate", "--robot", "sv1", "--target", "0.2,0,0", "--duration", "1", "--out",
               log, "--force")
    assert done.returncode == 0, done.stderr
    # A summary as the runner writes it for a case that never ran (setup error: no log).
    summary = {"experiment": "NOLOG", "robot": "sv1", "title": "a case without a log",
               "cases": [{"controller": "PD", "variation": "", "status": "ok",
                          "log": "logs/000_pd.csv"},
                         {"controller": "PD bad", "variation": "", "status": "setup error",
                          "message": "kp: value -1: expected > 0", "log": None}]}
    with open(os.path.join(folder, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(summary, f)
    done = cli("view", folder, "--force")
    assert done.returncode == 0, done.stderr
    page = os.path.join(folder, "viewer.html")
    open_page(browser, front_url(page, 0.5, case=0), case=0)
    tip_centroid(canvas_pixels(browser))  # drawn
    open_page(browser, front_url(page, 0.5, case=1), case=1)
    assert console_errors(browser) == []
    pixels = canvas_pixels(browser)
    tip = (pixels[:, :, 0] >= 230) & (pixels[:, :, 1] <= 40) & (pixels[:, :, 2] >= 230)
    assert not tip.any()  # no robot for a case without a log
    overlay = browser.find_element(By.ID, "overlay").text
    assert "no log drawn (setup error: kp: value -1: expected > 0)" in overlay
    item = browser.find_elements(By.CSS_SELECTOR, "#case-list li")[1]
    assert "setup error" in item.text and "failed" in item.get_attribute("class")
