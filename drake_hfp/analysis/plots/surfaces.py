"""profile.png and sphere_metric.png, and which of them a surface gets (the thesis parabola, the sphere)."""

from __future__ import annotations

import math

import numpy as np

from drake_hfp.analysis.plots.log_view import FigureLog
from drake_hfp.analysis.plots.options import Options
from drake_hfp.analysis.plots.panels import ACTUAL, DESIRED, events, finish, new_figure, plot

__all__ = ["fig_profile", "fig_sphere", "surface_figures"]


_THESIS_PARABOLA = (6.0, -3.0)  # z = 6x² − 3x (§5.4)


_THESIS_SPHERE = (np.zeros(3), 0.5)  # centre, radius (§5.5)


def fig_profile(d: FigureLog, title: str, opts: Options, parabola):
    a, b, R, p = parabola
    tip = d.get("p_TC", (3,))
    cp = d.get("contact_point_T", (3,))
    fig, axes = new_figure(
        1,
        1,
        f"x–z profile in the task frame: tool tip against z = {a:g} x² {'−' if b < 0 else '+'} {abs(b):g} x",
        title,
        opts,
        size=(9.0, 7.0),
        sharex=False,
    )
    ax = axes[0, 0]
    xs = ((tip - p) @ R)[:, 0]  # the path's abscissa along the surface's own x axis
    xs = xs[np.isfinite(xs)]
    lo, hi = (float(xs.min()), float(xs.max())) if xs.size else (-0.05, 0.55)
    pad = max(0.05, 0.1 * (hi - lo))
    x_S = np.linspace(lo - pad, hi + pad, 400)
    curve_S = np.stack([x_S, np.zeros_like(x_S), a * x_S**2 + b * x_S], axis=1)
    curve_T = curve_S @ R.T + p
    import matplotlib

    width = 4.0 * float(matplotlib.rcParams["lines.linewidth"])
    ax.plot(curve_T[:, 0], curve_T[:, 2], color="0.75", linewidth=width, solid_capstyle="butt", label="surface")
    ax.plot(d.dec(tip[:, 0]), d.dec(tip[:, 2]), marker=d.marker, **ACTUAL, label="tool tip (ball centre)")
    if np.isfinite(cp).any():  # on top of the surface band, which it lies on
        ax.plot(d.dec(cp[:, 0]), d.dec(cp[:, 2]), color="tab:green", marker=d.marker, label="contact point", zorder=3)
    ax.set_aspect("equal", adjustable="datalim")
    return finish(fig, axes, ["task z (m)"], xlabel="task x (m)")


def fig_sphere(d: FigureLog, title: str, opts: Options, sphere):
    c, r = sphere
    tip = d.get("p_TC", (3,))
    cp = d.get("contact_point_T", (3,))
    at_origin = np.allclose(c, 0.0)
    expr = "x² + y² + z²" if at_origin else "|p − c|²"
    fig, axes = new_figure(
        1, 1, f"sphere metric m = {expr} against r² = {r * r:g} m²", title, opts, size=(10.0, 5.0), sharex=False
    )
    ax = axes[0, 0]
    has_cp = np.isfinite(cp).all(axis=1)
    m_tip = np.sum((tip - c) ** 2, axis=1)
    ax.axhline(r * r, **dict(DESIRED, color="k"), label="r² (surface)")
    if has_cp.any():
        m = np.where(has_cp, np.sum((np.where(has_cp[:, None], cp, 0.0) - c) ** 2, axis=1), m_tip)
        plot(ax, d, m, ACTUAL, "contact point (tool tip if none)")
        plot(ax, d, m_tip, dict(color="tab:purple", linestyle=":"), "tool tip p_TC")
    else:
        plot(ax, d, m_tip, ACTUAL, "tool tip p_TC")
    events(ax, d)
    return finish(fig, axes, ["m (m²)"])


def _candidates(surface):
    if surface is None:
        return []
    items = list(surface) if isinstance(surface, (list, tuple)) else [surface]
    out = []
    for s in items:
        out.append(s)
        inner = getattr(s, "surface", None)  # a SurfaceHandle
        if inner is not None:
            out.append(inner)
        geometry = getattr(s, "geometry", None)
        if geometry is not None:
            out.append(geometry)
    return out


def _is_parabola(s) -> bool:
    return hasattr(s, "a") and hasattr(s, "b")


def _is_sphere(s) -> bool:
    return hasattr(s, "radius") and hasattr(s, "center")


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Drake's RollPitchYaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _parabola_params(s):
    """(a, b, R_TS, p_TS) of a parabola-like object (thesis values for None)."""
    if s is None:
        return (*_THESIS_PARABOLA, np.eye(3), np.zeros(3))
    R, p = np.eye(3), np.zeros(3)
    X = getattr(s, "X_TS", None)
    if X is not None:
        R, p = np.asarray(X.rotation().matrix(), dtype=float), np.asarray(X.translation(), dtype=float)
    elif getattr(s, "pose", None) is not None:
        pose = np.asarray(s.pose, dtype=float).reshape(-1)
        if pose.size == 6:
            R, p = _rpy_matrix(*pose[3:6]), pose[:3]
    return float(s.a), float(s.b), R, p


def surface_figures(kind: str, surface):
    """(parabola params or None, (centre, radius) or None) for the surface figures."""
    cands = _candidates(surface)
    par = next((s for s in cands if _is_parabola(s)), None)
    sph = next((s for s in cands if _is_sphere(s)), None)
    want_par = kind == "parabola" or (kind == "auto" and par is not None)
    want_sph = kind == "sphere" or (kind == "auto" and sph is not None)
    parabola = _parabola_params(par) if want_par else None
    sphere = None
    if want_sph:
        sphere = (
            (np.asarray(sph.center, dtype=float).reshape(3), float(sph.radius)) if sph is not None else _THESIS_SPHERE
        )
    return parabola, sphere
