"""The picture of the front panel in docs/figures/: ``python docs/screenshot_panel.py``.

Opens ``analogsim panel patchboards/damped_oscillator.board`` in a real window
(matplotlib's TkAgg) on a virtual display (Xvfb), waits until the window is
drawn, and takes a screenshot of the window with ImageMagick's ``import``.
Needs Debian's ``xvfb`` and ``imagemagick`` (``apt-get install xvfb imagemagick``)
and Python's tkinter.  Extra arguments go to ``analogsim panel`` (``--knob P2=1``).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "figures" / "panel-damped-oscillator.png"
DISPLAY = ":87"


def _wait_for_window(env, seconds: float = 30.0) -> str:
    """The id of the panel's window, once the display has it (xwininfo lists it)."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        tree = subprocess.run(["xwininfo", "-root", "-tree"], env=env, capture_output=True, text=True).stdout
        for line in tree.splitlines():
            if '"analogsim panel' in line:
                time.sleep(2.0)  # (the first full draw of the figure)
                return line.split()[0]
        time.sleep(0.3)
    raise SystemExit("the panel's window did not appear on the virtual display")


def main(argv: list[str]) -> int:
    for tool in ("Xvfb", "import", "xwininfo"):
        if shutil.which(tool) is None:
            raise SystemExit(f"{tool} not found: apt-get install xvfb imagemagick x11-utils")
    out = Path(argv[0]) if argv and not argv[0].startswith("-") else OUT
    extra = argv[1:] if argv and not argv[0].startswith("-") else argv
    env = {**os.environ, "DISPLAY": DISPLAY, "MPLBACKEND": "TkAgg", "PYTHONPATH": str(ROOT)}
    xvfb = subprocess.Popen(["Xvfb", DISPLAY, "-screen", "0", "1320x740x24", "-nolisten", "tcp"])
    panel = None
    try:
        time.sleep(1.0)
        panel = subprocess.Popen([sys.executable, "-m", "analogsim", "panel", "patchboards/damped_oscillator.board", *extra],
                                 cwd=ROOT, env=env)
        window = _wait_for_window(env)
        subprocess.run(["import", "-window", window, str(out)], env=env, check=True)
        print(f"wrote {out}")
    finally:
        for proc in (panel, xvfb):
            if proc is not None:
                proc.terminate()
                proc.wait(timeout=10)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
