#!/usr/bin/env python3
"""The live view in a real browser: Debian's chromium, headless, driven over the DevTools
protocol on a pipe (--remote-debugging-pipe; no extra packages). Two scenarios:

  browser_check.py demo   URTELEOP OUTDIR   `urteleop demo --view 0 --duration 10` over a table
  browser_check.py replay URTELEOP OUTDIR   a short demo logged to CSV, then `urteleop view --replay`

Checks, from the page's own counters (window.urteleopView) and the server's record of the frames
it sent (GET /frame?seq=N): frames arrive at >= 30 per second, WebGL renders, the joint angles the
page shows equal those in the frame the robot state made, the arm drawn from the DH table puts the
TCP where the robot says it is, and no JavaScript error occurred; in the demo, that the simulator's
table is drawn and the contact wrench arrow shows while the tool touches it. Saves a screenshot in
OUTDIR.
Exit 77 (ctest: skipped) when chromium is not installed.
"""

import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.request

SKIP = 77


def fail(message):
    print("FAIL: " + message, flush=True)
    sys.exit(1)


class Chromium:
    """Headless chromium with the DevTools protocol on fds 3 (commands in) and 4 (events out)."""

    def __init__(self, exe, profile):
        to_child_r, self.to_child = os.pipe()
        self.from_child, from_child_w = os.pipe()

        def fds():
            os.dup2(to_child_r, 3)
            os.dup2(from_child_w, 4)

        args = [exe, "--headless", "--no-sandbox", "--remote-debugging-pipe", "--disable-gpu-sandbox",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--disable-quic", "--no-first-run", "--disable-dev-shm-usage", "--window-size=1000,640",
                "--user-data-dir=" + profile, "about:blank"]
        self.proc = subprocess.Popen(args, preexec_fn=fds, pass_fds=(3, 4, to_child_r, from_child_w),
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_child_r)
        os.close(from_child_w)
        self.next_id = 0
        self.buffer = b""
        self.events = []
        self.session = None

    def _read_message(self, deadline):
        while b"\0" not in self.buffer:
            if time.monotonic() > deadline:
                fail("chromium did not answer in time")
            import select
            ready, _, _ = select.select([self.from_child], [], [], 0.5)
            if ready:
                chunk = os.read(self.from_child, 1 << 20)
                if not chunk:
                    fail("chromium closed its DevTools pipe (did it crash?)")
                self.buffer += chunk
        message, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(message)

    def call(self, method, params=None, session=True, timeout=30):
        self.next_id += 1
        m = {"id": self.next_id, "method": method, "params": params or {}}
        if session and self.session:
            m["sessionId"] = self.session
        os.write(self.to_child, json.dumps(m).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            r = self._read_message(deadline)
            if r.get("id") == self.next_id:
                if "error" in r:
                    fail(f"DevTools {method}: {r['error']}")
                return r.get("result", {})
            self.events.append(r)

    def attach(self):
        """A blank page, ready: done before the command under test starts, since a browser
        start on a loaded machine can take seconds of the command's run."""
        target = self.call("Target.createTarget", {"url": "about:blank"}, session=False, timeout=60)["targetId"]
        self.session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True},
                                 session=False)["sessionId"]
        self.call("Runtime.enable")
        self.call("Page.enable")
        self.call("Network.enable")
        self.call("Log.enable")
        self.evaluate("1")

    def open(self, url):
        self.call("Page.navigate", {"url": url})

    def evaluate(self, expression):
        r = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True, "awaitPromise": True})
        if "exceptionDetails" in r:
            fail("evaluating " + expression + ": " + json.dumps(r["exceptionDetails"])[:400])
        return r["result"].get("value")

    def screenshot(self, path):
        import base64
        data = self.call("Page.captureScreenshot", {"format": "png"})["data"]
        with open(path, "wb") as f:
            f.write(base64.b64decode(data))

    def exceptions(self):
        # Events read so far (Runtime.exceptionThrown) plus anything still in the pipe.
        return [e for e in self.events if e.get("method") == "Runtime.exceptionThrown"]

    def close(self):
        try:
            self.call("Browser.close", session=False, timeout=5)
        except SystemExit:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def start_view(command):
    """Starts an urteleop command with a view; returns the process and the URL it printed."""
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    import threading
    deadline = time.monotonic() + 20
    lines = []
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        m = re.search(r"view at (http://\S+)", line)
        if m:
            # The rest of stderr is passed on (and never fills the pipe).
            threading.Thread(target=lambda: [sys.stderr.write("  | " + l) for l in proc.stderr], daemon=True).start()
            return proc, m.group(1)
    proc.kill()
    fail("no view URL on stderr of " + " ".join(command) + ":\n" + "".join(lines))


