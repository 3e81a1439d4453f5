"""Open a report in a headless Chromium and save a screenshot (optional; for checks).

Needs ``selenium`` and a Chromium with its chromedriver (by default
``/usr/bin/chromium`` and ``/usr/bin/chromedriver``); nothing is downloaded.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from gaitscope.errors import MissingDependency

__all__ = ["BrowserShot", "browser_available", "screenshot", "CHROMIUM", "CHROMEDRIVER"]

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
_FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
          "--disable-background-networking", "--disable-component-update", "--disable-sync",
          "--disable-dev-shm-usage", "--hide-scrollbars")


@dataclass
class BrowserShot:
    """What the browser saw: the page title, its console log and the screenshot file."""

    title: str
    png: Path
    log: list[dict] = field(default_factory=list)

    @property
    def severe(self) -> list[dict]:
        """Console entries of level SEVERE (errors)."""
        return [e for e in self.log if e.get("level") == "SEVERE"]


def browser_available(chromium: str = CHROMIUM, chromedriver: str = CHROMEDRIVER) -> str | None:
    """None when a screenshot can be taken, else why not."""
    for exe in (chromium, chromedriver):
        if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
            return f"{exe} is not available"
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed"
    return None


def screenshot(html: str | os.PathLike[str], png: str | os.PathLike[str], *,
               size: tuple[int, int] = (1280, 2000), chromium: str = CHROMIUM,
               chromedriver: str = CHROMEDRIVER, timeout_s: float = 30.0) -> BrowserShot:
    """Open ``html`` (a file) in headless Chromium at ``size`` pixels and save ``png``.

    Raises
    ------
    MissingDependency
        When selenium is not installed.
    """
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        raise MissingDependency("selenium", "dev") from None
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for flag in _FLAGS:
        opts.add_argument(flag)
    opts.add_argument(f"--window-size={size[0]},{size[1]}")
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    profile = tempfile.mkdtemp(prefix="gaitscope-chromium-")
    opts.add_argument(f"--user-data-dir={profile}")
    try:
        driver = webdriver.Chrome(service=Service(chromedriver), options=opts)
        try:
            driver.set_page_load_timeout(timeout_s)
            driver.get(Path(html).resolve().as_uri())
            title = driver.title
            log = driver.get_log("browser")
            driver.save_screenshot(os.fspath(png))
        finally:
            driver.quit()
    finally:                                  # also when the browser fails to start
        shutil.rmtree(profile, ignore_errors=True)
    return BrowserShot(title, Path(png), log)
