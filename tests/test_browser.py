"""A replay plays in a real browser: headless Chromium, no network, two screenshots.

Chromium is driven through the Chrome DevTools protocol over ``--remote-debugging-pipe``
(file descriptors 3 and 4, NUL-separated JSON), so the test opens no port and needs no
Python package beyond the standard library, numpy and Pillow. Hostname resolution is
disabled (``--host-resolver-rules``) and every request the page makes is recorded: the
replay must load only from ``file:``/``data:``/``blob:`` URLs.

Needs ``/usr/bin/chromium`` (``.ci/install-browser.sh``; or set ``URVM_CHROMIUM``); skipped
otherwise. Deselect with ``-m "not browser"``.
"""

from __future__ import annotations

import base64
import io
import json
import os
import queue
import shutil
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np
import pytest

pytestmark = pytest.mark.browser

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # any --import-mode
from test_replay import make_test_system, synthetic_result  # noqa: E402


def _chromium() -> str | None:
    for c in (os.environ.get("URVM_CHROMIUM"), "/usr/bin/chromium", shutil.which("chromium")):
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    return None


CHROMIUM = _chromium()


class CdpError(RuntimeError):
    pass


class Chromium:
    """Headless Chromium driven over the DevTools pipe (fd 3: commands in, fd 4: out)."""

    def __init__(self, exe, *, width=800, height=600, timeout=60.0, allow_localhost=False):
        self.timeout = timeout
        self.size = (width, height)
        self.profile = tempfile.mkdtemp(prefix="urvm-chromium-")
        cmd_r, self._cmd_w = os.pipe()
        self._out_r, out_w = os.pipe()
        args = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--disable-extensions",
                "--disable-default-apps", "--mute-audio", "--hide-scrollbars",
                "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
                "--host-resolver-rules=MAP * ~NOTFOUND"
                + (", EXCLUDE 127.0.0.1" if allow_localhost else ""),
                f"--window-size={width},{height}", f"--user-data-dir={self.profile}",
                "--remote-debugging-pipe", "about:blank"]

        def child_fds():  # the pipe ends Chromium expects at fds 3 and 4
            os.dup2(cmd_r, 3)
            os.dup2(out_w, 4)

        self.proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL, close_fds=False,
                                     preexec_fn=child_fds)
        os.close(cmd_r)
        os.close(out_w)
        self._id = 0
        self._replies: dict = {}
        self.events: queue.Queue = queue.Queue()
        self._lock = threading.Condition()
        threading.Thread(target=self._read, daemon=True, name="cdp-reader").start()
        self.session = None

    def _read(self):
        buf = b""
        while True:
            try:
                chunk = os.read(self._out_r, 1 << 16)
            except OSError:
                chunk = b""
            if not chunk:
                with self._lock:
                    self._replies[None] = "closed"
                    self._lock.notify_all()
                return
            buf += chunk
            while b"\0" in buf:
                raw, buf = buf.split(b"\0", 1)
                msg = json.loads(raw)
                if "id" in msg:
                    with self._lock:
                        self._replies[msg["id"]] = msg
                        self._lock.notify_all()
                else:
                    self.events.put(msg)

    def send(self, method, params=None, *, session=True, timeout=None):
        self._id += 1
        mid = self._id
        msg = {"id": mid, "method": method, "params": params or {}}
        if session and self.session:
            msg["sessionId"] = self.session
        os.write(self._cmd_w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + (timeout or self.timeout)
        with self._lock:
            while mid not in self._replies:
                if None in self._replies:
                    raise CdpError(f"Chromium closed the pipe during {method}")
                left = deadline - time.monotonic()
                if left <= 0:
                    raise CdpError(f"no reply to {method} within {timeout or self.timeout} s")
                self._lock.wait(left)
            reply = self._replies.pop(mid)
        if "error" in reply:
            raise CdpError(f"{method}: {reply['error']}")
        return reply.get("result", {})

    def open_page(self, url):
        target = self.send("Target.createTarget", {"url": "about:blank"}, session=False)
        self.session = self.send("Target.attachToTarget",
                                 {"targetId": target["targetId"], "flatten": True},
                                 session=False)["sessionId"]
        for domain in ("Page", "Runtime", "Network", "Log"):
            self.send(f"{domain}.enable")
        self.send("Emulation.setDeviceMetricsOverride",
                  {"width": self.size[0], "height": self.size[1], "deviceScaleFactor": 1,
                   "mobile": False})
        self.send("Page.navigate", {"url": url})

    def evaluate(self, expression, *, await_promise=False):
        r = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                           "awaitPromise": await_promise})
        if "exceptionDetails" in r:
            raise CdpError(f"{expression!r}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def wait_for(self, expression, timeout=30.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                if self.evaluate(expression):
                    return
            except CdpError:
                pass
            time.sleep(0.1)
        raise CdpError(f"{expression!r} not true within {timeout} s")

    def screenshot(self) -> np.ndarray:
        from PIL import Image

        png = base64.b64decode(self.send("Page.captureScreenshot", {"format": "png"})["data"])
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)

    def drain_events(self) -> list:
        out = []
        while True:
            try:
                out.append(self.events.get_nowait())
            except queue.Empty:
                return out

    def close(self):
        try:
            if self.proc.poll() is None:
                self.send("Browser.close", session=False, timeout=5.0)
        except Exception:  # noqa: BLE001 - fall through to terminate
            pass
        try:
            self.proc.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5.0)
        for fd in (self._cmd_w, self._out_r):
            try:
                os.close(fd)
            except OSError:
                pass
        shutil.rmtree(self.profile, ignore_errors=True)


