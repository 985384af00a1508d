"""Maps of a parameter sweep: predicted verdict, simulated state, their agreement, basins.

The sweep runner writes a Zarr store (read with ``xarray.open_zarr``) with one dimension per
sweep axis, named by the parameter path (``support.mass``, ``clock.2.pendulum.length`` …),
whose coordinate holds the parameter values (attribute ``units``; an axis given as factors
also has the coordinate ``<parameter>_factor``), a ``start`` dimension (coordinate
``start_phase_deg``) and, per point, the theory's ``verdict`` and, per point and start, the
simulated ``state``; ``done`` marks the points computed.  Categorical variables are int8
codes with CF ``flag_values`` / ``flag_meanings`` attributes, decoded here from those
attributes (:func:`decode_categorical`).

Every ``plot_*`` function draws on the given ``fig``/``ax`` (a new figure when None) and
returns it.  What is drawn comes from the pure helpers (:func:`sweep_map_data`,
:func:`basin_fractions`, :func:`agreement`, …), which return plain arrays, so what a map
shows can be checked against the data.  Axes are labelled with the parameter path and its
units; an axis given as factors is drawn in factors of the base value ("× base").  A sweep
axis whose values are positive and geometrically spaced is drawn on a log scale.  Points
not ``done`` are drawn hatched grey, "not computed", in every panel.  matplotlib is
imported only when a figure is drawn.
"""

from __future__ import annotations

import operator
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._files import atomic_write

NOT_SWEEP_DIMS = ("start", "clock", "other_clock")
"""Dimensions of the store that are not sweep axes."""

SYNC_STATES = ("anti-phase", "in-phase", "locked")
"""Simulated states that count as synchronized (agree with the verdict ``synchronize``)."""

NO_SYNC_STATES = ("drifting", "stopped")
"""Simulated states that count as not synchronized (agree with ``no-synchronization``)."""

AGREEMENT = ("agree", "disagree", "uncertain")
"""Agreement categories, in the order of their colour codes."""

NOT_COMPUTED = "not computed"
SAVE_SUFFIXES = (".png", ".svg", ".pdf")
"""Output suffixes of :func:`plot_sweep_file`; the suffix chooses the format."""

PANELS = ("verdict", "state", "agreement")

_COLOURS = {
    "synchronize": "#2ca02c", "no-synchronization": "#d62728", "uncertain": "#ff9f1c",
    "not-applicable": "#9467bd",
    "anti-phase": "#1f77b4", "in-phase": "#17becf", "locked": "#98df8a", "drifting": "#d62728",
    "stopped": "#8c564b", "running": "#ff9f1c",
    "agree": "#2ca02c", "disagree": "#d62728",
}
_FALLBACK = ("#e377c2", "#7f7f7f", "#bcbd22", "#aec7e8", "#ffbb78", "#c5b0d5")
NOT_COMPUTED_COLOUR = "0.85"
NOT_COMPUTED_HATCH = "///"
NO_VALUE_COLOUR = "0.6"


# Pure helpers: what the maps show -------------------------------------------------------------

def category_colour(name: str, index: int = 0) -> str:
    """The colour of a category: fixed for the known verdicts, states and agreements."""
    return _COLOURS.get(name, _FALLBACK[index % len(_FALLBACK)])


def categories(variable) -> tuple[str, ...]:
    """The category names of a CF categorical variable, in the order of ``flag_values``.

    Raises
    ------
    ValueError
        If ``flag_values`` or ``flag_meanings`` is missing or they differ in length.
    """
    return tuple(name for name, _ in _flags(variable))


def _flags(variable) -> list[tuple[str, int]]:
    attrs = variable.attrs
    if "flag_values" not in attrs or "flag_meanings" not in attrs:
        raise ValueError(f"{variable.name!r} is not categorical: it needs the attributes "
                         "flag_values and flag_meanings")
    names = str(attrs["flag_meanings"]).split()
    values = np.atleast_1d(np.asarray(attrs["flag_values"])).astype(np.int64).tolist()
    if len(names) != len(values):
        raise ValueError(f"{variable.name!r}: {len(values)} flag_values but {len(names)} flag_meanings")
    return list(zip(names, values))


