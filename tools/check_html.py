"""Open every built page in headless Chromium and fail on what a reader would see broken.

Usage: ``python tools/check_html.py book/_build/html`` (``make check-html``).

For each HTML page it checks that

* MathJax finished and every ``.math`` element was typeset (no raw TeX left, no
  ``merror``);
* every ``<img>`` loaded (``naturalWidth > 0``);
* the console shows no error and no page script threw;
* no request left the machine (only the local server is allowed) and none failed;

and saves a full-page screenshot (JPEG) under ``<build>/../screenshots/``.  The site is
served from a loopback HTTP server, as a reader serving the folder would see it.
``--jobs N`` (default 2) pages are open at once, each in its own tab of the one browser; every page
gets the same checks and the report lists them in the pages' order, whatever N.
The browser is Debian's ``chromium`` (``make chromium`` installs it), driven by
Playwright's bundled driver -- no browser download.
"""

from __future__ import annotations

import argparse
import asyncio
import functools
import http.server
import shutil
import sys
import threading
from pathlib import Path
from urllib.parse import urlparse

SKIP = {"genindex.html", "search.html", "prf-prf.html"}
SCREENSHOT_TIMEOUT_MS = 300_000
SCREENSHOT_QUALITY = 85        # JPEG quality of the screenshots (0-100)
MATHJAX_WAIT = r"""
async () => {
  const maths = Array.from(document.querySelectorAll('.math'));
  // Sphinx includes MathJax only on pages that have math
  if (maths.length && !(window.MathJax && MathJax.startup)) return {ok: false, why: "math present but MathJax not loaded"};
  if (maths.length) await MathJax.startup.promise;
  const raw = maths.filter(e => !e.querySelector('mjx-container')).map(e => e.textContent.slice(0, 80));
  const errors = Array.from(document.querySelectorAll('mjx-merror, [data-mjx-error]')).map(e => e.textContent.slice(0, 80));
  const imgs = Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src);
  // code and text outputs that scroll sideways in the text column (the 88-column rule, CONTRIBUTING.md)
  const widePre = Array.from(document.querySelectorAll('div.cell div.highlight pre, div.cell_output pre'))
    .filter(e => e.scrollWidth > e.clientWidth + 1).map(e => e.textContent.trim().split(String.fromCharCode(10))[0].slice(0, 60));
  // displayed equations that scroll sideways: reported (a count per page), not yet a failure
  // (the TeX source of each, read from MathJax's own list of the typeset math, so the report names it)
  const wideDivs = Array.from(document.querySelectorAll('div.math')).filter(e => e.scrollWidth > e.clientWidth + 1);
  const texOf = new Map();
  if (maths.length) for (const m of MathJax.startup.document.math) {
    const div = m.typesetRoot && m.typesetRoot.closest('div.math');
    if (div) texOf.set(div, (texOf.get(div) || '') + m.math);
  }
  const wideMath = wideDivs.map(e => (texOf.get(e) || e.textContent).replace(/\s+/g, ' ').trim().slice(0, 100));
  return {ok: true, n_math: maths.length, raw, errors, bad_images: imgs, wide_pre: widePre, wide_math: wideMath};
}
"""