def _need_chromium():
    if CHROMIUM is None:
        pytest.skip("headless Chromium not found (/usr/bin/chromium; see .ci/install-browser.sh)")


@pytest.fixture
def chromium():
    _need_chromium()
    browser = Chromium(CHROMIUM)
    yield browser
    browser.close()


def _edge_fraction(img: np.ndarray) -> float:
    """Fraction of pixels on a sharp edge (the background gradient has none)."""
    g = img.mean(axis=2)
    gx = np.abs(np.diff(g, axis=1))[:-1, :]
    gy = np.abs(np.diff(g, axis=0))[:, :-1]
    return float(np.mean(np.maximum(gx, gy) > 24.0))


def test_replay_renders_and_animates_in_chromium(chromium, tmp_path):
    from urvm.viz import record_replay

    system = make_test_system()
    result = synthetic_result(system, duration=10.0)
    info = record_replay(system, result, tmp_path / "replay.html", fps=30)
    url = info.path.resolve().as_uri()

    chromium.open_page(url + "#t=1.0")
    chromium.wait_for("window.urvmReplay !== undefined && window.urvmReplay.ready === true")
    assert chromium.evaluate("!!window.viewer.renderer.getContext()"), "no WebGL context"
    # Hide the HTML overlays (legend with its clock, meshcat's controls): compare the 3D view.
    chromium.evaluate("document.getElementById('urvm-legend').style.display = 'none';"
                      "window.viewer.gui.domElement.style.display = 'none'; true")

    shots = {}
    for t in (1.0, 8.0):
        shown = chromium.evaluate(
            f"window.urvmReplay.seek({t}); new Promise(function (done) {{"
            "  requestAnimationFrame(function () { requestAnimationFrame(function () {"
            "    done(window.urvmReplay.time()); }); }); })", await_promise=True)
        assert shown == pytest.approx(t, abs=1e-3)
        shots[t] = chromium.screenshot()

    a, b = shots[1.0], shots[8.0]
    assert a.shape == (600, 800, 3)
    for img in (a, b):
        assert img.std() > 10.0, "blank canvas"
        assert _edge_fraction(img) > 0.005, "no geometry drawn"
    changed = np.mean(np.abs(a - b).max(axis=2) > 20.0)
    assert changed > 0.005, f"the two animation times look the same ({changed:.4%} changed)"

    events = chromium.drain_events()
    exceptions = [e["params"] for e in events if e.get("method") == "Runtime.exceptionThrown"]
    assert exceptions == []
    urls = [e["params"]["request"]["url"] for e in events
            if e.get("method") == "Network.requestWillBeSent"]
    remote = [u for u in urls if not u.startswith(("file:", "data:", "blob:", "about:"))]
    assert remote == [], f"the replay fetched {remote}"