def decode_categorical(variable) -> np.ndarray:
    """Category names of each element of a CF categorical variable (a str array, same shape).

    Codes that are not among ``flag_values`` (fill values, NaN after masking) decode to ``""``.
    """
    flags = _flags(variable)
    codes = np.asarray(variable.values)
    out = np.full(codes.shape, "", dtype=f"<U{max((len(n) for n, _ in flags), default=1)}")
    if codes.dtype.kind == "f":
        valid = np.isfinite(codes)
        codes = np.where(valid, codes, 0)
    else:
        valid = np.ones(codes.shape, bool)
    for name, value in flags:
        out[valid & (codes == value)] = name
    return out


def agreement(verdict, state) -> np.ndarray:
    """Agreement of predicted verdicts and simulated states, elementwise (str array).

    ``agree``: synchronize with a state in :data:`SYNC_STATES`, or no-synchronization with a
    state in :data:`NO_SYNC_STATES`; ``disagree``: synchronize with a no-synchronization
    state or the other way round; ``uncertain``: anything else (an uncertain or
    not-applicable verdict, a ``running`` state).  ``""`` where either is missing (``""``).
    """
    v, s = np.asarray(verdict, dtype=str), np.asarray(state, dtype=str)
    sync, nosync = np.isin(s, SYNC_STATES), np.isin(s, NO_SYNC_STATES)
    out = np.full(np.broadcast(v, s).shape, "uncertain", dtype="<U9")
    out[((v == "synchronize") & sync) | ((v == "no-synchronization") & nosync)] = "agree"
    out[((v == "synchronize") & nosync) | ((v == "no-synchronization") & sync)] = "disagree"
    out[(v == "") | (s == "")] = ""
    return out


def category_counts(names, order) -> np.ndarray:
    """How often each category of ``order`` occurs along the last axis of ``names``.

    Returns an int array of shape ``names.shape[:-1] + (len(order),)``; ``""`` is not counted.
    """
    names = np.asarray(names, dtype=str)
    return np.stack([(names == name).sum(axis=-1) for name in order], axis=-1).reshape(
        names.shape[:-1] + (len(order),))


def most_common(names, order) -> np.ndarray:
    """The most common category along the last axis (ties: the first in ``order``); ``""`` if none."""
    counts = category_counts(names, order)
    pick = np.asarray(order, dtype=str)[np.argmax(counts, axis=-1)] if len(order) else np.full(counts.shape[:-1], "")
    return np.where(counts.sum(axis=-1) > 0, pick, "")


def category_index(names, order) -> np.ndarray:
    """Position of each name in ``order`` as floats, NaN for ``""`` or unknown names (what is coloured)."""
    names = np.asarray(names, dtype=str)
    out = np.full(names.shape, np.nan)
    for k, name in enumerate(order):
        out[names == name] = k
    return out


def is_log_spaced(values) -> bool:
    """True for at least 3 positive values in geometric (and not also arithmetic) progression."""
    v = np.asarray(values, dtype=float).ravel()
    if v.size < 3 or not np.all(np.isfinite(v)) or np.any(v <= 0):
        return False
    ratio, step = v[1:] / v[:-1], np.diff(v)
    geometric = np.allclose(ratio, ratio[0], rtol=1e-3, atol=0) and not np.isclose(ratio[0], 1.0)
    arithmetic = np.allclose(step, step[0], rtol=1e-3, atol=0)
    return bool(geometric and not arithmetic)


def cell_edges(values, log: bool = False) -> np.ndarray:
    """Edges of the cells around sorted values: midpoints (geometric means when ``log``), ends mirrored."""
    v = np.asarray(values, dtype=float).ravel()
    if log:
        return np.exp(cell_edges(np.log(v)))
    if v.size == 1:
        half = 0.5 * abs(v[0]) if v[0] != 0 else 0.5
        return np.array([v[0] - half, v[0] + half])
    middle = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - middle[0]], middle, [2 * v[-1] - middle[-1]]])


def sweep_axes(dataset) -> tuple[str, ...]:
    """The sweep dimensions of a store, in order (the dimensions of ``verdict``, or ``done``)."""
    for name in ("verdict", "done", "state"):
        if name in dataset.variables:
            return tuple(d for d in dataset[name].dims if d not in NOT_SWEEP_DIMS)
    raise ValueError("not a sweep store: it has none of the variables verdict, done, state")


