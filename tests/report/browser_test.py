#!/usr/bin/env python3
"""The HTML reports in a real browser: headless Chromium renders the report of
each fixture folder (tests/report/data); the screenshots must show a page with
the report's plots (not a blank page, not an error page), and Chromium's
network log must show no request made by the page.

Usage: browser_test.py REWARDC DATA_DIR [--keep DIR] [--height PX]
Exits 77 (skipped) when Chromium or Pillow (python3-pil, to read the
screenshots) is not installed, 1 on a failed check, 0 when every check holds.
Two controls prove the checks can fail: a page that fetches things must show
requests in the log, and the error page of a missing file must fail the
screenshot check. --keep DIR keeps the checked screenshots there (the ones in
docs/report.md were made so); --height sets the window's height (1600 px).
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

try:
    from PIL import Image
except ImportError:  # reported as a skip in main()
    Image = None

SKIPPED = 77
# Okabe and Ito's colours the plots draw with (report/plot.cc)
PALETTE = {
    "blue": (0x00, 0x72, 0xB2),
    "orange": (0xE6, 0x9F, 0x00),
    "green": (0x00, 0x9E, 0x73),
    "vermillion": (0xD5, 0x5E, 0x00),
    "sky": (0x56, 0xB4, 0xE9),
}


def chromium_path():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def render(chromium, url, png, width, height, net_log, work):
    """Screenshots url; returns the seconds Chromium took and why it made no
    screenshot (empty when it made one)."""
    profile = tempfile.mkdtemp(prefix="profile-", dir=work)  # fresh: no cache, no state
    cmd = [chromium, "--headless", "--no-sandbox", "--disable-gpu",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--no-first-run", "--hide-scrollbars", "--user-data-dir=" + profile,
           # nothing can be looked up, so nothing could be fetched even if asked for
           "--host-resolver-rules=MAP * ~NOTFOUND",
           "--log-net-log=" + net_log,
           "--screenshot=" + png, "--window-size=%d,%d" % (width, height), url]
    start = time.monotonic()
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, timeout=180)
    seconds = time.monotonic() - start
    if done.returncode != 0 or not os.path.exists(png):
        # the page did not load (Chromium says why on its last lines)
        lines = done.stderr.decode(errors="replace").strip().splitlines()
        return seconds, "no screenshot (exit %d): %s" % (done.returncode, lines[-1] if lines else "")
    return seconds, ""


def page_requests(net_log):
    """URLs of requests a page started (Chromium's own have no origin)."""
    with open(net_log, encoding="utf-8", errors="replace") as f:
        text = f.read()
    try:
        log = json.loads(text)
    except ValueError:  # a log cut short at exit: close its event list
        log = json.loads(text.rstrip().rstrip(",") + "]}")
    names = {v: k for k, v in log["constants"]["logEventTypes"].items()}
    found = []
    for event in log.get("events", []):
        params = event.get("params") or {}
        if names.get(event.get("type")) == "URL_REQUEST_START_JOB" and "url" in params:
            if params.get("initiator") != "not an origin":
                found.append(params["url"])
    return found


def screenshot_problems(png, min_colours=2):
    """What is wrong with a screenshot of a report (empty list: nothing)."""
    with Image.open(png) as img:
        rgb = img.convert("RGB")
    pixels = rgb.width * rgb.height
    problems = []
    data = rgb.getdata()
    ink = sum(1 for r, g, b in data if r < 235 or g < 235 or b < 235)
    if ink < 0.02 * pixels:
        problems.append("blank: %.2f%% of the pixels are not white" % (100.0 * ink / pixels))
    # distinct colours at 5 bits per channel (anti-aliasing makes many)
    distinct = {(r >> 3, g >> 3, b >> 3) for r, g, b in set(data)}
    if len(distinct) < 40:
        problems.append("only %d distinct colours" % len(distinct))
    counts = {}
    for count, (r, g, b) in rgb.getcolors(maxcolors=pixels):
        for name, (pr, pg, pb) in PALETTE.items():
            if abs(r - pr) < 28 and abs(g - pg) < 28 and abs(b - pb) < 28:
                counts[name] = counts.get(name, 0) + count
    drawn = [name for name in PALETTE if counts.get(name, 0) >= 40]
    if len(drawn) < min_colours:
        problems.append("plot colours missing: %s drawn (pixels per colour %s)" % (drawn, counts))
    return problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rewardc")
    parser.add_argument("data")
    parser.add_argument("--keep", help="keep the checked screenshots in this folder")
    parser.add_argument("--height", type=int, default=1600, help="window height")
    args = parser.parse_args()
    rewardc, data = args.rewardc, args.data
    chromium = chromium_path()
    if chromium is None:
        print("SKIPPED: chromium is not installed (scripts/install-deps installs it)")
        return SKIPPED
    if Image is None:
        print("SKIPPED: Pillow (python3-pil) is not installed for %s (scripts/install-deps "
              "installs it)" % sys.executable)
        return SKIPPED
    work = tempfile.mkdtemp(prefix="report_browser_")
    failures = []
    try:
        tall = args.height
        cases = [("design", 1200, tall), ("design", 390, max(844, tall)), ("train", 1200, tall),
                 ("tune", 1200, tall), ("eval", 1200, tall)]
        for kind, width, height in cases:
            html = os.path.join(work, "%s-%d.html" % (kind, width))
            subprocess.run([rewardc, "report", os.path.join(data, kind), "--out", html],
                           check=True, stdout=subprocess.DEVNULL)
            with open(html, encoding="utf-8") as f:
                text = f.read()
            for url in ("http:", "https:", "file:", "//"):
                if url in text:
                    failures.append("%s: the HTML holds `%s`" % (kind, url))
            png = os.path.join(work, "%s-%d.png" % (kind, width))
            net_log = os.path.join(work, "%s-%d.netlog.json" % (kind, width))
            seconds, error = render(chromium, "file://" + html, png, width, height, net_log, work)
            problems = [error] if error else screenshot_problems(png)
            requests = page_requests(net_log)
            if requests:
                problems.append("the page made requests: %s" % requests[:5])
            print("%-6s %4d px: %6.1f KB, Chromium %.1f s, %s" % (
                kind, width, len(text.encode()) / 1024.0, seconds,
                "ok" if not problems else "; ".join(problems)))
            failures += ["%s at %d px: %s" % (kind, width, p) for p in problems]
            if args.keep and not error:
                os.makedirs(args.keep, exist_ok=True)
                shutil.copyfile(png, os.path.join(args.keep, "%s-%d.png" % (kind, width)))

        # controls: the checks can fail
        fetching = os.path.join(work, "fetching.html")
        with open(fetching, "w", encoding="utf-8") as f:
            f.write("<!DOCTYPE html><html><body><h1>x</h1>"
                    "<img src=\"http://img.invalid/a.png\">"
                    "<div style=\"background:url(https://bg.invalid/b.png)\">y</div>"
                    "</body></html>")
        net_log = os.path.join(work, "fetching.netlog.json")
        render(chromium, "file://" + fetching, os.path.join(work, "fetching.png"), 400, 300,
               net_log, work)
        if len(page_requests(net_log)) < 2:
            failures.append("control: the network log shows no request of a page that fetches two")
        # a report that does not exist, and a page without plots (as an error page is)
        _, error = render(chromium, "file://" + os.path.join(work, "no-such-report.html"),
                          os.path.join(work, "missing.png"), 1200, 900,
                          os.path.join(work, "missing.netlog.json"), work)
        if not error:
            failures.append("control: a missing report gave a screenshot")
        plain = os.path.join(work, "plain.html")
        with open(plain, "w", encoding="utf-8") as f:
            f.write("<!DOCTYPE html><html><body style=\"font:20px sans-serif;color:#555\">"
                    "<h1>This page isn't working</h1><p>ERR_FILE_NOT_FOUND</p></body></html>")
        _, error = render(chromium, "file://" + plain, os.path.join(work, "plain.png"), 1200, 900,
                          os.path.join(work, "plain.netlog.json"), work)
        if error or not screenshot_problems(os.path.join(work, "plain.png")):
            failures.append("control: a page without plots passed the screenshot check")
        print("controls: %s" % ("ok" if not failures else "see below"))
    finally:
        if failures:
            print("screenshots kept in %s" % work)
        else:
            shutil.rmtree(work, ignore_errors=True)
    for f in failures:
        print("FAILED: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
