"""Opens a cylrun report.html in headless Chromium (Debian's package) and checks that it loads
without console errors or failed requests and that every <img> has loaded (naturalWidth > 0);
writes a full-page screenshot. Exit 1 on any failure.

    python report_page.py REPORT_DIR/report.html SCREENSHOT.png [MIN_IMAGES]
"""

import pathlib
import sys

from playwright.sync_api import sync_playwright


def main() -> int:
    page_path = pathlib.Path(sys.argv[1]).resolve()
    shot = sys.argv[2]
    min_images = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    errors = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on("requestfailed", lambda r: errors.append(f"request failed: {r.url}"))
        page.goto(page_path.as_uri(), wait_until="load")
        images = page.eval_on_selector_all(
            "img",
            "imgs => imgs.map(i => ({src: i.getAttribute('src'), ok: i.complete && i.naturalWidth > 0}))",
        )
        page.screenshot(path=shot, full_page=True)
        browser.close()
    broken = [i["src"] for i in images if not i["ok"]]
    if errors or broken or len(images) < min_images:
        print(f"report page {page_path}:", file=sys.stderr)
        for e in errors:
            print(f"  console: {e}", file=sys.stderr)
        for b in broken:
            print(f"  image did not load: {b}", file=sys.stderr)
        print(f"  {len(images)} images (at least {min_images} expected)", file=sys.stderr)
        return 1
    print(f"report page: {len(images)} images loaded, no console errors; screenshot {shot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