@dataclass(frozen=True)
class SweepAxis:
    """One sweep axis as drawn: ``values`` (sorted; factors of the base for a factor axis),
    ``label`` (parameter path and units), ``log`` (drawn on a log scale), ``order`` (the
    positions in the store of the sorted values) and ``edges`` (cell edges, len + 1)."""

    dim: str
    values: np.ndarray
    label: str
    log: bool
    order: np.ndarray
    edges: np.ndarray


def _units_text(units) -> str:
    units = "" if units is None else str(units).strip()
    return "dimensionless" if units in ("", "1") else units


def sweep_axis(dataset, dim: str) -> SweepAxis:
    """How the sweep axis ``dim`` is drawn (see :class:`SweepAxis`).

    The values are those of the coordinate ``dim`` (label ``"dim (units)"``), or of
    ``<dim>_factor`` when the axis was given as factors (label ``"dim (× base B units)"``
    when the base B is the same at every point, else ``"dim (× base)"``); without a
    coordinate, the positions 0, 1, … (label ``"dim (index)"``).
    """
    n = dataset.sizes[dim]
    factor = f"{dim}_factor"
    coordinate = dataset[dim] if dim in dataset.coords else None
    units = None if coordinate is None else coordinate.attrs.get("units")
    if factor in dataset.variables and dataset[factor].dims == (dim,):
        values = np.asarray(dataset[factor].values, dtype=float)
        label = f"{dim} (× base)"
        if coordinate is not None and coordinate.dtype.kind in "iuf" and np.all(values != 0):
            base = np.asarray(coordinate.values, dtype=float) / values
            if np.allclose(base, base[0], rtol=1e-6):
                unit = "" if _units_text(units) == "dimensionless" else f" {_units_text(units)}"
                label = f"{dim} (× base {base[0]:.4g}{unit})"
    elif coordinate is not None and coordinate.dtype.kind in "iuf":
        values = np.asarray(coordinate.values, dtype=float)
        label = f"{dim} ({_units_text(units)})" if units is not None else dim
    else:
        values = np.arange(n, dtype=float)
        label = f"{dim} (index)"
    order = np.argsort(values, kind="stable")
    values = values[order]
    log = is_log_spaced(values)
    return SweepAxis(dim, values, label, log, order, cell_edges(values, log))


def _sorted(dataset, axes: tuple[SweepAxis, ...]):
    return dataset.isel({a.dim: a.order for a in axes})


def _check(dataset, names) -> None:
    missing = [name for name in names if name not in dataset.variables]
    if missing:
        raise ValueError(f"not a sweep store: missing {', '.join(missing)}")


def _done(dataset, dims) -> np.ndarray:
    if "done" not in dataset.variables:
        return np.ones(tuple(dataset.sizes[d] for d in dims), bool)
    return np.asarray(dataset["done"].transpose(*dims).values).astype(bool)


def _states(dataset, dims) -> np.ndarray:
    """Decoded simulated states, shape (*axes, start)."""
    state = dataset["state"]
    if "start" not in state.dims:
        state = state.expand_dims("start")
    return decode_categorical(state.transpose(*dims, "start"))


def _start_label(dataset, k: int) -> str:
    name = "start_phase_deg"
    if name in dataset.variables and "start" in dataset[name].dims:
        phases = np.atleast_1d(np.asarray(dataset[name].isel(start=k).values, dtype=float))
        if np.all(np.isnan(phases)):
            return "system start" if dataset.sizes.get("start", 1) == 1 else f"start {k} (system start)"
        return f"start {k} ({', '.join(f'{p:g}°' for p in phases)})"
    return f"start {k}"


def _start_index(dataset, start) -> int:
    n = dataset.sizes.get("start", 1)
    k = operator.index(start)
    if not -n <= k < n:
        raise ValueError(f"start {start} out of range: this sweep has {n} start(s), 0 … {n - 1}")
    return k % n


