"""Rerun's web viewer in a real browser: Debian's Chromium, headless and software-rendered,
driven by Playwright (`tests/test_web_viewer.py`, `bench/web_viewer.py`).

The served viewer is a WebAssembly app drawn on a canvas, so there is no page text to read.
What it has received is read from its own state (`window._handle.viewer_state()`, a protobuf
message: each recording's timelines with the range received and the time cursor), and what it
shows from a screenshot.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

CHROMIUM = Path("/usr/bin/chromium")  # Debian's package `chromium`
# Software rendering (SwiftShader's WebGL), and none of Chromium's calls home.
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
VIEWPORT = {"width": 960, "height": 600}
URL_LINE = re.compile(r"web viewer: open (http://127\.0\.0\.1:\d+/\S+)")


def missing() -> str | None:
    """Why a browser test cannot run here, or None."""
    if not CHROMIUM.is_file():
        return f"no {CHROMIUM} (Debian: apt install chromium; make test installs it as root)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "no playwright (pip install -e '.[dev]')"
    return None


@dataclass(frozen=True)
class Served:
    """A `tracklens run --serve` child and the web viewer URL it printed."""

    process: subprocess.Popen[str]
    url: str
    started: float  # time.monotonic() when the URL was printed


@contextmanager
def served_run(cwd: Path, *args: str, timeout_s: float = 60.0) -> Iterator[Served]:
    """`tracklens run --serve ARGS` in `cwd` until the block ends (then terminated)."""
    process = subprocess.Popen(
        [sys.executable, "-m", "tracklens.app.cli", "run", "--serve", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    try:
        deadline = time.monotonic() + timeout_s
        seen = []
        assert process.stdout is not None
        for line in process.stdout:
            seen.append(line)
            found = URL_LINE.search(line)
            if found:
                break
            if time.monotonic() > deadline:
                raise TimeoutError("no web viewer URL printed:\n" + "".join(seen))
        else:
            raise RuntimeError("tracklens ended before it printed a URL:\n" + "".join(seen))
        yield Served(process, found.group(1), time.monotonic())
    finally:
        process.terminate()
        try:
            process.wait(15)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


@contextmanager
def viewer_page(url: str) -> Iterator[Any]:
    """A Playwright page of headless Chromium on `url`."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport=VIEWPORT)
            page.goto(url)
            yield page
        finally:
            browser.close()


def viewer_state(page: Any) -> bytes | None:
    """The viewer's state message, or None before the app has started."""
    try:
        return bytes(page.evaluate("Array.from(window._handle.viewer_state())"))
    except Exception:  # the app is still loading: no handle yet
        return None


def fields(message: bytes) -> Iterator[tuple[int, int | bytes]]:
    """(field number, value) of a protobuf message: varints as int, length-delimited as bytes
    (fixed 32/64-bit fields as their bytes)."""
    i = 0
    while i < len(message):
        key, i = _varint(message, i)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, i = _varint(message, i)
            yield number, value
        elif wire == 2:
            n, i = _varint(message, i)
            yield number, message[i : i + n]
            i += n
        elif wire in (1, 5):
            n = 8 if wire == 1 else 4
            yield number, message[i : i + n]
            i += n
        else:
            raise ValueError(f"protobuf wire type {wire} at byte {i}")


def _varint(data: bytes, i: int) -> tuple[int, int]:
    value = shift = 0
    while True:
        byte = data[i]
        i += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if not byte & 0x80:
            return value, i


def frames_received(state: bytes, timeline: str = "frame") -> int | None:
    """The newest `timeline` value the viewer holds (of any recording), or None.

    The state's recordings (field 3) list their timelines (field 2): the timeline's name in
    field 1.1, the range received in field 3 (min 1, max 2). Read from rerun 0.41's viewer.
    """
    newest = None
    for number, recording in fields(state):
        if number != 3 or not isinstance(recording, bytes):
            continue
        for inner, entry in _safe_fields(recording):
            if inner != 2 or _field(_field(entry, 1), 1) != timeline.encode():
                continue
            received = _field(entry, 3)
            if not isinstance(received, bytes):
                continue
            high = _field(received, 2) or 0  # a protobuf field left out is 0
            if isinstance(high, int):
                newest = high if newest is None else max(newest, high)
    return newest


def _field(message: int | bytes | None, number: int) -> int | bytes | None:
    """Field `number` of a submessage, or None (no such field, or no submessage)."""
    return dict(_safe_fields(message)).get(number) if isinstance(message, bytes) else None


def _safe_fields(message: bytes) -> list[tuple[int, int | bytes]]:
    try:
        return list(fields(message))
    except (ValueError, IndexError):
        return []


def screenshot(page: Any) -> np.ndarray:
    """The page as a BGR image."""
    png = page.screenshot(timeout=90_000)
    return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)


def field_green(image: np.ndarray, box: tuple[float, float, float, float]) -> float:
    """The fraction of the box (x0, y0, x1, y1 as fractions of the image) that is the simulated
    pitch's saturated green: no part of the viewer's own grey and blue theme is."""
    h, w = image.shape[:2]
    x0, y0, x1, y1 = box
    region = image[int(y0 * h) : int(y1 * h), int(x0 * w) : int(x1 * w)]
    hsv = cv2.cvtColor(region, cv2.COLOR_BGR2HSV)
    green = cv2.inRange(hsv, (40, 80, 60), (85, 255, 255))
    return float(np.count_nonzero(green)) / max(1, green.size)
