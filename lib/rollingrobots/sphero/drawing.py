"""A schematic of the Sphero drawn from the model's own data (Ohsawa Sec. 2, Figs. 2-4, lost in the
text extraction).

:func:`schematic` draws two views from a :class:`~rollingrobots.sphero.model.SpheroParameters`:

(a) the front view, in the vertical plane through the wheel axle (horizontal axis along
    (cos psi, sin psi, 0), vertical axis e_3): the shell of radius r, the plane of the wheel
    contact points at depth h, the two wheels of radius rho edge-on at +-w, their contact points
    y_w^(1), y_w^(2) of Sec. 2.3, the body-frame origin at the centre;
(b) the top view in the spatial frame (x_1, x_2): the shell's outline, the unit at heading psi
    measured from the x_1-axis, the rolling direction e_psi = (-sin psi, cos psi, 0) and the
    wheel numbering of Fig. 3.

Nothing is typed in: every length is a field of the parameters, so a parameter set whose contact
points lie off the shell (|y_w| = sqrt(w^2 + h^2) != r, as for the caption of Fig. 5) shows it.
"""

from __future__ import annotations

import numpy as np

from rollingrobots.sphero.model import SpheroParameters

__all__ = ["schematic"]


def schematic(params: SpheroParameters, psi: float = np.pi / 6):
    """Front and top views of the Sphero with its wheels and frames; returns a matplotlib Figure."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, FancyArrowPatch, Rectangle

    if not np.isfinite(psi):
        raise ValueError(f"psi = {psi} is not finite (valid range: any real angle)")
    r, rho, h, w = params.r, params.rho, params.h, params.w
    fig = Figure(figsize=(11, 5), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    lim = 1.25 * max(r, np.hypot(w, h) + rho)

    # (a) front view in the plane of the axle
    ax1.add_patch(Circle((0, 0), r, fill=False, lw=2, label=f"shell, r = {r:g}"))
    ax1.plot([-lim, lim], [-r, -r], color="0.4", lw=1)
    ax1.text(lim * 0.95, -r - 0.06 * lim, "ground $x_3 = 0$", ha="right", va="top", fontsize=8)
    ax1.plot([-w, w], [-h, -h], "k:", lw=1)
    for i, s in ((1, 1.0), (2, -1.0)):
        ax1.add_patch(Rectangle((s * w - 0.04 * lim, -h), 0.08 * lim, 2 * rho, color="C1", alpha=0.7,
                                label=rf"wheels, $\rho$ = {rho:g}" if i == 1 else None))
        ax1.plot(s * w, -h, "o", color="C3", ms=6, label=r"contact points $\mathbf{y}_w^{(i)}$" if i == 1 else None)
        ax1.annotate(f"wheel {i}", (s * w, -h + 2 * rho), xytext=(0, 6), textcoords="offset points",
                     ha="center", fontsize=8)
    ax1.add_patch(Rectangle((-w, -h + 2 * rho), 2 * w, 0.05 * lim, color="0.6", label="unit (platform)"))
    ax1.annotate("", xy=(w, -h - 0.08 * lim), xytext=(0, -h - 0.08 * lim), arrowprops=dict(arrowstyle="<->"))
    ax1.text(w / 2, -h - 0.1 * lim, f"w = {w:g}", ha="center", va="top", fontsize=8)
    ax1.annotate("", xy=(-w - 0.08 * lim, -h), xytext=(-w - 0.08 * lim, 0), arrowprops=dict(arrowstyle="<->"))
    ax1.text(-w - 0.1 * lim, -h / 2, f"h = {h:g}", ha="right", va="center", fontsize=8)
    ax1.add_patch(FancyArrowPatch((0, 0), (0.5 * r, 0), arrowstyle="->", mutation_scale=12, color="C0"))
    ax1.add_patch(FancyArrowPatch((0, 0), (0, 0.5 * r), arrowstyle="->", mutation_scale=12, color="C0"))
    ax1.text(0.5 * r, 0.03 * lim, r"$(\cos\psi, \sin\psi, 0)$", color="C0", fontsize=8)
    ax1.text(0.02 * lim, 0.5 * r, r"$\mathbf{e}_3$", color="C0", fontsize=9)
    ax1.set_xlim(-lim, lim)
    ax1.set_ylim(-lim, lim)
    ax1.set_aspect("equal")
    ax1.set_xlabel(r"along the axle, $(\cos\psi, \sin\psi, 0)$ (nondimensional, units of $r$)")
    ax1.set_ylabel(r"vertical $\mathbf{e}_3$ from the centre (nondimensional)")
    ax1.set_title("(a) front view: shell, wheels, contact points")
    ax1.legend(loc="upper left", fontsize=7)

    # (b) top view in the spatial frame
    ax2.add_patch(Circle((0, 0), r, fill=False, lw=2))
    axle = np.array([np.cos(psi), np.sin(psi)])
    e_psi = np.array([-np.sin(psi), np.cos(psi)])
    for i, s in ((1, 1.0), (2, -1.0)):
        c0 = s * w * axle
        ax2.plot(*np.array([c0 - rho * e_psi, c0 + rho * e_psi]).T, color="C1", lw=5, alpha=0.7)
        ax2.annotate(f"wheel {i}", c0, xytext=(8 * s, -10), textcoords="offset points", fontsize=8)
    ax2.plot(*np.array([-w * axle, w * axle]).T, color="0.5", lw=1)
    for vec, lab, col in ((np.array([1.0, 0]), "$x_1$", "k"), (np.array([0, 1.0]), "$x_2$", "k"),
                          (0.6 * r * e_psi, r"$\mathbf{e}_\psi$", "C2")):
        ax2.add_patch(FancyArrowPatch((0, 0), tuple(vec * (1.1 * r if col == "k" else 1)), arrowstyle="->",
                                      mutation_scale=12, color=col))
        ax2.text(*(vec * (1.15 * r if col == "k" else 1.1)), lab, color=col, fontsize=9)
    arc = np.linspace(0, psi, 30)
    ax2.plot(0.35 * r * np.cos(arc), 0.35 * r * np.sin(arc), "C0")
    ax2.text(0.4 * r * np.cos(psi / 2), 0.4 * r * np.sin(psi / 2), r"$\psi$", color="C0")
    ax2.set_xlim(-lim, lim)
    ax2.set_ylim(-lim, lim)
    ax2.set_aspect("equal")
    ax2.set_xlabel("$x_1$ (spatial frame, nondimensional)")
    ax2.set_ylabel("$x_2$ (spatial frame, nondimensional)")
    ax2.set_title(rf"(b) top view, unit at heading $\psi$ = {np.degrees(psi):.0f}$^\circ$")
    return fig