@dataclass(frozen=True)
class SweepMapData:
    """What :func:`plot_sweep` draws, per point (arrays shaped like the sorted sweep axes).

    ``verdict``, ``state`` and ``agreement`` are category names (``""``: not computed or no
    value); ``done`` marks the computed points; ``verdicts``, ``states`` and ``AGREEMENT``
    give the colour order (see :meth:`codes`); ``start`` is the start shown (None: the
    most common state over the ``n_starts`` starts); ``start_label`` describes it.
    """

    axes: tuple[SweepAxis, ...]
    verdict: np.ndarray
    state: np.ndarray
    agreement: np.ndarray
    done: np.ndarray
    verdicts: tuple[str, ...]
    states: tuple[str, ...]
    start: int | None
    n_starts: int
    start_label: str

    def names(self, panel: str) -> np.ndarray:
        """The category names of ``panel`` (``verdict``, ``state`` or ``agreement``)."""
        return {"verdict": self.verdict, "state": self.state, "agreement": self.agreement}[panel]

    def categories(self, panel: str) -> tuple[str, ...]:
        """The categories of ``panel`` in colour order."""
        return {"verdict": self.verdicts, "state": self.states, "agreement": AGREEMENT}[panel]

    def codes(self, panel: str) -> np.ndarray:
        """Colour codes of ``panel``: index into :meth:`categories`, NaN where no value."""
        return category_index(self.names(panel), self.categories(panel))


def sweep_map_data(dataset, start=None) -> SweepMapData:
    """The verdict, simulated state and agreement per point of a sweep store.

    Parameters
    ----------
    dataset : xarray.Dataset
        A sweep store (see the module docstring).
    start : int, optional
        Position along ``start`` of the start whose states are shown; None: per point the
        most common state over the starts (ties: the first in ``flag_meanings`` order).

    Returns
    -------
    SweepMapData
        Points not ``done`` have ``""`` in every panel.
    """
    _check(dataset, ("verdict", "state"))
    dims = sweep_axes(dataset)
    axes = tuple(sweep_axis(dataset, d) for d in dims)
    ds = _sorted(dataset, axes)
    done = _done(ds, dims)
    verdict = decode_categorical(ds["verdict"].transpose(*dims))
    states_order = categories(ds["state"])
    per_start = _states(ds, dims)
    n_starts = per_start.shape[-1]
    if start is None:
        state = most_common(per_start, states_order)
        label = f"most common state of {n_starts} starts" if n_starts > 1 else _start_label(ds, 0)
    else:
        k = _start_index(ds, start)
        state, label, start = per_start[..., k], _start_label(ds, k), k
    verdict, state = np.where(done, verdict, ""), np.where(done, state, "")
    return SweepMapData(axes, verdict, state, agreement(verdict, state), done,
                        categories(ds["verdict"]), states_order, start, n_starts, label)


@dataclass(frozen=True)
class BasinData:
    """What :func:`plot_basins` draws: per point the fraction of starts in each state.

    ``fractions`` has shape (*axes, len(states)), NaN where the point is not ``done`` or
    no start has a state; ``most_common`` and ``fraction_most_common`` (its fraction) are
    shaped like the axes (``""`` / NaN where no value).
    """

    axes: tuple[SweepAxis, ...]
    states: tuple[str, ...]
    fractions: np.ndarray
    done: np.ndarray
    n_starts: int

    @property
    def most_common(self) -> np.ndarray:
        valid = np.isfinite(self.fractions).all(axis=-1)
        pick = np.asarray(self.states, dtype=str)[np.argmax(np.nan_to_num(self.fractions), axis=-1)]
        return np.where(valid, pick, "")

    @property
    def fraction_most_common(self) -> np.ndarray:
        valid = np.isfinite(self.fractions).all(axis=-1)
        return np.where(valid, np.nanmax(np.where(valid[..., None], self.fractions, 0.0), axis=-1), np.nan)


def basin_fractions(dataset) -> BasinData:
    """Per point, the fraction of the starts ending in each simulated state (over starts with a state)."""
    _check(dataset, ("state",))
    dims = sweep_axes(dataset)
    axes = tuple(sweep_axis(dataset, d) for d in dims)
    ds = _sorted(dataset, axes)
    order = categories(ds["state"])
    per_start = _states(ds, dims)
    counts = category_counts(per_start, order).astype(float)
    total = counts.sum(axis=-1, keepdims=True)
    done = _done(ds, dims)
    with np.errstate(invalid="ignore", divide="ignore"):
        fractions = np.where((total > 0) & done[..., None], counts / total, np.nan)
    return BasinData(axes, order, fractions, done, per_start.shape[-1])


