"""The first screen of a report page as a PNG (for docs/report.md), by headless Chromium.

Run: .venv/bin/python analysis/report_screenshot.py REPORT_DIR [--out docs/report_first_screen.png] [--size 1280x900]

REPORT_DIR is a folder written by ``sixplusthree report``; its ``index.html`` (self-contained: CSS
inline, figures as data URIs) is opened from disk in a fresh Chromium profile, on no network, and
the window's first screen is written through the atomic writer. Chromium is found as the 3D view
finds it (:func:`sixplusthree.view.screenshot.find_chromium`); the process is waited for and ends
with the script.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

from sixplusthree.io import write_atomic
from sixplusthree.view.screenshot import INSTALL_HINT, chromium_command, find_chromium


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", metavar="REPORT_DIR", help="a report folder (with index.html)")
    ap.add_argument("--out", default="docs/report_first_screen.png", metavar="FILE.png", help="the picture")
    ap.add_argument("--size", default="1280x900", metavar="WxH", help="window size in pixels (default 1280x900)")
    args = ap.parse_args(argv)
    page = Path(args.report) / "index.html"
    if not page.is_file():
        sys.stderr.write(f"report_screenshot: error: {page} is not a file (a folder written by sixplusthree report)\n")
        return 2
    w, h = (int(v) for v in args.size.lower().split("x"))
    exe = find_chromium()
    if exe is None:
        sys.stderr.write(f"report_screenshot: error: headless Chromium not found; {INSTALL_HINT}\n")
        return 2
    with tempfile.TemporaryDirectory(prefix="sixplusthree-report-shot-") as tmp:
        png, profile = Path(tmp) / "shot.png", Path(tmp) / "profile"
        profile.mkdir()
        cmd = chromium_command(exe, page.resolve().as_uri(), str(png), str(profile), (w, h))
        subprocess.run(cmd, capture_output=True, text=True, timeout=180, stdin=subprocess.DEVNULL, check=False)
        if not png.is_file() or png.stat().st_size == 0:
            sys.stderr.write("report_screenshot: error: chromium wrote no screenshot\n")
            return 1
        write_atomic(args.out, png.read_bytes(), what="--out")
    print(f"wrote {args.out} ({w} x {h}) from {page}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
