"""The live window: the body with a slider per Dof, overlays to switch, and a mouse camera.

Tk (which ships with Python) gives the window, its sliders and its toggles; every picture is
drawn by the same offscreen renderer as the PNGs and videos, so the window needs no OpenGL of
its own from the display (it works under Xvfb, over SSH with X forwarding, on any driver).
Left-drag orbits; middle-drag, shift + left-drag or the arrow keys pan (what lies at the
target's depth follows the mouse); the wheel zooms towards the point under the cursor; ``s``
or Ctrl+S saves a screenshot named after the posture (``knee-flexion-45.png``), never over
another file. ``focus``, ``hide`` and
``only`` frame the picture as for a PNG (rigbridge.preview.framing), at the first posture. Each slider sets a Dof's
parameter: 0 is the effective minimum, 1 the maximum, so while an influencer's slider drags,
the orange arc of the Dof it limits moves (overlay ``limits``). With a rig, every slider
change goes to the servos through the guard at the control rate, and the measured posture is
drawn as a blue ghost. The rig is driven by a PostureStream on a thread of its own, at the
rig's control rate: drawing a frame never delays a tick (and so never trips the servos' Bus
Watchdog), and a fault that stops the rig is shown in the window and on stderr.

Beside the sliders, the range chart of two Dofs (rigbridge.charts.live: the focused joint's
Modifier's, or ``chart``) with the posture as a dot, red when outside the limits; it is drawn
again, a moment after a Dof it does not show has moved (the envelope depends on them).
"""

from __future__ import annotations

import os
import re
import sys
import tkinter as tk
from collections.abc import Callable, Sequence
from pathlib import Path
from tkinter import ttk
from typing import TYPE_CHECKING, Any

import numpy as np

from rigbridge.charts.envelope import matplotlib_available
from rigbridge.charts.live import LiveChart, chart_pair
from rigbridge.model import Body, Posture
from rigbridge.preview.context import PreviewUnavailable
from rigbridge.preview.framing import Subject, shoot
from rigbridge.preview.output import save_png
from rigbridge.preview.scene import LIMITS_ONLY, OVERLAYS, Overlays, Scene

ORBIT_DEG_PER_PX = 0.4
ZOOM_STEP = 1.12
PAN_KEY_PX = 20  # how far an arrow key moves the body, in pixels
RIG_VIEW_MS = 40  # how often the measured ghost is redrawn (the rig itself ticks at its own rate)
CHART_REDRAW_MS = 300  # after a Dof the chart does not show moved, so a drag redraws it once, not on each step
CHART_WIDTH_PX = 420

if TYPE_CHECKING:
    from rigbridge.rig import Rig
    from rigbridge.rig.stream import Streaming



def _root_window() -> tk.Tk:
    """Tk's main window, or PreviewUnavailable when there is no display to open it on."""
    try:
        return tk.Tk()
    except tk.TclError as e:
        raise PreviewUnavailable(f"--window needs a display ({e}): run it on a desktop, over ssh -X, or "
                                 "under Xvfb (xvfb-run rigbridge preview ... --window); --png and --video need "
                                 "none") from None