# Figures ----------------------------------------------------------------------------------------

_TITLES = {"verdict": "predicted (theory)", "state": "simulated", "agreement": "theory vs simulation"}


def _categorical_map(order):
    from matplotlib.colors import BoundaryNorm, ListedColormap

    colours = [category_colour(name, k) for k, name in enumerate(order)] or ["white"]
    cmap = ListedColormap(colours).with_extremes(bad=NO_VALUE_COLOUR)
    return cmap, BoundaryNorm(np.arange(len(colours) + 1) - 0.5, len(colours))


def _legend_handles(present, order, *, not_computed: bool, no_value: bool):
    from matplotlib.patches import Patch

    handles = [Patch(facecolor=category_colour(name, k), edgecolor="0.3", label=name)
               for k, name in enumerate(order) if name in present]
    if no_value:
        handles.append(Patch(facecolor=NO_VALUE_COLOUR, edgecolor="0.3", label="no value"))
    if not_computed:
        handles.append(Patch(facecolor=NOT_COMPUTED_COLOUR, hatch=NOT_COMPUTED_HATCH, edgecolor="0.5",
                             label=NOT_COMPUTED))
    return handles


def _hatch_not_done(ax, x_edges, y_edges, not_done) -> None:
    """Hatched grey cells where ``not_done`` (shape (len(y_edges) - 1, len(x_edges) - 1))."""
    if not np.any(not_done):
        return
    from matplotlib.colors import ListedColormap

    ax.pcolor(x_edges, y_edges, np.ma.masked_array(np.zeros(not_done.shape), mask=~not_done),
              cmap=ListedColormap([NOT_COMPUTED_COLOUR]), hatch=NOT_COMPUTED_HATCH, edgecolor="0.55",
              linewidth=0.0, label=NOT_COMPUTED)


def _set_scale(ax, axis: SweepAxis, which: str) -> None:
    if axis.log:
        (ax.set_xscale if which == "x" else ax.set_yscale)("log")
    (ax.set_xlim if which == "x" else ax.set_ylim)(axis.edges[0], axis.edges[-1])


def _draw_panel(ax, data: SweepMapData, panel: str, *, legend_loc: dict) -> None:
    order, names, codes = data.categories(panel), data.names(panel), data.codes(panel)
    cmap, norm = _categorical_map(order)
    if len(data.axes) == 1:
        (x,) = data.axes
        ax.pcolormesh(x.edges, [0.0, 1.0], codes[None, :], cmap=cmap, norm=norm, label=panel)
        _hatch_not_done(ax, x.edges, [0.0, 1.0], ~data.done[None, :])
        colours = [category_colour(n, order.index(n)) if n in order else
                   (NOT_COMPUTED_COLOUR if not d else NO_VALUE_COLOUR) for n, d in zip(names, data.done)]
        ax.scatter(x.values, np.full(len(x.values), 0.5), c=colours, edgecolors="k", linewidths=0.6, s=30,
                   zorder=3, label=f"{panel} points")
        _set_scale(ax, x, "x")
        ax.set_ylim(0.0, 1.0)
        ax.set_yticks([])
    else:
        x, y = data.axes
        ax.pcolormesh(x.edges, y.edges, codes.T, cmap=cmap, norm=norm, label=panel)
        _hatch_not_done(ax, x.edges, y.edges, ~data.done.T)
        _set_scale(ax, x, "x")
        _set_scale(ax, y, "y")
    title = _TITLES[panel] + (f": {data.start_label}" if panel == "state" else "")
    if panel == "agreement":
        counts = [f"{int(np.sum(names == a))} {a}" for a in AGREEMENT if np.any(names == a)]
        title += f" ({', '.join(counts)})" if counts else ""
    ax.set_title(title, fontsize=10)
    handles = _legend_handles(set(names.ravel().tolist()), order, not_computed=bool(np.any(~data.done)),
                              no_value=bool(np.any((names == "") & data.done)))
    if handles:
        ax.legend(handles=handles, fontsize=8, **legend_loc)