def http_json(url):
    with urllib.request.urlopen(url, timeout=5) as r:
        return json.loads(r.read().decode())


def wait_for(chrome, expression, what, timeout=20):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        v = chrome.evaluate(expression)
        if v:
            return v
        time.sleep(0.2)
    logs = [e["params"]["entry"]["text"] for e in chrome.events if e.get("method") == "Log.entryAdded"]
    fail("timed out waiting for " + what + "; page counters: " + json.dumps(chrome.evaluate(
        "JSON.stringify(window.urteleopView || null)"))[:600] + "; browser log: " + " | ".join(logs)[:1500])


def check_shown_frame(chrome, base):
    """The joint angles shown equal those of the frame the page says it shows, as the server sent it."""
    stats = chrome.evaluate("JSON.stringify(window.urteleopView)")
    stats = json.loads(stats)
    shown = stats["shown"]
    if not shown:
        fail("the page drew no frame")
    sent = http_json(f"{base}frame?seq={shown['seq']}")
    for i in range(6):
        want = sent["q"][i] * 180 / math.pi
        if abs(float(shown["q_deg_shown"][i]) - want) > 0.006:
            fail(f"joint {i + 1}: page shows {shown['q_deg_shown'][i]} deg, the frame had {want:.4f}")
    drawn = shown["fk_tcp_m"]
    reported = sent["tcp"][:3]
    gap = math.dist(drawn, reported)
    if gap > 1e-3:
        fail(f"the arm drawn from the DH table ends {gap * 1e3:.2f} mm from the robot's TCP")
    return stats, sent


def warm_up(urteleop, chrome):
    """Loads the page once from a view that watches nothing (no robot answers on port 9), so
    that the browser has parsed three.js and compiled its shaders before the 10 s demo starts:
    on a loaded machine the first load alone can take most of that time."""
    proc, url = start_view([urteleop, "view", "--robot", "127.0.0.1", "--port", "9", "--duration", "90",
                            "--view-port", "0"])
    try:
        started = time.monotonic()
        chrome.open(url)
        wait_for(chrome, "window.urteleopView && window.urteleopView.renders > 2 && window.urteleopView.hello",
                 "the warm-up page", timeout=80)
        print(f"warm-up: the page rendered {time.monotonic() - started:.1f} s after opening it", flush=True)
    finally:
        proc.terminate()
        proc.wait(timeout=30)


# A table the demo's tool touches: the demo's TCP starts at z = 0.647 m and its scripted operator
# (seed 1) takes it between 0.637 and 0.652 m in 10 s without a table; with the tool's 1 cm
# sphere this surface is touched below 0.6455 m, for most of the run, up to about 40 N at 5000 N/m
# (far under the 150 N stop).
DEMO_TABLE_Z_M = 0.6355


def demo_config(outdir):
    sim = os.path.join(outdir, "view_demo_sim.yaml")
    with open(sim, "w") as f:
        f.write("contact:\n  planes:\n    - {normal: [0, 0, 1], offset: %g, stiffness: 5000}\n" % DEMO_TABLE_Z_M)
    session = os.path.join(outdir, "view_demo.yaml")
    with open(session, "w") as f:
        f.write("robot:\n  sim_contact: view_demo_sim.yaml\n")
    return session


