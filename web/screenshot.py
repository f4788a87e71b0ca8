#!/usr/bin/env python3
"""Screenshots of the page as a person uses it, in headless Chromium (SwiftShader).

    python3 web/screenshot.py OUT.png [--url URL] [--js 'script run once the page draws'] [--frames N]

It starts Chromium with the same flags as tests/browser.rs and drives it over the
DevTools protocol (a WebSocket, written out here so that nothing needs installing):
waits until the page has drawn N frames, runs the optional script (e.g. set a control
and fire its change event), waits N more frames and captures the whole window.
The README's picture is made with it (the command is under it in docs/browser.md).
"""

import argparse
import base64
import json
import os
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request

FLAGS = [
    "--headless=new", "--no-sandbox", "--enable-unsafe-webgpu", "--use-webgpu-adapter=swiftshader",
    "--enable-features=Vulkan", "--use-vulkan=swiftshader", "--use-angle=vulkan", "--enable-unsafe-swiftshader",
    "--no-first-run", "--disable-gpu-watchdog",
]


class DevTools:
    """The smallest WebSocket client CDP needs: text frames, masked, one at a time."""

    def __init__(self, ws_url):
        host, rest = ws_url[len("ws://"):].split("/", 1)
        name, port = host.split(":")
        self.sock = socket.create_connection((name, int(port)))
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET /{rest} HTTP/1.1\r\nHost: {host}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                           f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            head += self.sock.recv(1)
        if b" 101 " not in head.split(b"\r\n")[0]:
            raise RuntimeError(f"DevTools refused the WebSocket: {head!r}")
        self.next_id = 0

    def _recv_exact(self, n):
        data = b""
        while len(data) < n:
            chunk = self.sock.recv(n - len(data))
            if not chunk:
                raise RuntimeError("DevTools closed the connection")
            data += chunk
        return data

    def _recv(self):
        message = b""
        while True:
            b0, b1 = self._recv_exact(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._recv_exact(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._recv_exact(8))[0]
            message += self._recv_exact(n)
            if b0 & 0x80:
                return json.loads(message)

    def call(self, method, **params):
        self.next_id += 1
        payload = json.dumps({"id": self.next_id, "method": method, "params": params}).encode()
        mask = os.urandom(4)
        n = len(payload)
        head = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else
                                bytes([0x80 | 126]) + struct.pack(">H", n) if n < 65536 else
                                bytes([0x80 | 127]) + struct.pack(">Q", n))
        self.sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))
        while True:
            reply = self._recv()
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def evaluate(self, expression):
        r = self.call("Runtime.evaluate", expression=expression, awaitPromise=True, returnByValue=True)
        return r["result"].get("value")


def frames_drawn(tools):
    text = tools.evaluate("document.getElementById('stats').textContent")
    for part in (text or "").split("\n"):
        if part.startswith(tuple("0123456789")) and ", frame " in part:
            return int(part.rsplit(", frame ", 1)[1])
    return 0


def wait_frames(tools, n, timeout):
    start, first = time.time(), frames_drawn(tools)
    while frames_drawn(tools) < first + n:
        message = tools.evaluate("document.getElementById('message').textContent") or ""
        if message.startswith("error"):
            raise RuntimeError(f"the page failed: {message}")
        if time.time() - start > timeout:
            raise RuntimeError(f"the page drew fewer than {n} frames in {timeout} s")
        time.sleep(0.5)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("out")
    p.add_argument("--url", default="http://127.0.0.1:8000/index.html")
    p.add_argument("--js", help="run once the page has drawn --frames frames")
    p.add_argument("--frames", type=int, default=5)
    p.add_argument("--size", default="1280,720")
    p.add_argument("--timeout", type=float, default=300)
    p.add_argument("--chromium", default=os.environ.get("TILELIGHT_CHROMIUM", "chromium"))
    a = p.parse_args()
    port = 9300 + os.getpid() % 500
    profile = tempfile.mkdtemp(prefix="tilelight-chromium-")
    browser = subprocess.Popen([a.chromium, *FLAGS, f"--remote-debugging-port={port}", f"--user-data-dir={profile}",
                                f"--window-size={a.size}", a.url],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(100):
            try:
                pages = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json"))
                page = next(t for t in pages if t["type"] == "page")
                break
            except (OSError, StopIteration):
                time.sleep(0.2)
        else:
            sys.exit("Chromium's DevTools did not answer")
        tools = DevTools(page["webSocketDebuggerUrl"])
        wait_frames(tools, a.frames, a.timeout)
        if a.js:
            tools.evaluate(a.js)
            wait_frames(tools, a.frames, a.timeout)
        shot = tools.call("Page.captureScreenshot", format="png")
        with open(a.out, "wb") as f:
            f.write(base64.b64decode(shot["data"]))
        stats = tools.evaluate("document.getElementById('stats').textContent")
        print(f"wrote {a.out}: {stats!r}")
    finally:
        browser.kill()


if __name__ == "__main__":
    main()