def plot_sweep(dataset, *, fig=None, start=None):
    """Maps of a 1-D or 2-D sweep: predicted verdict, simulated state and their agreement.

    2-D: three colour maps side by side with shared axes, the first sweep axis along x, the
    second along y (log scales for geometrically spaced values).  1-D: three coloured
    strips along the sweep axis, one above the other with a shared x axis, with a marker
    at each point.  Each panel has a legend naming its categories; points not ``done`` are
    hatched grey ("not computed").  What is drawn is :func:`sweep_map_data`.

    Parameters
    ----------
    dataset : xarray.Dataset
        A sweep store (``xarray.open_zarr`` of the runner's output).
    fig : Figure or SubFigure, optional
        Drawn on (its subplots are added); a new figure when None.
    start : int, optional
        Position along ``start`` of the start whose states are shown; None: the most common
        state over the starts at each point.

    Returns
    -------
    Figure or SubFigure
        ``fig``; its axes are the verdict, state and agreement panels in that order.

    Raises
    ------
    ValueError
        For a sweep with other than 1 or 2 axes, or a store lacking verdict/state.
    """
    data = sweep_map_data(dataset, start=start)
    if len(data.axes) not in (1, 2):
        raise ValueError(f"plot_sweep draws 1-D or 2-D sweeps; this one has {len(data.axes)} axes "
                         f"({', '.join(a.dim for a in data.axes) or 'none'}): select a slice with "
                         "dataset.isel(...) first")
    one_d = len(data.axes) == 1
    if fig is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(9, 5) if one_d else (15, 5.2), layout="constrained")
    if one_d:
        axes = fig.subplots(3, 1, sharex=True)
        legend_loc = dict(loc="center left", bbox_to_anchor=(1.01, 0.5), borderaxespad=0.0)
    else:
        axes = fig.subplots(1, 3, sharex=True, sharey=True)
        legend_loc = dict(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=2, borderaxespad=0.0)
    for ax, panel in zip(axes, PANELS):
        _draw_panel(ax, data, panel, legend_loc=legend_loc)
    if one_d:
        axes[-1].set_xlabel(data.axes[0].label)
    else:
        for ax in axes:
            ax.set_xlabel(data.axes[0].label)
        axes[0].set_ylabel(data.axes[1].label)
    n = int(np.sum(data.done))
    fig.suptitle(f"sweep over {' × '.join(a.dim for a in data.axes)}: {n} of {data.done.size} points computed")
    return fig


def _marker_area(ax, nx: int, ny: int) -> float:
    """Marker area (points²) whose diameter is about half a map cell, within [6, 80]."""
    box = ax.get_window_extent()
    dpi = ax.figure.dpi
    cell = min(box.width / max(nx, 1), box.height / max(ny, 1)) * 72.0 / dpi
    return float(np.clip((0.5 * cell) ** 2, 6.0, 80.0))


