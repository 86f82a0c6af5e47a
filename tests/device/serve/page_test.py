#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The rig's page driven in headless Chromium over the DevTools protocol (a pipe, no extra
packages), on the virtual rig: log in, see the preview, start a 6-view scan with the keyboard,
watch it reach 100 %, download the session and compare it byte for byte with the same scan
from the command line; readable at 1280x800 and at a phone's width. Screenshots go to
$SHERD_SCREENSHOTS when it is set.

usage: page_test.py SHERD_SCAN_EXE"""
import base64, json, os, re, shutil, subprocess, sys, tarfile, tempfile, time

SKIP = 77


def fail(message):
    print("FAIL: " + message, file=sys.stderr)
    sys.exit(1)


class DevTools:
    """Chromium's DevTools protocol over --remote-debugging-pipe: JSON messages ended by NUL
    on the child's fds 3 (in) and 4 (out)."""

    def __init__(self, chromium, profile):
        to_child_r, self.to_child = os.pipe()
        self.from_child, from_child_w = os.pipe()

        # Python makes its own descriptors non-inheritable, so only these two reach Chromium.
        def fds():
            a, b = os.dup(to_child_r), os.dup(from_child_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.proc = subprocess.Popen(
            [chromium, "--headless=new", "--no-sandbox", "--disable-gpu", "--use-gl=swiftshader",
             "--enable-unsafe-swiftshader", "--remote-debugging-pipe", "--no-first-run", "--no-default-browser-check",
             "--window-size=1280,800", "--user-data-dir=" + profile, "about:blank"],
            preexec_fn=fds, close_fds=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_child_r)
        os.close(from_child_w)
        self.buffer, self.next_id, self.session = b"", 0, None

    def send(self, method, params=None, session=True, timeout=60):
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params or {}}
        if session and self.session:
            message["sessionId"] = self.session
        os.write(self.to_child, json.dumps(message).encode() + b"\0")
        deadline = time.time() + timeout
        while time.time() < deadline:
            while b"\0" in self.buffer:
                raw, self.buffer = self.buffer.split(b"\0", 1)
                reply = json.loads(raw)
                if reply.get("id") == self.next_id:
                    if "error" in reply:
                        fail(f"{method}: {reply['error']}")
                    return reply.get("result", {})
            chunk = os.read(self.from_child, 1 << 20)
            if not chunk:
                fail("Chromium closed the DevTools pipe")
            self.buffer += chunk
        fail(f"{method}: no answer in {timeout} s")

    def js(self, expression):
        r = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True, "awaitPromise": True})
        if "exceptionDetails" in r:
            fail(f"{expression}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def wait(self, expression, timeout, what):
        deadline = time.time() + timeout
        while time.time() < deadline:
            if self.js(expression):
                return
            time.sleep(0.25)
        fail(f"{what} within {timeout} s (page says: {self.js('document.body.innerText.slice(0, 600)')!r})")

    def key(self, key, code, text=None, key_code=0):
        for kind in ("keyDown", "keyUp"):
            params = {"type": kind, "key": key, "code": code, "windowsVirtualKeyCode": key_code}
            if text and kind == "keyDown":
                params["text"] = text
            self.send("Input.dispatchKeyEvent", params)

    def type(self, text):
        self.send("Input.insertText", {"text": text})

    def screenshot(self, path):
        data = self.send("Page.captureScreenshot", {"format": "png"})["data"]
        with open(path, "wb") as f:
            f.write(base64.b64decode(data))

    def close(self):
        try:
            self.send("Browser.close", session=False, timeout=10)
        except SystemExit:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def start_server(exe, sessions):
    proc = subprocess.Popen([exe, "serve", "--rig", "sim", "--sessions", sessions, "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    token = proc.stdout.readline().strip().rsplit(" ", 1)[-1]
    line = proc.stderr.readline()
    match = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
    if not match or len(token) != 64:
        proc.kill()
        fail(f"sherd-scan serve did not start: {token!r} {line!r}")
    return proc, token, int(match.group(1))


def compare(cli, downloaded):
    compared = 0
    for root, _, files in os.walk(cli):
        for name in files:
            rel = os.path.relpath(os.path.join(root, name), cli)
            if rel == "progress.jsonl":  # wall-clock times: not part of the session proper
                continue
            other = os.path.join(downloaded, rel)
            if not os.path.exists(other):
                fail(f"the download lacks {rel}")
            with open(os.path.join(root, name), "rb") as a, open(other, "rb") as b:
                if a.read() != b.read():
                    fail(f"{rel} differs from the command line's")
            compared += 1
    if compared < 8:
        fail(f"only {compared} files compared")
    return compared


def main():
    exe = sys.argv[1]
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        print("chromium not found: the page was not driven (scripts/install-deps.sh installs it)")
        sys.exit(1 if os.environ.get("CI") == "true" else SKIP)
    work = tempfile.mkdtemp(prefix="sherd_page_test_")
    shots = os.environ.get("SHERD_SCREENSHOTS") or os.path.join(work, "screenshots")
    os.makedirs(shots, exist_ok=True)
    server, token, port = start_server(exe, os.path.join(work, "sessions"))
    browser = DevTools(chromium, os.path.join(work, "profile"))
    try:
        target = browser.send("Target.createTarget", {"url": "about:blank"}, session=False)["targetId"]
        browser.session = browser.send("Target.attachToTarget", {"targetId": target, "flatten": True},
                                       session=False)["sessionId"]
        downloads = os.path.join(work, "downloads")
        browser.send("Browser.setDownloadBehavior", {"behavior": "allow", "downloadPath": downloads}, session=False)
        browser.send("Page.enable")
        browser.send("Emulation.setDeviceMetricsOverride",
                     {"width": 1280, "height": 800, "deviceScaleFactor": 1, "mobile": False})
        browser.send("Page.navigate", {"url": f"http://127.0.0.1:{port}/"})
        browser.wait("document.readyState === 'complete' && !!document.getElementById('token')", 30, "the page loads")
        # Log in with the keyboard: the token field has the focus.
        browser.wait("document.activeElement && document.activeElement.id === 'token'", 10, "the token field has focus")
        browser.type("not the token")
        browser.key("Enter", "Enter", "\r", 13)
        browser.wait("document.getElementById('login-error').textContent.length > 0", 10, "a wrong token is refused")
        browser.js("document.getElementById('token').select()")
        browser.type(token)
        browser.key("Enter", "Enter", "\r", 13)
        browser.wait("!document.getElementById('app').hidden", 20, "the app shows after the login")
        browser.wait("document.getElementById('frame').naturalWidth > 0", 60, "the camera's preview shows")
        browser.wait("document.getElementById('sharpness').textContent !== '–'", 20, "the aids show")
        browser.screenshot(os.path.join(shots, "1-preview-1280x800.png"))
        # A 6-view scan, typed: name, Tab, views, Enter submits the form.
        browser.js("document.getElementById('scan-name').focus()")
        browser.type("webscan")
        browser.key("Tab", "Tab", None, 9)
        browser.wait("document.activeElement.id === 'scan-views'", 5, "Tab moves to the views")
        browser.js("document.getElementById('scan-views').select()")
        browser.type("6")
        browser.key("Enter", "Enter", "\r", 13)
        browser.wait("document.getElementById('progress').value === 100 && "
                     "document.getElementById('scan-state').textContent.includes('complete')", 240,
                     "the scan reaches 100 %")
        browser.wait("[...document.querySelectorAll('#session-rows td')].some(td => td.textContent === 'webscan')",
                     20, "the session is listed")
        time.sleep(1.5)  # the last views' clouds drawn
        browser.screenshot(os.path.join(shots, "2-scan-done-1280x800.png"))
        # Download with the keyboard: focus the row's button, Enter.
        browser.js("document.querySelector('[aria-label=\"Download session webscan\"]').focus()")
        browser.key("Enter", "Enter", "\r", 13)
        tar_path = os.path.join(downloads, "webscan.tar")
        for _ in range(240):
            if os.path.exists(tar_path) and not any(f.endswith(".crdownload") for f in os.listdir(downloads)):
                break
            time.sleep(0.25)
        else:
            fail("the session was not downloaded")
        # Readable at a phone's width: nothing wider than the screen.
        browser.send("Emulation.setDeviceMetricsOverride",
                     {"width": 390, "height": 844, "deviceScaleFactor": 2, "mobile": True})
        time.sleep(0.5)
        width = browser.js("document.documentElement.scrollWidth")
        if width > 392:
            fail(f"at 390 px the page is {width} px wide")
        browser.screenshot(os.path.join(shots, "3-phone-390.png"))
    finally:
        browser.close()
        server.terminate()
        server.wait(timeout=60)
    unpacked = os.path.join(work, "unpacked")
    with tarfile.open(tar_path) as t:
        t.extractall(unpacked)
    cli = os.path.join(work, "cli")
    r = subprocess.run([exe, "scan", "--quiet", "--rig", "sim", "--views", "6", "--out", cli], capture_output=True, text=True)
    if r.returncode != 0:
        fail("the command line's scan: " + r.stderr)
    n = compare(cli, os.path.join(unpacked, "webscan"))
    print(f"the page's scan, downloaded: {n} files byte for byte the command line's; screenshots in {shots}")
    if not os.environ.get("SHERD_SCREENSHOTS"):
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