def run_demo(urteleop, outdir, chrome):
    warm_up(urteleop, chrome)
    proc, url = start_view([urteleop, "demo", "--config", demo_config(outdir), "--view", "0", "--duration", "10",
                            "--json"])
    try:
        chrome.open(url + "?report=1")
        started = time.monotonic()
        wait_for(chrome, "window.urteleopView && window.urteleopView.frames > 10", "the first frames", timeout=8)
        print(f"demo: first frames {time.monotonic() - started:.1f} s after opening the page", flush=True)
        time.sleep(2.2)  # the page's rate window is the last two seconds
        stats, sent = check_shown_frame(chrome, url)
        fps = stats["fps"]
        print(f"demo: {stats['frames']} frames, {fps:.1f} frames/s over the page's last 2 s, "
              f"{stats['renders']} renders, WebGL: {stats['webgl']} ({stats['webglRenderer']})", flush=True)
        if fps < 30:
            fail(f"frames arrive at {fps:.1f}/s, under 30/s")
        drawn = chrome.evaluate("window.urteleopView.drawnFraction()")
        print(f"demo: {drawn * 100:.1f} % of the 3D canvas drawn (not background)", flush=True)
        if not stats["webgl"] or stats["renders"] < 2 or drawn < 0.01:
            fail(f"WebGL did not render (webgl={stats['webgl']}, renders={stats['renders']}, "
                 f"drawn {drawn * 100:.2f} % of the canvas)")
        print(f"demo: frame {stats['shown']['seq']}: q shown {stats['shown']['q_deg_shown']} deg = frame q; "
              f"DH-drawn TCP {[round(v, 4) for v in stats['shown']['fk_tcp_m']]} m", flush=True)
        report = http_json(url + "report")  # what the page POSTed itself (every 0.5 s)
        if report.get("frames", 0) < 10:
            fail("the page's own report to /report shows no frames: " + json.dumps(report)[:300])
        # The table: drawn from the hello, and the wrench arrow whenever the tool presses on it.
        wait_for(chrome, "window.urteleopView.wrenchFrames > 0", "a frame with the contact wrench drawn", timeout=6)
        stats = json.loads(chrome.evaluate("JSON.stringify(window.urteleopView)"))
        print(f"demo: {stats['contactsDrawn']} contact shape drawn; the wrench arrow in {stats['wrenchFrames']} "
              f"of {stats['framesApplied']} frames, up to {stats['maxWrenchN']:.1f} N", flush=True)
        if stats["contactsDrawn"] != 1:
            fail(f"the page drew {stats['contactsDrawn']} contact shapes, the simulator has 1")
        banner = chrome.evaluate("document.getElementById('banner-state').textContent")
        print(f"demo: banner '{banner}'", flush=True)
        chrome.evaluate("document.querySelector('[data-view=iso]').click(), true")
        time.sleep(0.5)
        # The picture with the tool on the table, when it gets there before the run ends.
        deadline = time.monotonic() + 3
        while time.monotonic() < deadline and not chrome.evaluate("window.urteleopView.wrenchNowN > 5"):
            time.sleep(0.05)
        chrome.screenshot(os.path.join(outdir, "view_demo.png"))
        errors = stats["errors"] + [json.dumps(e)[:300] for e in chrome.exceptions()]
        if errors:
            fail("JavaScript errors: " + "; ".join(errors))
    finally:
        proc.wait(timeout=30)
    summary = json.loads(proc.stdout.read())
    print(f"demo: run ended, {summary['cycles']} cycles, final state {summary['final_state']}", flush=True)