def plot_basins(dataset, *, ax=None):
    """Basins of attraction: the fraction of the starts ending in each state, per point.

    1-D: stacked bars (one colour per state, legend naming the states).  2-D: the fraction of
    starts in the most common state as a grey colour map (white 0 to mid-grey 1, with a
    colour bar), and at each point a marker coloured by that state (legend naming the
    states).  Points not ``done`` are hatched grey.  What is drawn is
    :func:`basin_fractions`.  Returns the Axes.
    """
    data = basin_fractions(dataset)
    if len(data.axes) not in (1, 2):
        raise ValueError(f"plot_basins draws 1-D or 2-D sweeps; this one has {len(data.axes)} axes: "
                         "select a slice with dataset.isel(...) first")
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
    not_done = ~data.done
    if len(data.axes) == 1:
        (x,) = data.axes
        low, high = (np.log(x.edges) if x.log else x.edges)[:-1], (np.log(x.edges) if x.log else x.edges)[1:]
        shrink = 0.08 * (high - low)
        left, right = low + shrink, high - shrink
        if x.log:
            left, right = np.exp(left), np.exp(right)
        bottom = np.zeros(len(x.values))
        for k, state in enumerate(data.states):
            heights = np.nan_to_num(data.fractions[:, k])
            if not np.any(heights > 0):
                continue
            ax.bar(left, heights, width=right - left, bottom=bottom, align="edge", label=state,
                   color=category_colour(state, k), edgecolor="white", linewidth=0.5)
            bottom = bottom + heights
        if np.any(not_done):
            ax.bar(left[not_done], np.ones(int(np.sum(not_done))), width=(right - left)[not_done], align="edge",
                   color=NOT_COMPUTED_COLOUR, hatch=NOT_COMPUTED_HATCH, edgecolor="0.55", linewidth=0.0,
                   label=NOT_COMPUTED)
        _set_scale(ax, x, "x")
        ax.set(xlabel=x.label, ylabel="fraction of starts", ylim=(0.0, 1.0))
        ax.set_title(f"basins: final state of {data.n_starts} starts", fontsize=10)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, borderaxespad=0.0)
        return ax
    x, y = data.axes
    import matplotlib
    from matplotlib.colors import ListedColormap

    greys = ListedColormap(matplotlib.colormaps["Greys"](np.linspace(0.0, 0.65, 256)), name="fraction")
    mesh = ax.pcolormesh(x.edges, y.edges, data.fraction_most_common.T, cmap=greys, vmin=0.0, vmax=1.0,
                         label="fraction in most common state")
    _hatch_not_done(ax, x.edges, y.edges, not_done.T)
    ax.get_figure().colorbar(mesh, ax=ax, label="fraction of starts in the most common state")
    best = data.most_common
    gx, gy = np.meshgrid(x.values, y.values, indexing="ij")
    shown = best != ""
    colours = [category_colour(s, data.states.index(s)) for s in best[shown]]
    ax.scatter(gx[shown], gy[shown], c=colours, edgecolors="k", linewidths=0.6,
               s=_marker_area(ax, *best.shape), zorder=3, label="most common state")
    _set_scale(ax, x, "x")
    _set_scale(ax, y, "y")
    ax.set(xlabel=x.label, ylabel=y.label)
    ax.set_title(f"basins: most common final state of {data.n_starts} starts", fontsize=10)
    handles = _legend_handles(set(best.ravel().tolist()), data.states, not_computed=bool(np.any(not_done)),
                              no_value=False)
    for handle in handles[:-1] if np.any(not_done) else handles:
        handle.set_edgecolor("k")
    if handles:
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=2, fontsize=8,
                  borderaxespad=0.0)
    return ax


def plot_sweep_file(path: str | os.PathLike, out_path: str | os.PathLike, *, start=None, dpi: int = 120) -> Path:
    """Draw the maps of the sweep store ``path`` to ``out_path`` (.png, .svg or .pdf by suffix).

    The store is opened with ``xarray.open_zarr``.  The figure is :func:`plot_sweep` (with
    ``start``), plus the :func:`plot_basins` panel when the sweep has more than one start
    (beside the 2-D maps, below the 1-D strips).  Written to a temporary file beside
    ``out_path`` and renamed, so a failed write leaves nothing half-written.

    Returns
    -------
    Path
        ``out_path``.

    Raises
    ------
    ValueError
        For another suffix (before the store is read), or a store :func:`plot_sweep` cannot draw.
    """
    target = Path(out_path)
    suffix = target.suffix.lower()
    if suffix not in SAVE_SUFFIXES:
        raise ValueError(f"cannot save sweep maps to {target.name!r}: the suffix chooses the format, "
                         f"one of {', '.join(SAVE_SUFFIXES)}")
    import xarray as xr
    from matplotlib.figure import Figure

    with xr.open_zarr(path) as dataset:
        dims = sweep_axes(dataset)
        basins = dataset.sizes.get("start", 1) > 1
        one_d = len(dims) == 1
        if not basins:
            fig = Figure(figsize=(9, 5) if one_d else (15, 5.2), layout="constrained")
            plot_sweep(dataset, fig=fig, start=start)
        elif one_d:
            fig = Figure(figsize=(9, 8.5), layout="constrained")
            top, bottom = fig.subfigures(2, 1, height_ratios=[5, 3.2])
            plot_sweep(dataset, fig=top, start=start)
            plot_basins(dataset, ax=bottom.subplots())
        else:
            fig = Figure(figsize=(20, 5.6), layout="constrained")
            left, right = fig.subfigures(1, 2, width_ratios=[3, 1.25])
            plot_sweep(dataset, fig=left, start=start)
            plot_basins(dataset, ax=right.subplots())
    atomic_write(target, lambda temporary: fig.savefig(temporary, format=suffix[1:], dpi=dpi,
                                                       bbox_inches="tight"))
    return target
