"""An animation of a simulated run: the pendulums (and cases) swinging from the moving support.

>>> import huygens_sync as hs
>>> from huygens_sync.plot.animation import animate
>>> run = hs.simulate(hs.preset("table1-identical"), periods=300, trajectory_periods=300)
>>> animate(run, "table1.gif")   # doctest: +SKIP

The small angles of the model are drawn as they are (unless ``swing_magnification`` is
given): a pendulum hangs at x/e from its case's centre line, a case at u/e_case from the
vertical.  The support's displacement is magnified, so that its motion can be seen at all.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Callable

import numpy as np

from .._files import atomic_write
from ..simulation.diagnostics import wrap_degrees
from .runs import break_at_wraps, clock_labels, n_clocks, phase_difference_series

SUFFIXES = (".gif", ".mp4")
DEFAULT_SECONDS = 30.0
"""The longest animation made when ``seconds`` is not given, s."""


STROBOSCOPIC_FROM = 0.75
"""Frames this many periods apart (or more) show the swing stroboscopically, and the title says so."""


# Pure helpers --------------------------------------------------------------------------------

def frame_indices(n_samples: int, fps: float, seconds: float, samples_per_period: float | None = None, *,
                  stroboscopic: bool = True) -> np.ndarray:
    """Which samples become frames: every ``stride``-th, at most ``fps·seconds`` of them.

    The fitting stride is s₀ = ⌈n_samples / (fps·seconds)⌉.  If that leaves fewer than 4
    frames per period, a pendulum would jump about, so with ``stroboscopic`` (and
    ``samples_per_period`` known) the stride is raised to the first value ≥ s₀ (and ≥ 0.9
    period) that advances the swing by 3-10 % of a period per frame, mod whole periods:
    the pendulums then seem to swing slowly, and every frame still shows all of them at
    one instant.  If no such stride exists (coarse sampling) s₀ is kept.
    """
    if n_samples <= 0:
        return np.empty(0, dtype=int)
    wanted = max(1, int(math.floor(fps * seconds + 1e-9)))
    stride = max(1, math.ceil(n_samples / wanted))
    if stroboscopic and samples_per_period and stride > samples_per_period / 4:
        low = max(stride, math.ceil(0.9 * samples_per_period))
        for candidate in range(low, low + 3 * math.ceil(samples_per_period) + 1):
            if 0.03 <= (candidate / samples_per_period) % 1.0 <= 0.10:
                stride = candidate
                break
    return np.arange(0, n_samples, stride)


def default_magnification(run, swing_magnification: float = 1.0) -> float:
    """Support magnification making its largest excursion that of the largest pendulum swing as drawn.

    swing_magnification · max |x_k| / max |y| over the samples, at least 1; 1 on a fixed or
    motionless support.
    """
    if "y" not in run.coordinates or len(run.samples) == 0:
        return 1.0
    support = float(np.max(np.abs(run.samples[:, run.coordinates.index("y")])))
    pendulums = [run.coordinates.index(f"x{k + 1}") for k in range(n_clocks(run))]
    swing = float(np.max(np.abs(run.samples[:, pendulums])))
    return max(1.0, swing_magnification * swing / support) if support > 0 else 1.0


def clock_geometry(system) -> list[dict]:
    """Per clock: pendulum length ``e`` and, if it has a case, its ``case_length`` and ``offset`` (m)."""
    return [{"e": c.pendulum.length, "case_length": c.case.length if c.case else None,
             "offset": c.case.offset if c.case else 0.0} for c in system.clocks]


def poses(run, rows: np.ndarray, geometry: list[dict], spacing: float, magnification: float,
          swing_magnification: float = 1.0) -> dict:
    """Drawn positions (m) at the sample rows ``rows``.

    Returns ``support`` (drawn support shift, magnification·y), and per clock arrays of shape
    (frames,): ``case_angle`` (u/e_case, rad; 0 without a case), ``case_pivot_x``,
    ``pivot_x``, ``pivot_y`` (pendulum pivot) and ``bob_x``, ``bob_y`` (mass centre); clock k
    (0-based) hangs at rest at x = k·spacing, the support's underside at y = 0.  The
    pendulum hangs at x/e from its case's centre line, the case at u/e_case from the
    vertical; both angles are multiplied by ``swing_magnification`` (1: as they are).
    """
    q = run.samples[rows, : len(run.coordinates)]
    column = run.coordinates.index

    support = magnification * q[:, column("y")] if "y" in run.coordinates else np.zeros(len(rows))
    clocks = []
    for k, g in enumerate(geometry):
        case = g["case_length"] is not None
        phi = (swing_magnification * q[:, column(f"u{k + 1}")] / g["case_length"] if case
               else np.zeros(len(rows)))
        hang = k * spacing + support
        pivot_x = hang + g["offset"] * np.sin(phi)
        pivot_y = -g["offset"] * np.cos(phi)
        theta = phi + swing_magnification * q[:, column(f"x{k + 1}")] / g["e"]
        clocks.append({"case_angle": phi, "case_pivot_x": hang, "pivot_x": pivot_x, "pivot_y": pivot_y,
                       "bob_x": pivot_x + g["e"] * np.sin(theta), "bob_y": pivot_y - g["e"] * np.cos(theta)})
    return {"support": support, "clocks": clocks}


def phase_readout(run, times: np.ndarray) -> np.ndarray:
    """Phase difference of clocks 2 … N minus clock 1 at ``times`` (s), wrapped, degrees.

    Interpolated between the clock's crossings; NaN outside them.  Shape (len(times), N − 1).
    """
    out = np.full((len(times), max(n_clocks(run) - 1, 0)), np.nan)
    for j, (t, d, _) in enumerate(phase_difference_series(run)):
        t = t * run.reference.period
        if len(t):
            inside = (times >= t[0]) & (times <= t[-1])
            out[inside, j] = np.interp(times[inside], t, d)
    return wrap_degrees(out)


def _spring(x0: float, x1: float, y: float, height: float, coils: int = 6) -> tuple[np.ndarray, np.ndarray]:
    xs = np.linspace(x0, x1, 2 * coils + 3)
    ys = np.full(len(xs), y)
    ys[1:-1:2], ys[2:-1:2] = y + height / 2, y - height / 2
    ys[-2] = y
    return xs, ys


# The animation -------------------------------------------------------------------------------

def _writer(suffix: str, fps: float, moving: list):
    """The movie writer for ``suffix``; the GIF one redraws only the ``moving`` artists (blitting)."""
    from matplotlib.animation import FFMpegWriter, PillowWriter

    if suffix == ".mp4":
        if not FFMpegWriter.isAvailable():
            raise ValueError("an .mp4 animation needs ffmpeg, which was not found on PATH; "
                             "install it or write a .gif (the output suffix chooses the format)")
        return FFMpegWriter(fps=fps)

    class _BlitPillowWriter(PillowWriter):
        """PillowWriter that draws the still parts once and keeps 8-bit palette frames."""

        def setup(self, fig, outfile, dpi=None):
            from matplotlib.backends.backend_agg import FigureCanvasAgg

            super().setup(fig, outfile, dpi=dpi)
            fig.set_dpi(self.dpi)
            canvas = FigureCanvasAgg(fig)
            for artist in moving:
                artist.set_animated(True)
            canvas.draw()
            self._background = canvas.copy_from_bbox(fig.bbox)

        def grab_frame(self, **savefig_kwargs):
            from PIL import Image

            canvas = self.fig.canvas
            canvas.restore_region(self._background)
            for artist in moving:
                self.fig.draw_artist(artist)
            frame = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
            self._frames.append(frame.convert("RGB").quantize(256, method=Image.Quantize.FASTOCTREE))

    return _BlitPillowWriter(fps=fps)


def animate(run, path: str | os.PathLike, *, fps: float = 25, seconds: float | None = None,
            support_magnification: float | None = None, progress: Callable[[float], None] | None = None,
            stroboscopic: bool = True, swing_magnification: float = 1.0, dpi: float = 72,
            figsize: tuple[float, float] = (6.4, 4.8)) -> Path:
    """Write an animation of ``run`` to ``path``: a GIF, or an MP4 if ffmpeg is installed.

    Each pendulum hangs from the support, drawn as a beam on springs that moves sideways
    (magnified); a clock with a case hangs in it.  A readout gives the time in reference
    periods and each phase difference to clock 1 (from the crossings), and a strip below
    traces the phase difference so far.

    Time is compressed by striding (see :func:`frame_indices`): the frames are every
    ``stride``-th trajectory sample, shown at ``fps``, so the animation lasts at most
    ``seconds`` and plays ``stride · Δt · fps`` simulated seconds per second (Δt =
    T / samples_per_period, T the reference period).  Striding only the fit, s₀ =
    ⌈samples / (fps · seconds)⌉, would show a long run's pendulums at random points of their
    swing (0.45 period apart below), so by default (``stroboscopic``) the stride is raised to
    just over a whole number of periods: the pendulums seem to swing slowly (a
    stroboscope's slow motion) while every frame still shows them all at one instant, so
    which swing together — the phase relation — reads true.  For example
    ``simulate(hs.preset("table1-identical"), periods=300, trajectory_periods=300)``
    (20 samples per period, clocks started 18° apart) has 6001 samples: s₀ = 9, raised to 21
    (1.05 periods), gives 286 frames — 11.4 s at 26.25 periods per second, in which the phase
    difference swings ever wider about 0°, slips over near period 150 and locks in anti-phase
    (about period 200, 7.6 s in), the pendulums then swinging opposite; with
    ``stroboscopic=False`` it is 667 frames, 26.7 s at 11.25 periods per second.

    Parameters
    ----------
    run : Simulation or SavedRun
        A run sampled over the span to animate, e.g.
        ``simulate(..., samples_per_period=20, trajectory_periods=periods)``; only the sampled
        span is shown.  A saved run needs its stored system (pendulum lengths).
    path : str or path-like
        Output file; the suffix chooses the format: ``.gif`` (matplotlib's PillowWriter)
        or ``.mp4`` (FFMpegWriter, needs ffmpeg).  Written to a temporary file beside it,
        then renamed: nothing half-written is left.
    fps : float
        Frames per second of the animation.
    seconds : float, optional
        Longest duration of the animation, s; default 30 s.
    support_magnification : float, optional
        Factor on the support's displacement as drawn; default :func:`default_magnification`
        (its largest excursion drawn as large as the largest pendulum swing).
    progress : callable, optional
        Called with the fraction of frames written (0-1).
    stroboscopic : bool
        Raise the stride to just over whole periods when the fit leaves < 4 frames a period.
    swing_magnification : float
        Factor on the pendulum and case angles as drawn; default 1, the true small angles
        (a 1 cm swing of a 25 cm pendulum is ±2.3°).
    dpi, figsize : float, (float, float)
        Resolution (dots per inch) and size (inches) of the frames.

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    ValueError
        For a suffix other than .gif/.mp4, an .mp4 without ffmpeg, a run without samples or
        without its system, or a non-positive ``fps``, ``seconds``, ``dpi`` or magnification.
    """
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"cannot animate to {target.name!r}: the output suffix chooses the format, "
                         f"and must be .gif or .mp4")
    seconds = DEFAULT_SECONDS if seconds is None else seconds
    for name, value in (("fps", fps), ("seconds", seconds), ("dpi", dpi)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a positive number, got {value!r}")
    if len(run.samples) == 0:
        raise ValueError("the run has no trajectory samples to animate; simulate it with "
                         "trajectory_periods=periods (and samples_per_period > 0)")
    system = getattr(run, "system", None)
    if system is None:
        raise ValueError("animating needs the run's system (its pendulum lengths), which this run lacks")
    if not (isinstance(swing_magnification, (int, float)) and math.isfinite(swing_magnification)
            and swing_magnification > 0):
        raise ValueError(f"swing_magnification must be a positive number, got {swing_magnification!r}")
    magnification = (default_magnification(run, swing_magnification) if support_magnification is None
                     else support_magnification)
    if not (isinstance(magnification, (int, float)) and math.isfinite(magnification) and magnification > 0):
        raise ValueError(f"support_magnification must be a positive number, got {magnification!r}")

    per_period = (run.reference.period / (run.sample_times[1] - run.sample_times[0])
                  if len(run.sample_times) > 1 else None)
    rows = frame_indices(len(run.samples), fps, seconds, per_period, stroboscopic=stroboscopic)
    figure, update, moving = _scene(run, rows, magnification, swing_magnification, fps, figsize, dpi)
    writer = _writer(suffix, fps, moving)

    def write(temporary: Path) -> None:
        with writer.saving(figure, temporary, dpi):
            for i in range(len(rows)):
                update(i)
                writer.grab_frame()
                if progress is not None:
                    progress((i + 1) / len(rows))

    return atomic_write(target, write, suffix=f".part{suffix}")


def _scene(run, rows: np.ndarray, magnification: float, swing: float, fps: float, figsize, dpi):
    """The figure and an ``update(frame)`` that moves everything to frame ``frame``."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Polygon, Rectangle

    geometry = clock_geometry(run.system)
    period = run.reference.period
    depth = max(g["offset"] + g["e"] for g in geometry)
    case_depth = [1.12 * (g["offset"] + g["e"]) + 0.07 * depth if g["case_length"] else 0.0  # encloses the pendulum
                  for g in geometry]
    width = 0.45 * max(g["e"] for g in geometry)
    spacing = 1.6 * width + 0.35 * depth
    pose = poses(run, rows, geometry, spacing, magnification, swing)
    times = run.sample_times[rows]
    phases = phase_readout(run, times)
    labels = clock_labels(run)
    sliding = "y" in run.coordinates
    n = len(geometry)

    two = n >= 2
    figure = Figure(figsize=figsize, dpi=dpi, layout="constrained")
    if two:
        scene_ax, strip = figure.subplots(2, 1, height_ratios=[3, 1])
    else:
        scene_ax, strip = figure.subplots(1, 1), None
    left, right = -spacing, (n - 1) * spacing + spacing
    beam = 0.06 * depth
    bottom = -max(max(case_depth), depth) - 0.12 * depth
    scene_ax.set(xlim=(left - 0.15 * spacing, right + 0.15 * spacing), ylim=(bottom, 0.15 * depth), aspect="equal")
    scene_ax.set_axis_off()

    ground = dict(color="0.55", lw=1)
    for k in range(n):
        scene_ax.plot([k * spacing] * 2, [0, bottom + 0.1 * depth], ls=":", **ground)  # rest lines
    beam_patch = Rectangle((left + 0.25 * spacing, 0), right - left - 0.5 * spacing, beam, color="0.3",
                           hatch=None if sliding else "//", fill=sliding)
    scene_ax.add_patch(beam_patch)
    springs = []
    if sliding:
        for wall in (left, right):
            scene_ax.plot([wall, wall], [-0.5 * beam, 1.5 * beam], color="0.2", lw=3)
            springs.append(scene_ax.plot([], [], color="0.35", lw=1)[0])
    cases, rods, bobs = [], [], []
    for k, g in enumerate(geometry):
        if g["case_length"]:
            cases.append(scene_ax.add_patch(Polygon(np.zeros((4, 2)), closed=True, fill=False, ec="0.45", lw=1.5)))
        else:
            cases.append(None)
        rods.append(scene_ax.plot([], [], color=f"C{k}", lw=2)[0])
        bobs.append(scene_ax.add_patch(Circle((0, 0), 0.07 * depth, color=f"C{k}", zorder=3)))
    readout = scene_ax.set_title(" ", loc="left", family="monospace", fontsize=9)
    step = (times[1] - times[0]) / period if len(times) > 1 else 0.0
    strobe = (f"stroboscopic: one frame every {step:.3g} periods, so the swing seems slow; "
              if step >= STROBOSCOPIC_FROM else "")
    figure.suptitle(strobe + f"support motion ×{magnification:.3g}" + (f", angles ×{swing:.3g}" if swing != 1 else "")
                    + f"; {step * fps:.3g} periods per second", fontsize=8, color="0.4")

    if two:
        traced = []
        for j, (t, d, _) in enumerate(phase_difference_series(run)):
            x, y, _ = break_at_wraps(t, d)
            strip.plot(x, y, color="0.85", lw=1)
            traced.append((x, y, strip.plot([], [], color=f"C{j + 1}", lw=1.2)[0]))
        cursor = strip.axvline(times[0] / period, color="0.3", lw=0.8)
        strip.set(xlim=(0, run.sample_times[-1] / period), ylim=(-190, 190), yticks=[-180, 0, 180],
                  xlabel="time (reference periods)", ylabel="Δφ (deg)")
        strip.tick_params(labelsize=8)
        strip.xaxis.label.set_size(8)
        strip.yaxis.label.set_size(8)

    def update(i: int) -> None:
        shift = pose["support"][i]
        beam_patch.set_x(left + 0.25 * spacing + shift)
        if sliding:
            ends = (left + 0.25 * spacing + shift, right - 0.25 * spacing + shift)
            springs[0].set_data(*_spring(left, ends[0], 0.5 * beam, beam))
            springs[1].set_data(*_spring(right, ends[1], 0.5 * beam, beam))
        for k, c in enumerate(pose["clocks"]):
            if cases[k] is not None:
                phi, w, h = c["case_angle"][i], width, case_depth[k]
                corners = np.array([[-w / 2, 0], [w / 2, 0], [w / 2, -h], [-w / 2, -h]])
                rot = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
                cases[k].set_xy(corners @ rot.T + [c["case_pivot_x"][i], 0.0])
            rods[k].set_data([c["pivot_x"][i], c["bob_x"][i]], [c["pivot_y"][i], c["bob_y"][i]])
            bobs[k].center = (c["bob_x"][i], c["bob_y"][i])
        parts = [f"t = {times[i] / period:6.1f} periods"]
        for j in range(n - 1):
            value = phases[i, j]
            shown = "     —" if math.isnan(value) else f"{value:+6.1f}°"
            parts.append(f"{labels[j + 1]} − {labels[0]}: {shown}")
        readout.set_text("\n".join(["   ".join(parts[:2]), *parts[2:]]))
        if two:
            now = times[i] / period
            for x, y, line in traced:
                upto = np.searchsorted(x, now, side="right")   # x is time-ordered, without NaN
                line.set_data(x[:upto], y[:upto])
            cursor.set_xdata([now, now])

    update(0)
    figure.draw_without_rendering()        # lay out once (constrained), then keep it fixed
    figure.set_layout_engine(None)
    moving = [beam_patch, *springs, *(c for c in cases if c is not None), *rods, *bobs, readout]
    if two:
        moving += [line for _, _, line in traced] + [cursor]
    return figure, update, moving

