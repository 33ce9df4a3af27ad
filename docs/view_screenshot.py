"""Take the README's screenshot of a ``posecast view`` page with headless Chromium (playwright).

    python docs/view_screenshot.py VIEW.html docs/view.png [--window N] [--frame F]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

from playwright.sync_api import sync_playwright

FLAGS = ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-first-run"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("page")
    parser.add_argument("out")
    parser.add_argument("--window", type=int, default=0, help="window to show")
    parser.add_argument("--frame", type=int, default=None, help="frame to show (default: the last one)")
    parser.add_argument("--size", default="1100x560", help="viewport WxH")
    args = parser.parse_args()
    width, height = map(int, args.size.split("x"))
    profile = tempfile.mkdtemp(prefix="posecast-shot-")
    try:
        with sync_playwright() as p:
            context = p.chromium.launch_persistent_context(profile, executable_path=shutil.which("chromium"), headless=True,
                                                           args=FLAGS, viewport={"width": width, "height": height})  # fmt: skip
            page = context.new_page()
            page.goto(Path(args.page).resolve().as_uri())
            page.wait_for_function("window.posecastView && window.posecastView.ready", timeout=60_000)
            page.locator("#windows tbody tr").nth(args.window).click()
            frame = args.frame if args.frame is not None else int(page.locator("#frame").get_attribute("max"))
            page.evaluate(f"window.posecastView.setFrame({frame})")
            page.wait_for_timeout(300)
            page.screenshot(path=args.out)
            context.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
