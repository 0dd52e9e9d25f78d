"""Headless Chromium for the tests that read a page (the report, the grading report, the
notebook in JupyterLab), through chromedriver (Debian's chromium and chromium-driver, which
``make`` installs), never selenium-manager's downloads. Without them a test that asks for
one is skipped with a reason, except where ``CI=true``, where it fails."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")


def browser(profile: Path, size: str = "1366,900") -> object:
    """A headless Chromium with its profile in ``profile``, its window ``size``."""
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        missing.append("the selenium package (pip install '.[test]')")
    if missing:
        why = (f"headless Chromium is missing: {', '.join(missing)} (make installs the "
               "Debian packages chromium and chromium-driver)")
        if os.environ.get("CI") == "true":
            pytest.fail(f"{why}; CI=true requires it", pytrace=False)
        pytest.skip(why)
    os.environ["SE_OFFLINE"] = "true"   # selenium-manager: nothing fetched, ever
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", f"--user-data-dir={profile}",
                f"--window-size={size}"):
        options.add_argument(arg)
    return webdriver.Chrome(service=Service(executable_path=str(CHROMEDRIVER)),
                            options=options)