def _browser_path() -> str:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    sys.exit("check-html: no chromium on PATH; run `make chromium` (Debian package chromium)")


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("html_dir", type=Path)
    ap.add_argument("--screenshots", type=Path, default=None)
    ap.add_argument("--page", action="append", default=[], metavar="NAME",
                    help="check only pages whose path contains NAME (repeatable), e.g. --page pr_appendix_a")
    ap.add_argument("--list-wide-math", action="store_true",
                    help="name (by their TeX) the displayed equations that scroll sideways")
    ap.add_argument("--fail-wide-math", action="store_true",
                    help="a displayed equation that scrolls sideways is a problem (fails the check)")
    ap.add_argument("--jobs", type=int, default=2,
                    help="pages checked at once, each in its own tab (default 2); the checks and the "
                         "report are the same for any value")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        print(f"check-html: --jobs = {args.jobs} is out of range (integer >= 1)", file=sys.stderr)
        return 2
    root = args.html_dir.resolve()
    if not (root / "index.html").is_file():
        print(f"check-html: {root}/index.html not found; build the book first (`make html`)", file=sys.stderr)
        return 2
    shots = (args.screenshots or root.parent / "screenshots").resolve()
    shots.mkdir(parents=True, exist_ok=True)
    pages = sorted(p for p in root.rglob("*.html") if p.name not in SKIP and "_static" not in p.parts
                   and "_sources" not in p.parts)
    if args.page:
        pages = [p for p in pages if any(n in p.relative_to(root).as_posix() for n in args.page)]

    handler = functools.partial(_Quiet, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}"

    from playwright.async_api import async_playwright

    async def check(context, rel: str) -> tuple[list[str], list[str], dict, Path]:
        """The problems of one page (and its notes, the browser script's result, its screenshot)."""
        problems: list[str] = []
        notes: list[str] = []
        page = await context.new_page()
        page.on("console", lambda m, p=problems: p.append(f"console {m.type}: {m.text}")
                if m.type == "error" else None)
        page.on("pageerror", lambda e, p=problems: p.append(f"page error: {e}"))
        page.on("requestfailed", lambda r, p=problems: p.append(f"request failed: {r.url} ({r.failure})"))

        # p keyword-only: Playwright calls a route handler with as many of (route, request) as it
        # takes positionally (a second positional parameter got the request, and the handler failed)
        async def _route(route, *, p=problems):
            host = urlparse(route.request.url).hostname
            if route.request.url.startswith(base) or route.request.url.startswith("data:"):
                return await route.continue_()
            p.append(f"external request: {route.request.url} (host {host})")
            return await route.abort()

        await page.route("**/*", _route)
        page.set_default_timeout(SCREENSHOT_TIMEOUT_MS)      # a loaded machine is slow, not wrong
        await page.goto(f"{base}/{rel}", wait_until="load")
        res = await page.evaluate(MATHJAX_WAIT)
        if not res.get("ok"):
            problems.append(res.get("why", "MathJax check failed"))
        else:
            problems += [f"unrendered math: {t!r}" for t in res["raw"]]
            problems += [f"MathJax error: {t!r}" for t in res["errors"]]
            problems += [f"image failed to load: {s}" for s in res["bad_images"]]
            problems += [f"code or output scrolls sideways: {t!r}" for t in res["wide_pre"]]
            wide_tex = [f"display scrolls sideways: {t!r}" for t in res["wide_math"]]
            if args.fail_wide_math:
                problems += wide_tex
            elif args.list_wide_math:
                notes = wide_tex
        shot = shots / (rel.replace("/", "__").removesuffix(".html") + ".jpg")
        # the API reference is a long page: on a loaded 2-core machine (the PDF build runs beside this
        # check) its full-page screenshot took over Playwright's default 30 s; the screenshot is
        # evidence to look at, not a speed target.  JPEG, not PNG: Chromium's PNG encoder was most of
        # the screenshot's time (the API page, 1280 x 314 586 pixels: 18.6 s as PNG, 7.5 s as JPEG;
        # the whole check spent more time on screenshots than on loading and typesetting the pages),
        # and at this quality the text stays as legible as on the page
        await page.screenshot(path=str(shot), full_page=True, type="jpeg", quality=SCREENSHOT_QUALITY)
        await page.close()
        return problems, notes, res, shot

    async def run() -> tuple[list[str], int, int]:
        failures: list[str] = []
        total_math = 0
        total_wide_math = 0
        async with async_playwright() as pw:
            browser = await pw.chromium.launch(
                executable_path=_browser_path(), headless=True,
                args=["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                      "--disable-background-networking", "--disable-component-update", "--disable-sync"])
            context = await browser.new_context(viewport={"width": 1280, "height": 900})
            # --jobs pages open at once (each its own tab and renderer), reported in the pages' order
            slots = asyncio.Semaphore(args.jobs)

            async def one(rel: str):
                async with slots:
                    return await check(context, rel)

            rels = [p.relative_to(root).as_posix() for p in pages]
            tasks = [asyncio.ensure_future(one(rel)) for rel in rels]
            try:
                for rel, task in zip(rels, tasks):
                    problems, notes, res, shot = await task
                    if res.get("ok"):
                        total_math += res["n_math"]
                        total_wide_math += len(res["wide_math"])
                    status = "ok" if not problems else "FAIL"
                    wide = f", {len(res['wide_math'])} displays scroll sideways" if res.get("wide_math") else ""
                    print(f"{status:4s} {rel}  ({res.get('n_math', 0)} math elements{wide}) -> "
                          f"{shot.relative_to(shots.parent)}", flush=True)
                    for p in notes:
                        print(f"     (reported) {p}")
                    for p in problems:
                        print(f"     {p}")
                        failures.append(f"{rel}: {p}")
            finally:
                for task in tasks:
                    task.cancel()
                await browser.close()
        return failures, total_math, total_wide_math

    failures, total_math, total_wide_math = asyncio.run(run())
    server.shutdown()
    how = "each a problem" if args.fail_wide_math else "reported only"
    print(f"check-html: {len(pages)} pages, {total_math} math elements ({total_wide_math} displays wider than the "
          f"column, {how}), {len(failures)} problems")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
