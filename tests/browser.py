"""A page opened in headless Chromium (Debian's `chromium`), driven over the Chrome DevTools
Protocol with `websockets`: what the page logged as errors, how its images decoded, its tables,
and a screenshot at a fixed viewport.

Where chromium is missing the tests that use this skip, except when NAVLEARN_REQUIRE_BROWSER=1
(as `.ci/run` sets it, having installed it): then they fail.
"""

from __future__ import annotations

import asyncio
import base64
import itertools
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

VIEWPORT = (1280, 2000)
"""Width, height [px] of the screenshots."""
PAGE_FACTS = """JSON.stringify({
  images: Array.from(document.images).map(i => ({src: i.src.slice(0, 40), complete: i.complete,
                                                  width: i.naturalWidth, height: i.naturalHeight})),
  tables: Array.from(document.querySelectorAll('table')).map(t => ({
    rows: t.rows.length, columns: t.rows.length ? t.rows[0].cells.length : 0,
    height: t.getBoundingClientRect().height})),
  title: document.title,
  overflow: document.documentElement.scrollWidth - window.innerWidth,
})"""
"""Evaluated in the page after it loaded: every image's decoded size, every table's shape and
rendered height, and how far [px] the page is wider than the window."""


@dataclass
class PageReport:
    """What the browser made of a page."""

    errors: list[str]
    """Console errors, uncaught exceptions and error log entries (failed loads)."""
    images: list[dict[str, Any]]
    tables: list[dict[str, Any]]
    title: str
    overflow: int
    """Page width beyond the window [px] (> 0: a horizontal scroll bar)."""
    screenshot: Path


def chromium() -> str:
    """The chromium executable; skips (or fails, with NAVLEARN_REQUIRE_BROWSER=1) without one."""
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        if os.environ.get("NAVLEARN_REQUIRE_BROWSER") == "1":
            pytest.fail("chromium is not installed (Debian: apt-get install chromium)")
        pytest.skip("chromium is not installed (Debian: apt-get install chromium)")
    return path


def open_page(html: Path, screenshot: Path, timeout: float = 60.0) -> PageReport:
    """Load `html` in a fresh headless Chromium at `VIEWPORT`, and save a full-viewport PNG at
    `screenshot`."""
    # ignore_cleanup_errors: a chromium helper can still be writing its profile as the folder goes;
    # scratch: its TMPDIR, where it puts the singleton folder a killed browser leaves behind
    with (
        tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile,
        tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as scratch,
    ):
        proc = subprocess.Popen(
            [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--remote-debugging-port=0", f"--user-data-dir={profile}",
             f"--window-size={VIEWPORT[0]},{VIEWPORT[1]}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
            env={**os.environ, "TMPDIR": scratch},
        )  # fmt: skip
        try:
            port = _devtools_port(Path(profile), proc, timeout)
            return asyncio.run(asyncio.wait_for(_inspect(_page_socket(port), html, screenshot), timeout))
        finally:
            os.killpg(proc.pid, signal.SIGKILL)  # the browser and its helper processes (renderer, GPU, ...)
            proc.wait(10)


def _devtools_port(profile: Path, proc: subprocess.Popen, timeout: float) -> int:
    """The DevTools port chromium chose (its profile's DevToolsActivePort file)."""
    active, deadline = profile / "DevToolsActivePort", time.monotonic() + timeout
    while not (active.is_file() and active.read_text().strip()):
        if proc.poll() is not None or time.monotonic() > deadline:
            raise AssertionError(f"chromium did not open its DevTools port (exit code {proc.poll()})")
        time.sleep(0.05)
    return int(active.read_text().split()[0])


def _page_socket(port: int) -> str:
    """The DevTools WebSocket of the browser's first page (no proxy: it is on loopback)."""
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    with opener.open(f"http://127.0.0.1:{port}/json/list", timeout=10) as response:
        targets = json.loads(response.read())
    return next(t["webSocketDebuggerUrl"] for t in targets if t["type"] == "page")


async def _inspect(url: str, html: Path, screenshot: Path) -> PageReport:
    import websockets

    ids = itertools.count(1)
    errors: list[str] = []
    async with websockets.connect(url, proxy=None, max_size=None) as ws:
        events: list[dict[str, Any]] = []

        async def call(method: str, **params: Any) -> dict[str, Any]:
            msg_id = next(ids)
            await ws.send(json.dumps({"id": msg_id, "method": method, "params": params}))
            while True:
                msg = json.loads(await ws.recv())
                if msg.get("id") == msg_id:
                    assert "error" not in msg, f"{method}: {msg['error']}"
                    return dict(msg.get("result", {}))
                events.append(msg)

        for domain in ("Page", "Runtime", "Log"):
            await call(f"{domain}.enable")
        await call("Emulation.setDeviceMetricsOverride", width=VIEWPORT[0], height=VIEWPORT[1], deviceScaleFactor=1,
                   mobile=False)  # fmt: skip
        await call("Page.navigate", url=html.resolve().as_uri())
        while not any(e.get("method") == "Page.loadEventFired" for e in events):
            events.append(json.loads(await ws.recv()))
        facts = json.loads(
            (await call("Runtime.evaluate", expression=PAGE_FACTS, returnByValue=True))["result"]["value"]
        )
        shot = await call("Page.captureScreenshot", format="png")
        for e in events:
            params = e.get("params", {})
            if e.get("method") == "Runtime.consoleAPICalled" and params["type"] in ("error", "assert"):
                errors.append(" ".join(str(a.get("value", a.get("description"))) for a in params["args"]))
            elif e.get("method") == "Runtime.exceptionThrown":
                errors.append(params["exceptionDetails"].get("text", "exception"))
            elif e.get("method") == "Log.entryAdded" and params["entry"]["level"] == "error":
                errors.append(params["entry"]["text"])
    screenshot.write_bytes(base64.b64decode(shot["data"]))
    return PageReport(errors, facts["images"], facts["tables"], facts["title"], facts["overflow"], screenshot)


def assert_renders(report: PageReport, images: int) -> None:
    """No error, `images` images all decoded, every table with a header and a row and drawn, no
    horizontal scrolling of the page, and a screenshot at `VIEWPORT` that is not blank."""
    from PIL import Image

    assert report.errors == []
    assert len(report.images) == images
    broken = [i for i in report.images if not (i["complete"] and i["width"] > 0 and i["height"] > 0)]
    assert broken == []
    assert report.tables and all(t["rows"] >= 2 and t["columns"] >= 2 and t["height"] > 0 for t in report.tables)
    assert report.overflow <= 0  # a wide table scrolls inside itself, not the page
    shot = Image.open(report.screenshot)
    assert shot.size == VIEWPORT
    lo, hi = shot.convert("L").getextrema()
    assert hi - lo > 100  # text and figures on the page, not a blank one
