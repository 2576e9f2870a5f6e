"""Headless Chromium for the tests that look at a page (Debian's `chromium-headless-shell`, which
scripts/setup.sh installs), driven over the DevTools protocol on a pipe (`--remote-debugging-pipe`: no
port to open, no websocket library): evaluate JavaScript, wait for page state, take screenshots.

Nothing leaves the machine: every host name but localhost resolves to nothing, any request that is not
to loopback goes to a loopback proxy port that refuses it, and Chromium's own background traffic
(updates, sync, metrics) is switched off. WebGL runs on the CPU (SwiftShader)."""

from __future__ import annotations

import base64
import contextlib
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from support import skip_or_fail_under_ci

BINARY = "chromium-headless-shell"
NO_NETWORK = [
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE localhost, EXCLUDE 127.0.0.1",
    "--proxy-server=http://127.0.0.1:9",  # the discard port: nothing listens, the request fails
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-domain-reliability", "--disable-breakpad", "--metrics-recording-only", "--no-first-run",
    "--no-default-browser-check", "--disable-features=OptimizationHints,MediaRouter,Translate",
]


def browser_binary() -> str:
    """The browser, else the test is skipped, except under CI=true, where it fails."""
    found = shutil.which(BINARY)
    if found:
        return found
    message = (f"{BINARY} is not installed (Debian: `apt-get install {BINARY}`; scripts/setup.sh installs it "
               "where the distribution has it).")
    skip_or_fail_under_ci(message)


class Browser:
    """One headless page; `with Browser() as page: page.open(url); page.wait_for(js); page.screenshot()`."""

    def __init__(self, width: int = 1280, height: int = 800, binary: str | None = None):
        commands_read, self._commands = os.pipe()  # Chromium reads commands on its fd 3
        self._replies, replies_write = os.pipe()  # and writes replies on its fd 4
        self._profile = tempfile.mkdtemp(prefix="lfs-browser-")

        def as_fds_3_and_4() -> None:
            os.dup2(commands_read, 3)
            os.dup2(replies_write, 4)

        self.process = subprocess.Popen(
            [binary or browser_binary(), "--headless", "--no-sandbox", "--remote-debugging-pipe",
             "--use-angle=swiftshader", "--enable-unsafe-swiftshader", f"--window-size={width},{height}",
             f"--user-data-dir={self._profile}", *NO_NETWORK, "about:blank"],
            preexec_fn=as_fds_3_and_4, pass_fds=(3, 4), stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(commands_read)
        os.close(replies_write)
        self._buffer, self._next_id, self._session = b"", 0, None
        target = self.send("Target.createTarget", url="about:blank")["targetId"]
        self._session = self.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _message(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._replies], [], [], left)[0]:
                raise TimeoutError("the browser did not answer in time")
            chunk = os.read(self._replies, 1 << 20)
            if not chunk:
                raise RuntimeError(f"the browser exited (code {self.process.poll()})")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def send(self, method: str, timeout: float = 120, **params) -> dict:
        """One DevTools command; its result (events arriving meanwhile are dropped). `timeout` bounds a hang
        only: software WebGL on 2 busy cores can take many seconds to draw a frame."""
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params}
        if self._session:
            message["sessionId"] = self._session
        os.write(self._commands, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self._message(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def open(self, url: str) -> None:
        self.send("Page.navigate", url=url)

    def evaluate(self, expression: str, await_promise: bool = False):
        """The JSON value of a JavaScript expression; an exception in it raises here."""
        result = self.send("Runtime.evaluate", expression=expression, returnByValue=True,
                           awaitPromise=await_promise)
        if "exceptionDetails" in result:
            raise RuntimeError(result["exceptionDetails"].get("exception", {}).get("description", result))
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout: float, what: str):
        """The expression's value once truthy, polled every 0.2 s; TimeoutError naming `what` after
        `timeout` seconds."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            time.sleep(0.2)
        raise TimeoutError(f"the page did not get to: {what} (within {timeout:g} s)")

    def next_frames(self, count: int = 2) -> None:
        """Wait until the page has drawn `count` more frames."""
        self.evaluate(f"new Promise(done => {{ let n = {count}; const next = () => --n > 0 ? "
                      "requestAnimationFrame(next) : done(true); requestAnimationFrame(next); })",
                      await_promise=True)

    def screenshot(self) -> bytes:
        return base64.b64decode(self.send("Page.captureScreenshot", format="png")["data"])

    def close(self) -> None:
        if self.process.poll() is None:
            try:
                self._session = None
                self.send("Browser.close", timeout=5)
            except (OSError, RuntimeError, TimeoutError):
                pass
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        for fd in (self._commands, self._replies):
            with contextlib.suppress(OSError):
                os.close(fd)
        shutil.rmtree(self._profile, ignore_errors=True)


def save(png: bytes, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(png)
    return path