def test_live_view_in_chromium(tmp_path):
    """A browser that connects to a running LiveViewer gets the scene and its updates."""
    from urvm.viz import LiveViewer

    _need_chromium()
    system = make_test_system()
    result = synthetic_result(system, duration=10.0)
    try:
        viewer = LiveViewer(system, start_timeout=20.0, quiet=True)
    except RuntimeError as e:
        pytest.skip(str(e))
    browser = Chromium(CHROMIUM, allow_localhost=True)
    try:
        viewer.show(result.q[0], thrust=result.thrust[0])
        browser.open_page(viewer.url)
        # The server replays its scene tree to a browser that connects late.
        browser.wait_for("window.viewer !== undefined && window.viewer.num_messages_received > 40")
        browser.evaluate("window.viewer.gui.domElement.style.display = 'none'; true")
        frame = ("new Promise(function (done) { requestAnimationFrame(function () {"
                 " requestAnimationFrame(function () { done(true); }); }); })")
        browser.evaluate(frame, await_promise=True)
        a = browser.screenshot()
        n0 = browser.evaluate("window.viewer.num_messages_received")
        viewer.show(result.q[800], thrust=result.thrust[800])
        browser.wait_for(f"window.viewer.num_messages_received > {n0}")
        time.sleep(0.3)  # let the remaining messages of this state arrive
        browser.evaluate(frame, await_promise=True)
        b = browser.screenshot()
    finally:
        browser.close()
        viewer.close()
    for img in (a, b):
        assert img.std() > 10.0 and _edge_fraction(img) > 0.005
    assert np.mean(np.abs(a - b).max(axis=2) > 20.0) > 0.005
    urls = [e["params"]["request"]["url"] for e in browser.drain_events()
            if e.get("method") == "Network.requestWillBeSent"]
    assert all(u.startswith(("http://127.0.0.1:", "data:", "about:")) for u in urls), urls


def test_a_ghost_is_drawn_translucent_in_chromium(chromium, tmp_path):
    """The ghost's clones exist in the three.js scene with their own translucent material, and
    the vehicle's own bodies keep theirs (the material was copied, not shared)."""
    from urvm.viz import record_replay
    from urvm.viz.meshcat_scene import UvmsScene

    system = make_test_system()
    result = synthetic_result(system, duration=4.0)
    ghost_q = result.q.copy()
    ghost_q[:, 0] += 1.0
    info = record_replay(system, result, tmp_path / "ghost.html", fps=10, ghost=(result.t, ghost_q))
    chromium.open_page(info.path.resolve().as_uri() + "#t=1.0")
    chromium.wait_for("window.urvmReplay !== undefined && window.urvmReplay.ready === true")
    body = UvmsScene(system).bodies[0].path
    ghost = body.replace("/meshcat/urvm/bodies/", "/meshcat/urvm/ghost/")

    def material(path):
        parts = json.dumps([p for p in (path + "/scaled/shape").split("/") if p] + ["<object>"])
        return chromium.evaluate(
            f"(function () {{ var o = window.viewer.scene_tree.find({parts}).object, m = null;"
            " o.traverse(function (x) { if (x.material && !m) { m = x.material; } });"
            " return [m.transparent, m.opacity, m.color.getHex()]; })()")

    assert material(ghost) == [True, pytest.approx(0.35), 0x30C0FF]
    own = material(body)
    assert own[2] != 0x30C0FF
    exceptions = [e["params"] for e in chromium.drain_events() if e.get("method") == "Runtime.exceptionThrown"]
    assert exceptions == []
