"""Drive Debian's headless chromium to open an HTML report: errors, plot data, screenshot.

Used by ``tests/test_html_report.py`` and to take ``docs/img/report.png``::

    .venv/bin/python tests/browser.py out/report.html --screenshot docs/img/report.png

Playwright (python) drives the system chromium (``/usr/bin/chromium``, or
``$FTASTAR_CHROMIUM``) through ``executable_path``, with a fresh user-data
directory and the flags in :data:`FLAGS`; playwright's own browser downloads
are never used.  If playwright cannot launch it, :func:`load_report` falls back
to chromium's own ``--headless --screenshot`` / ``--dump-dom`` (no JavaScript
error collection, no plot data: the result says ``method="cli"``).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

CANDIDATES = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/lib/chromium/chromium")
FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
    "--disable-dev-shm-usage", "--hide-scrollbars", "--mute-audio",
]

#: Collected in the page: every plotly graph div, its traces (type, name, meta, visibility, point count)
#: (``npts``: length of the decoded ``x`` array plotly drew) and whether it has a WebGL canvas.
_PLOTS_JS = """() => Array.from(document.querySelectorAll('.js-plotly-plot')).map(d => ({
  id: d.id,
  n: (d.data || []).length,
  webgl: !!d.querySelector('.gl-container canvas'),
  traces: (d.data || []).map((t, i) => {
    const f = (d._fullData || []).find(ft => ft.index === i) || {};
    return {type: t.type, name: t.name === undefined ? null : String(t.name),
      meta: t.meta === undefined ? null : t.meta,
      visible: t.visible === undefined ? true : t.visible,
      npts: f.x && f.x.length !== undefined ? f.x.length : null};
  })
}))"""

_READY_JS = """() => {
  const ds = Array.from(document.querySelectorAll('.js-plotly-plot'));
  if (!window.Plotly || ds.length === 0) return false;
  return ds.every(d => d._fullLayout && d._fullData &&
    Object.keys(d._fullLayout).filter(k => /^scene\\d*$/.test(k)).every(k => d.querySelector('.gl-container canvas')));
}"""


class BrowserUnavailable(RuntimeError):
    """No chromium binary, or it could not be started at all."""


def find_chromium() -> str | None:
    """Path of a chromium binary: ``$FTASTAR_CHROMIUM``, Debian's, or one on PATH."""
    env = os.environ.get("FTASTAR_CHROMIUM")
    if env and Path(env).is_file():
        return env
    for c in CANDIDATES:
        if Path(c).is_file() and os.access(c, os.X_OK):
            return c
    for name in ("chromium", "chromium-browser"):
        p = shutil.which(name)
        if p:
            return p
    return None


@dataclass
class PageReport:
    method: str  # "playwright" or "cli"
    load_time_s: float
    page_errors: list = field(default_factory=list)
    console_errors: list = field(default_factory=list)
    plots: list = field(default_factory=list)
    pwned: str | None = None  # typeof window.__pwned
    title: str = ""
    text: str = ""  # document.body.innerText (playwright) or the dumped DOM (cli)
    screenshot: bytes | None = None
    launch_error: str | None = None
    actions: object = None  # what the ``actions`` callback returned (playwright only)
    network: list = field(default_factory=list)  # URLs of requests other than file:// and data: (blocked)

    def traces(self, plot: int = 0, role: str | None = None) -> list:
        tr = self.plots[plot]["traces"] if self.plots else []
        return [t for t in tr if role is None or (t.get("meta") or {}).get("role") == role]


def _file_url(path) -> str:
    return Path(path).resolve().as_uri()


def load_report(html_path, *, width: int = 1400, height: int = 1000, screenshot: bool = True,
                element: str | None = None, timeout_s: float = 60.0, settle_ms: int = 700,
                chromium: str | None = None, allow_cli: bool = True, actions=None) -> PageReport:
    """Open ``html_path`` headless; collect errors, the plots' data and a PNG screenshot.

    ``element``: CSS selector to screenshot instead of the viewport (e.g. ``"#ftastar-scene-0"``).
    ``actions``: a callable given the playwright page after the plots are ready (e.g. to click
    the legend); its return value is stored in ``PageReport.actions`` and the screenshot is taken
    after it ran.
    Raises :class:`BrowserUnavailable` if there is no chromium, or playwright fails and
    ``allow_cli`` is false (or the CLI fallback fails too).
    """
    exe = chromium or find_chromium()
    if exe is None:
        raise BrowserUnavailable("chromium not found (apt-get install -y chromium, or set FTASTAR_CHROMIUM)")
    try:
        return _load_playwright(exe, html_path, width, height, screenshot, element, timeout_s, settle_ms, actions)
    except BrowserUnavailable as err:
        if not allow_cli:
            raise
        rep = _load_cli(exe, html_path, width, height, screenshot, timeout_s)
        rep.launch_error = str(err)
        return rep


