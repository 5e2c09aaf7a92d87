"""Headless Chromium through selenium, for the tests, the benchmark and the screenshot.

Debian's ``chromium`` and ``chromium-driver`` packages (``/usr/bin/chromium``,
``/usr/bin/chromedriver``). Chromium is started with every background service off
(no network, no first-run, no sync) and a fresh profile, so that it reaches nothing.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from typing import Any

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-default-apps", "--disable-extensions", "--no-default-browser-check",
    "--hide-scrollbars", "--force-device-scale-factor=1",
]


class BrowserMissingError(RuntimeError):
    """No headless Chromium with its driver on this machine (the reason says what)."""


def find_browser() -> tuple[str, str]:
    """Paths of chromium and chromedriver, or BrowserMissingError with the reason."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        raise BrowserMissingError("selenium is not installed (pip install -e '.[dev]')") from None
    browser = os.environ.get("ABM_CHROMIUM") or shutil.which("chromium") or \
        shutil.which("chromium-browser")
    driver = os.environ.get("ABM_CHROMEDRIVER") or shutil.which("chromedriver")
    if not browser or not driver:
        missing = " and ".join(n for n, p in (("chromium", browser), ("chromedriver", driver))
                               if not p)
        raise BrowserMissingError(f"no {missing} on this machine "
                             "(apt-get install chromium chromium-driver)")
    return browser, driver


@contextlib.contextmanager
def chromium(width: int = 1200, height: int = 1000, performance_log: bool = False
             ) -> Iterator[Any]:
    """A selenium WebDriver of headless Chromium with a throw-away profile."""
    browser, driver_path = find_browser()
    os.environ.setdefault("SE_AVOID_STATS", "true")  # selenium manager: no telemetry
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="abm-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for flag in [*CHROMIUM_FLAGS, f"--user-data-dir={profile}",
                 f"--window-size={width},{height}"]:
        options.add_argument(flag)
    if performance_log:
        options.set_capability("goog:loggingPrefs", {"performance": "ALL", "browser": "ALL"})
    try:
        driver = webdriver.Chrome(service=Service(driver_path), options=options)
    except Exception as exc:  # a broken install: say why, in one line
        shutil.rmtree(profile, ignore_errors=True)
        raise BrowserMissingError(f"chromium did not start: {str(exc).splitlines()[0]}") from None
    try:
        driver.get("about:blank")  # off the new-tab page before anything is measured
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def wait_ready(driver: Any, timeout: float = 20.0) -> None:
    """Wait until the view has decoded its data and drawn (raise on its error)."""
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        state = driver.execute_script(
            "var v = window.abmView; return v ? [v.ready && v.stats && v.stats.drawn > 0, "
            "v.error] : [false, null];")
        if state[1]:
            raise RuntimeError(f"the view failed: {state[1]}")
        if state[0]:
            return
        time.sleep(0.02)
    raise TimeoutError("the view did not draw its first frame in time")


INTERNAL_SCHEMES = ("chrome://", "chrome-untrusted://", "devtools://", "data:")


def requests_made(driver: Any) -> list[str]:
    """URLs of the requests in the performance log since the last call (the driver must
    be started with ``performance_log``), less the browser's own pages (chrome://: its
    new-tab page loading at start-up) and data: URLs, which never leave the machine."""
    import json

    urls = []
    for entry in driver.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message["method"] == "Network.requestWillBeSent":
            url = message["params"]["request"]["url"]
            if not url.startswith(INTERNAL_SCHEMES):
                urls.append(url)
    return urls
