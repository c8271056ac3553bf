"""A screenshot of one section of a build's report (default: the roadmap) with headless chromium.

    python scripts/report_screenshot.py out/demo docs/report-roadmap.png [--section roadmap] [--width 900]

Writes ``OUT/report.html`` when it is missing, opens it in headless chromium (selenium, as
``tests/report`` does), and saves the section as a PNG, reduced with PIL to at most 300 KB.
"""

from __future__ import annotations

import argparse
import io
import shutil
import sys
import tempfile
from pathlib import Path

from PIL import Image

from swarmtopo.report import write_report

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
MAX_BYTES = 300_000


def screenshot(page: Path, section: str, width: int) -> bytes:
    """PNG bytes of the element ``section#<section>`` of `page`."""
    from selenium import webdriver  # lazy: only this script needs a browser
    from selenium.webdriver.chrome.service import Service  # lazy: as above
    from selenium.webdriver.common.by import By  # lazy: as above

    chromium = next((p for p in map(shutil.which, CHROMIUM_NAMES) if p), None)
    driver_path = shutil.which("chromedriver")
    if chromium is None or driver_path is None:
        raise SystemExit("needs chromium and chromedriver on PATH")
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        for arg in ("--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-dev-shm-usage",
                    f"--user-data-dir={profile}", f"--window-size={width},1400", "--hide-scrollbars"):
            opts.add_argument(arg)
        driver = webdriver.Chrome(service=Service(driver_path), options=opts)
        try:
            driver.get(page.resolve().as_uri())
            element = driver.find_element(By.CSS_SELECTOR, f"section#{section}")
            driver.execute_script("arguments[0].scrollIntoView();", element)
            return bytes(element.screenshot_as_png)
        finally:
            driver.quit()


def shrink(png: bytes, limit: int = MAX_BYTES) -> bytes:
    """`png` as an optimised palette PNG, scaled down until it is under `limit` bytes."""
    image = Image.open(io.BytesIO(png)).convert("RGB")
    while True:
        buf = io.BytesIO()
        image.quantize(colors=128).save(buf, format="PNG", optimize=True)
        if buf.tell() <= limit or image.width < 300:
            return buf.getvalue()
        image = image.resize((int(image.width * 0.85), int(image.height * 0.85)), Image.LANCZOS)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="output folder of swarmtopo build or run")
    ap.add_argument("png", type=Path, help="screenshot file")
    ap.add_argument("--section", default="roadmap", help="section id of the report (default roadmap)")
    ap.add_argument("--width", type=int, default=900, help="browser window width in pixels (default 900)")
    args = ap.parse_args(argv)
    page = args.out / "report.html"
    if not page.exists():
        write_report(args.out)
    data = shrink(screenshot(page, args.section, args.width))
    args.png.parent.mkdir(parents=True, exist_ok=True)
    args.png.write_bytes(data)
    print(f"wrote {args.png}: {len(data) / 1000:.0f} KB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