def run_replay(urteleop, outdir, chrome):
    log = os.path.join(outdir, "view_replay_log.csv")
    subprocess.run([urteleop, "demo", "--duration", "4", "--log", log, "--json"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=60)
    proc, url = start_view([urteleop, "view", "--replay", log, "--duration", "60", "--view-port", "0"])
    try:
        chrome.open(url + "?report=1")
        wait_for(chrome, "window.urteleopView && window.urteleopView.frames > 10", "replayed frames", timeout=50)
        hello = chrome.evaluate("JSON.stringify(window.urteleopView.hello)")
        if json.loads(hello)["mode"] != "replay":
            fail("the page was not told it replays: " + hello)
        slider_max = float(chrome.evaluate("document.getElementById('replay-slider').max"))
        if not 3.5 < slider_max <= 4.1:
            fail(f"the time slider ends at {slider_max} s, the log at about 4 s")
        # From the start, playing (the page took a while to load: the 4 s log may be over).
        chrome.evaluate("(() => { const s = document.getElementById('replay-slider'); s.value = '0';"
                        " s.dispatchEvent(new Event('input')); s.dispatchEvent(new Event('change')); return true; })()")
        wait_for(chrome, "window.urteleopView.shown && window.urteleopView.shown.t < 0.5", "the replay's start")
        if chrome.evaluate("document.getElementById('replay-play').textContent") == "play":
            chrome.evaluate("document.getElementById('replay-play').click(), true")
        time.sleep(2.2)  # the page's rate window
        stats = json.loads(chrome.evaluate("JSON.stringify(window.urteleopView)"))
        if stats["fps"] < 30:
            fail(f"replayed frames arrive at {stats['fps']:.1f}/s, under 30/s")
        # "pause display" freezes the drawing, not the stream; "resume display" draws again.
        chrome.evaluate("document.getElementById('pause').click(), true")
        before = json.loads(chrome.evaluate("JSON.stringify(window.urteleopView)"))
        time.sleep(0.6)
        paused = json.loads(chrome.evaluate("JSON.stringify(window.urteleopView)"))
        chrome.evaluate("document.getElementById('pause').click(), true")
        time.sleep(0.6)
        resumed = json.loads(chrome.evaluate("JSON.stringify(window.urteleopView)"))
        if paused["framesApplied"] != before["framesApplied"] or paused["frames"] <= before["frames"]:
            fail(f"pause display: drawn {before['framesApplied']} -> {paused['framesApplied']}, "
                 f"received {before['frames']} -> {paused['frames']}")
        if resumed["framesApplied"] <= paused["framesApplied"]:
            fail("resume display: no frame drawn after resuming")
        print(f"replay: display paused for 0.6 s: {paused['frames'] - before['frames']} frames received, none drawn; "
              f"resumed: drawing again", flush=True)
        # Pause, then seek with the slider as a person would: the page shows that moment.
        chrome.evaluate("document.getElementById('replay-play').click(), true")
        wait_for(chrome, "document.getElementById('replay-play').textContent === 'play'", "the pause")
        chrome.evaluate("(() => { const s = document.getElementById('replay-slider'); s.value = '1.0';"
                        " s.dispatchEvent(new Event('input')); s.dispatchEvent(new Event('change')); return true; })()")
        wait_for(chrome, "window.urteleopView.shown && Math.abs(window.urteleopView.shown.t - 1.0) < 0.02",
                 "the frame at the seek time")
        stats, sent = check_shown_frame(chrome, url)
        print(f"replay: {stats['frames']} frames, {stats['fps']:.1f}/s; paused and sought to "
              f"t = {stats['shown']['t']:.3f} s; q shown = frame q", flush=True)
        chrome.screenshot(os.path.join(outdir, "view_replay.png"))
        errors = stats["errors"] + [json.dumps(e)[:300] for e in chrome.exceptions()]
        if errors:
            fail("JavaScript errors: " + "; ".join(errors))
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in ("demo", "replay"):
        print(__doc__)
        return 2
    scenario, urteleop, outdir = sys.argv[1:]
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if not exe:
        print("SKIPPED: chromium is not installed (scripts/setup installs Debian's chromium)")
        return SKIP
    os.makedirs(outdir, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="urteleop_chromium_") as profile:
        chrome = Chromium(exe, profile)
        try:
            chrome.attach()
            (run_demo if scenario == "demo" else run_replay)(urteleop, outdir, chrome)
        finally:
            chrome.close()
    print(f"{scenario}: passed; screenshot in {outdir}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
