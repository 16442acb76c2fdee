"""Helpers for tests that run rerun processes: the `rerun` binary, stopping a child, and a
headless native viewer (Mesa's lavapipe Vulkan driver) driven by ViewerClient."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from tracklens.app.outputs import viewers

from tests.net import free_port

LAVAPIPE_ICD = Path("/usr/share/vulkan/icd.d/lvp_icd.x86_64.json")


def rerun_binary() -> str:
    """The native binary (the venv's `bin/rerun` wraps it in a Python process of its own)."""
    return viewers.rerun_binary()


def stop(proc: subprocess.Popen, *, sigint: bool = False, timeout_s: float = 10.0) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT if sigint else signal.SIGTERM)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout_s)


def ensure_lavapipe() -> None:
    """Mesa's software Vulkan driver, from Debian's packages where it is missing; else skip."""
    if LAVAPIPE_ICD.exists():
        return
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        pytest.skip("Mesa's lavapipe Vulkan driver is missing and cannot be installed (not root)")
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    for cmd in (
        ["apt-get", "update", "-qq"],
        ["apt-get", "install", "-y", "-qq", "mesa-vulkan-drivers"],
    ):
        done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
        if done.returncode != 0:
            pytest.skip(f"could not install mesa-vulkan-drivers: {done.stderr[-400:]}")
    if not LAVAPIPE_ICD.exists():
        pytest.skip("mesa-vulkan-drivers installed but lavapipe's ICD file is not there")


def disable_analytics() -> None:
    subprocess.run([rerun_binary(), "analytics", "disable"], capture_output=True, timeout=30)


@contextlib.contextmanager
def headless_viewer(log_path: Path) -> Iterator:
    """A headless native viewer on 127.0.0.1 (software Vulkan), and a ViewerClient to drive it."""
    from rerun.experimental import ViewerClient

    ensure_lavapipe()
    disable_analytics()
    port = free_port()
    env = {**os.environ, "VK_ICD_FILENAMES": str(LAVAPIPE_ICD), "WGPU_BACKEND": "vulkan"}
    with log_path.open("wb") as log:
        args = ["--headless", "--bind", "127.0.0.1", "--port", str(port), "--renderer", "vulkan"]
        proc = subprocess.Popen(
            [rerun_binary(), *args, "--window-size", "1600x1000", "--hide-welcome-screen"],
            stdout=log,
            stderr=subprocess.STDOUT,
            env=env,
        )
    try:
        deadline = time.monotonic() + 30
        while True:
            if proc.poll() is not None:
                pytest.skip(f"the headless viewer exited: {log_path.read_text()[-600:]}")
            with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), 0.5):
                break
            if time.monotonic() > deadline:
                pytest.skip("the headless viewer did not listen within 30 s")
            time.sleep(0.2)
        yield ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy")
    finally:
        stop(proc)