class PreviewWindow:
    def __init__(self, body: Body, base_dir: str | Path | None = None, *, size: tuple[int, int] = (800, 600),
                 overlays: Overlays = LIMITS_ONLY, posture: Posture | None = None, rig: Rig | None = None,
                 view: str | None = None, root: tk.Tk | None = None, stream: Streaming | None = None,
                 focus: str | None = None, hide: Sequence[str] = (), only: Sequence[str] = (),
                 chart: tuple[str, str] | str | None = "auto"):
        from PIL import ImageTk  # noqa: F401  (fail early, before a window half opens)

        from rigbridge.preview.render import Renderer

        self.body = body
        self.scene = Scene(body, base_dir, subject=Subject(focus, tuple(hide), tuple(only)))
        self.size = size
        self.posture = posture.copy() if posture is not None else body.posture()
        # Framed at the first posture, as a PNG of it would be; the ground stays where it lies.
        shot = shoot(self.scene, self.posture.values, view=view, overlays=overlays, aspect=size[0] / size[1])
        self.scene.ground = shot.ground
        self.camera = shot.camera
        self.renderer = Renderer(self.scene, size)
        self.rig = rig
        self.stream: Streaming | None = stream  # a rig served elsewhere streams itself (rigbridge.net.stream)
        self.ghost: np.ndarray | None = None
        self.image: np.ndarray | None = None
        # Before the window opens: a chart of a Dof the body has not is an error, not half a window.
        self.chart = self._live_chart(chart_pair(body, focus) if chart == "auto" else chart)
        self._chart_redraw_pending = False
        self.root = root or _root_window()
        self.root.title(f"rigbridge preview: {body.name}")
        self._build(overlays)
        self.redraw()
        if rig is not None:
            from rigbridge.rig.stream import PostureStream

            self.stream = PostureStream(rig, self.posture).start()
        if self.stream is not None:
            self.root.after(RIG_VIEW_MS, self._show_rig)

    def _live_chart(self, pair: tuple[str, str] | str | None) -> LiveChart | None:
        if pair is None or isinstance(pair, str):
            return None
        if not matplotlib_available():
            print("rigbridge: the window's range chart needs matplotlib: pip install 'rigbridge[plot]'",
                  file=sys.stderr)
            return None
        return LiveChart(self.body, pair[0], pair[1], (CHART_WIDTH_PX, min(self.size[1], 4 * CHART_WIDTH_PX // 3)),
                         self.posture.values)

    # ---- widgets --------------------------------------------------------------------------

    def _build(self, overlays: Overlays) -> None:
        self.view = tk.Label(self.root, borderwidth=0)
        self.view.grid(row=0, column=0, sticky="nsew")
        panel = ttk.Frame(self.root, padding=8)
        panel.grid(row=0, column=1, sticky="ns")
        self.sliders: dict[str, tk.DoubleVar] = {}
        self.readouts: dict[str, ttk.Label] = {}
        row = 0
        for name in self.body.dof_names:
            if self.body.is_driven(name):
                continue
            ttk.Label(panel, text=name).grid(row=row, column=0, sticky="w")
            readout = ttk.Label(panel, width=10, anchor="e")
            readout.grid(row=row, column=1, sticky="e")
            param = tk.DoubleVar(value=self.posture.param(name))
            scale = ttk.Scale(panel, from_=0.0, to=1.0, variable=param, length=220, command=self._slider_moved(name))
            scale.grid(row=row + 1, column=0, columnspan=2, sticky="ew", pady=(0, 6))
            self.sliders[name], self.readouts[name] = param, readout
            row += 2
        self.toggles = {name: tk.BooleanVar(value=getattr(overlays, name)) for name in OVERLAYS}
        for name, shown in self.toggles.items():
            ttk.Checkbutton(panel, text=name, variable=shown, command=self.redraw).grid(row=row, column=0, sticky="w")
            row += 1
        if self.chart is not None:
            self.chart_view = tk.Label(self.root, borderwidth=0)
            self.chart_view.grid(row=0, column=2, sticky="n")
            self.chart_shown = tk.BooleanVar(value=True)
            ttk.Checkbutton(panel, text="range chart", variable=self.chart_shown,
                            command=self._toggle_chart).grid(row=row, column=0, sticky="w")
            row += 1
        self.status = ttk.Label(panel, text="drag: orbit  middle/shift-drag, arrows: pan\nwheel: zoom  s: screenshot")
        self.status.grid(row=row, column=0, columnspan=2, sticky="w", pady=(8, 0))
        self.view.bind("<ButtonPress-1>", self._press)
        self.view.bind("<B1-Motion>", self._drag)
        self.view.bind("<Shift-ButtonPress-1>", self._press)
        self.view.bind("<Shift-B1-Motion>", self._pan_drag)
        self.view.bind("<ButtonPress-2>", self._press)
        self.view.bind("<B2-Motion>", self._pan_drag)
        self.view.bind("<MouseWheel>", lambda e: self._wheel(e, e.delta > 0))
        self.view.bind("<Button-4>", lambda e: self._wheel(e, True))
        self.view.bind("<Button-5>", lambda e: self._wheel(e, False))
        for key, (dx, dy) in {"Left": (-1, 0), "Right": (1, 0), "Up": (0, -1), "Down": (0, 1)}.items():
            self.root.bind(f"<{key}>", self._pan_key(dx * PAN_KEY_PX, dy * PAN_KEY_PX))
        self.root.bind("s", lambda _e: self.save_screenshot())
        self.root.bind("<Control-s>", lambda _e: self.save_screenshot())
        self._last_xy = (0, 0)

    # ---- what the user does ---------------------------------------------------------------

    def set_param(self, name: str, param: float) -> None:
        """Move a slider (as a user drags it)."""
        self.sliders[name].set(param)
        self._slid(name)

    def _slider_moved(self, name: str) -> Callable[[str], None]:
        """The callback of a Dof's slider (Tk passes the new value as text)."""
        def moved(_value: str) -> None:
            self._slid(name)

        return moved

    def _slid(self, name: str) -> None:
        self.posture.set_param(name, float(np.clip(self.sliders[name].get(), 0.0, 1.0)))
        if self.stream is not None:
            self.stream.set(self.posture)
        self.redraw()

    def _press(self, event) -> None:
        self._last_xy = (event.x, event.y)

    def _drag(self, event) -> None:
        dx, dy = event.x - self._last_xy[0], event.y - self._last_xy[1]
        self._last_xy = (event.x, event.y)
        self.orbit(-dx * ORBIT_DEG_PER_PX, dy * ORBIT_DEG_PER_PX)

    def _pan_drag(self, event) -> None:
        dx, dy = event.x - self._last_xy[0], event.y - self._last_xy[1]
        self._last_xy = (event.x, event.y)
        self.pan(dx, dy)

    def _pan_key(self, dx: int, dy: int) -> Callable[[Any], None]:
        def pan(_event) -> None:
            if isinstance(self.root.focus_get(), ttk.Scale):
                return  # the arrow keys move the slider that has the focus
            self.pan(dx, dy)

        return pan

    def _wheel(self, event, towards: bool) -> None:
        self.zoom(1 / ZOOM_STEP if towards else ZOOM_STEP, self.picture_xy(event.x, event.y))

    def picture_xy(self, x: float, y: float) -> tuple[float, float]:
        """The point of the picture (pixels, y down, pixel centres at .5) under the widget
        coordinates (``x``, ``y``) of the view: the picture sits centred in the view."""
        width, height = self.size
        left = max(self.view.winfo_width() - width, 0) / 2
        top = max(self.view.winfo_height() - height, 0) / 2
        return x - left + 0.5, y - top + 0.5

    def pan(self, dx_px: float, dy_px: float) -> None:
        """Move the camera in the picture's plane: what lies at the target's depth moves
        ``dx_px`` right and ``dy_px`` down."""
        self.camera = self.camera.panned(dx_px, dy_px, self.size)
        self.redraw()

    def orbit(self, d_yaw_deg: float, d_pitch_deg: float) -> None:
        self.camera = self.camera.orbit(d_yaw_deg, d_pitch_deg)
        self.redraw()

    def zoom(self, factor: float, at: tuple[float, float] | None = None) -> None:
        """Multiply the camera's distance by ``factor``; with ``at`` (a point of the picture,
        pixels), towards it: what is seen there stays there."""
        if at is None:
            self.camera = self.camera.zoom(factor)
        else:
            self.camera = self.camera.zoomed_at(at[0], at[1], self.size, factor)
        self.redraw()

    @property
    def overlays(self) -> Overlays:
        return Overlays(**{name: var.get() for name, var in self.toggles.items()})

    # ---- drawing --------------------------------------------------------------------------

    def redraw(self) -> None:
        from PIL import Image, ImageTk

        values = self.posture.values
        frame = self.scene.frame(values, self.overlays, self.ghost, self.camera.direction)
        self.image = self.renderer.render(frame, self.camera)
        self._photo = ImageTk.PhotoImage(Image.fromarray(self.image), master=self.root)  # kept: Tk holds no ref
        self.view.configure(image=self._photo)
        for name, readout in self.readouts.items():
            readout.configure(text=f"{self.posture.value(name):.1f} {self.body.dof(name).unit}")
            # Where each Dof sits in its effective range now: a Modifier moves the other sliders.
            self.sliders[name].set(self.posture.param(name))
        self._draw_chart()

    def _draw_chart(self) -> None:
        from PIL import Image, ImageTk

        chart = self.chart
        if chart is None or not self.chart_shown.get():
            return
        self.chart_image = chart.image(self.posture.values)
        self._chart_photo = ImageTk.PhotoImage(Image.fromarray(self.chart_image), master=self.root)
        self.chart_view.configure(image=self._chart_photo)
        if chart.stale and not self._chart_redraw_pending:
            self._chart_redraw_pending = True
            self.root.after(CHART_REDRAW_MS, self._redraw_chart)

    def _redraw_chart(self) -> None:
        """The envelope again, at the Dofs it does not show as they are now."""
        self._chart_redraw_pending = False
        if self.chart is not None:
            self.chart.redraw_chart(self.posture.values)
            self._draw_chart()

    def _toggle_chart(self) -> None:
        if self.chart_shown.get():
            self.chart_view.grid()
            self._draw_chart()
        else:
            self.chart_view.grid_remove()

    def save_screenshot(self, path: str | Path | None = None) -> Path:
        """The picture in the window, as a PNG; without ``path``, in the current directory
        under a name that says the posture (``screenshot_name``), never over another file."""
        if self.image is None:
            raise RuntimeError("the window has drawn nothing yet")
        if path is None:
            path = _claim(Path.cwd(), screenshot_name(self.body, self.posture))
        written = save_png(self.image, path)
        self.status.configure(text=f"saved {written.name}", foreground="")
        return written

    def _show_rig(self) -> None:
        """The rig's latest measured posture as the ghost; a fault that stopped it, said."""
        stream = self.stream
        if stream is None:
            return
        if stream.latest is not None:
            self.ghost = stream.latest.measured
            self.redraw()
        if stream.fault is not None:
            message = f"rig stopped: {stream.fault}"
            self.status.configure(text=message, foreground="red", wraplength=260)
            print(f"rigbridge: {message}", file=sys.stderr)
            return
        self.root.after(RIG_VIEW_MS, self._show_rig)

    def close(self) -> None:
        if self.stream is not None:
            self.stream.stop()
        self.stream = None
        self.rig = None
        self.renderer.close()
        self.root.destroy()


def screenshot_name(body: Body, posture: Posture) -> str:
    """A file name for a picture of ``posture``: the body, then each Dof a slider moves that is
    away from its rest, with its value (``knee-flexion-45``, ``arm-wrist-flexion-60-abduction-
    minus10``). The joint is named when the body's sliders move more than one joint, once for
    its Dofs in a row."""
    moved = [name for name in body.dof_names if not body.is_driven(name)]
    several_joints = len({name.rpartition(".")[0] for name in moved}) > 1
    parts, joint_before = [body.name], None
    for name in moved:
        dof = body.dof(name)
        value = round(posture.value(name), 1)
        if abs(value - dof.rest) < 0.05:
            continue
        joint, _, local = name.rpartition(".")
        if several_joints and joint != joint_before:
            parts.append(joint)
        joint_before = joint
        number = f"{abs(value):g}".replace(".", "p")
        parts += [local, ("minus" if value < 0 else "") + number + ("" if dof.unit == "deg" else dof.unit)]
    return re.sub(r"[^A-Za-z0-9_-]+", "-", "-".join(parts))


def _claim(directory: Path, stem: str) -> Path:
    """``directory/stem.png``, or ``stem-2.png``, ``-3``... the first that is not there yet,
    created empty so no other screenshot takes it."""
    n = 1
    while True:
        path = directory / (f"{stem}.png" if n == 1 else f"{stem}-{n}.png")
        try:
            os.close(os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644))
        except FileExistsError:
            n += 1
            continue
        return path


def run_window(args, body: Body, base_dir: Path, posture: Posture) -> int:
    """``rigbridge preview --window`` (with ``--bus``: mirrored onto a rig). Exits 0 when the
    window is closed, 3 when a fault stopped the rig, 130 on Ctrl-C or SIGTERM."""
    size = args.size or (960, 640)
    framing: dict[str, Any] = {"focus": getattr(args, "focus", None), "hide": getattr(args, "hide", ()),
                               "only": getattr(args, "only", ()), "chart": getattr(args, "chart", "auto")}
    if args.bus is None:
        window = PreviewWindow(body, base_dir, size=size, overlays=args.overlays, posture=posture, view=args.view,
                               **framing)
        return _main_loop(window)
    from rigbridge.cli.rigopt import is_remote, open_rig

    if is_remote(args):
        return _remote_window(args, body, base_dir, posture, size, framing)

    with open_rig(args, body) as rig:
        window = PreviewWindow(body, base_dir, size=size, overlays=args.overlays, posture=posture, rig=rig,
                               view=args.view, **framing)
        try:
            status = _main_loop(window)
        finally:
            if window.stream is not None:
                window.stream.stop()  # before the rig closes: the servos hold by its stop policy
        if window.stream is not None and window.stream.fault is not None:
            return 3
    return status


def _remote_window(args, body: Body, base_dir: Path, posture: Posture, size: tuple[int, int],
                   framing: dict[str, Any]) -> int:
    """The window on a rig served elsewhere: the sliders stream to its host, whose guard checks
    them; the ghost is the posture the host measures."""
    from rigbridge.cli.remote import connect
    from rigbridge.net.stream import RemoteStream

    with connect(args, body) as rig:
        stream = RemoteStream(rig, posture).start()
        window = PreviewWindow(body, base_dir, size=size, overlays=args.overlays, posture=posture, view=args.view,
                               stream=stream, **framing)
        try:
            status = _main_loop(window)
        finally:
            stream.stop()
        return 3 if stream.fault is not None else status


def _main_loop(window: PreviewWindow) -> int:
    try:
        window.root.mainloop()
    except KeyboardInterrupt:
        print("rigbridge: interrupted: the window closed" + (", the rig stopped" if window.rig else ""),
              file=sys.stderr)
        return 130
    return 0