def _load_playwright(exe, html_path, width, height, screenshot, element, timeout_s, settle_ms, actions) -> PageReport:
    try:
        from playwright.sync_api import Error as PWError
        from playwright.sync_api import sync_playwright
    except ImportError as err:
        raise BrowserUnavailable(f"playwright not importable: {err}") from None
    page_errors, console_errors, network = [], [], []
    with tempfile.TemporaryDirectory(prefix="ftastar-chromium-") as profile, sync_playwright() as p:
        try:
            ctx = p.chromium.launch_persistent_context(
                profile, executable_path=exe, headless=True, args=FLAGS,
                viewport={"width": width, "height": height}, timeout=timeout_s * 1000)
        except PWError as err:
            raise BrowserUnavailable(f"playwright could not launch {exe}: {err}") from None
        try:
            page = ctx.pages[0] if ctx.pages else ctx.new_page()
            page.on("pageerror", lambda e: page_errors.append(str(e)))
            page.on("console", lambda m: console_errors.append(m.text) if m.type == "error" else None)

            def _route(route):  # a self-contained report needs no network: record and block anything else
                url = route.request.url
                if url.startswith(("file:", "data:", "blob:", "about:")):
                    return route.continue_()
                network.append(url)
                return route.abort()

            ctx.route("**/*", _route)
            t0 = time.perf_counter()
            page.goto(_file_url(html_path), wait_until="load", timeout=timeout_s * 1000)
            page.wait_for_function(_READY_JS, timeout=timeout_s * 1000, polling=100)
            load_time = time.perf_counter() - t0
            page.wait_for_timeout(settle_ms)  # let WebGL draw its first frames
            acted = actions(page) if actions is not None else None
            shot = None
            if screenshot:
                shot = page.locator(element).first.screenshot() if element else page.screenshot()
            return PageReport(
                method="playwright", load_time_s=load_time, page_errors=page_errors, console_errors=console_errors,
                plots=page.evaluate(_PLOTS_JS), pwned=page.evaluate("() => typeof window.__pwned"),
                title=page.title(), text=page.evaluate("() => document.body.innerText"), screenshot=shot,
                actions=acted, network=network)
        finally:
            ctx.close()


def _load_cli(exe, html_path, width, height, screenshot, timeout_s) -> PageReport:
    """chromium's own headless mode: a screenshot and the DOM after scripts ran."""
    url = _file_url(html_path)
    with tempfile.TemporaryDirectory(prefix="ftastar-chromium-") as profile:
        base = [exe, *FLAGS, f"--user-data-dir={profile}", f"--window-size={width},{height}",
                "--virtual-time-budget=15000"]
        t0 = time.perf_counter()
        try:
            dom = subprocess.run([*base, "--dump-dom", url], capture_output=True, text=True, timeout=timeout_s)
        except (OSError, subprocess.TimeoutExpired) as err:
            raise BrowserUnavailable(f"{exe} --dump-dom failed: {err}") from None
        if dom.returncode != 0 or not dom.stdout:
            raise BrowserUnavailable(f"{exe} --dump-dom exited {dom.returncode}: {dom.stderr[-500:]}")
        load_time = time.perf_counter() - t0
        shot = None
        if screenshot:
            png = Path(profile) / "shot.png"
            subprocess.run([*base, f"--screenshot={png}", url], capture_output=True, timeout=timeout_s)
            shot = png.read_bytes() if png.is_file() else None
    return PageReport(method="cli", load_time_s=load_time, text=dom.stdout, screenshot=shot)


def png_stats(png: bytes) -> dict:
    """Pixel statistics of a PNG: size, grey-level standard deviation, distinct colours."""
    import io

    import numpy as np
    from PIL import Image

    img = Image.open(io.BytesIO(png)).convert("RGB")
    a = np.asarray(img, dtype=np.float64)
    small = np.asarray(img.resize((max(1, img.width // 4), max(1, img.height // 4))))
    return {"width": img.width, "height": img.height, "std": float(a.mean(axis=2).std()),
            "colours": int(len(np.unique(small.reshape(-1, 3), axis=0)))}


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("html")
    ap.add_argument("--screenshot", help="write a PNG here")
    ap.add_argument("--element", help="CSS selector to capture instead of the viewport")
    ap.add_argument("--width", type=int, default=1400)
    ap.add_argument("--height", type=int, default=1000)
    args = ap.parse_args(argv)
    rep = load_report(args.html, width=args.width, height=args.height, screenshot=bool(args.screenshot),
                      element=args.element)
    if args.screenshot and rep.screenshot:
        Path(args.screenshot).parent.mkdir(parents=True, exist_ok=True)
        Path(args.screenshot).write_bytes(rep.screenshot)
    summary = {"method": rep.method, "load_time_s": round(rep.load_time_s, 2), "page_errors": rep.page_errors,
               "console_errors": rep.console_errors, "network": rep.network, "pwned": rep.pwned,
               "plots": [{"id": p["id"], "traces": p["n"], "webgl": p["webgl"]} for p in rep.plots],
               "screenshot": png_stats(rep.screenshot) if rep.screenshot else None}
    print(json.dumps(summary, indent=1))
    return 0 if not rep.page_errors else 1


if __name__ == "__main__":
    raise SystemExit(main())
