"""A schematic drawing of the ball with its rails and masses, from the model's own data.

The paper's Figs. 1.3 and 2.1 are lost in the text extraction; this draws the same picture from a
:class:`~rollingrobots.ball.parameters.BallParameters`: the shell (radius r), each rail
zeta_i(theta) sampled over a period, the masses m_i at given theta_i (marker area proportional to
the mass), the static centre of mass zeta_0, the geometric centre GC, the contact point CP at
-r Gamma (Gamma = e3 in the drawn reference orientation Lambda = identity) and the body axes E_k.
Lengths are in units of the parameter set (nondimensional for the book's sets, r = 1).

>>> import matplotlib; matplotlib.use("Agg")
>>> from rollingrobots.ball.parameters import BallParameters
>>> fig = ball_schematic(BallParameters.from_json("pr_ball_three_rails.json"))
>>> len(fig.axes)
2
"""

from __future__ import annotations

import numpy as np

from rollingrobots.ball.parameters import BallParameters

__all__ = ["ball_schematic"]

_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink")


def ball_schematic(p: BallParameters, theta=None, *, title: str | None = None):
    """Matplotlib Figure: a 3-D view and the E1-E3 side view of the ball ``p``.

    ``theta``: the rail parameters at which the masses are drawn (default: all zero).
    """
    from matplotlib.figure import Figure

    theta = np.zeros(p.n) if theta is None else np.asarray(theta, float)
    if theta.shape != (p.n,):
        raise ValueError(f"theta has shape {theta.shape}; the ball has n = {p.n} masses (valid: shape ({p.n},))")
    fig = Figure(figsize=(11, 5.2), layout="constrained")
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    s = np.linspace(0, 2 * np.pi, 200)
    r = p.r
    # the shell: three great circles in the body frame
    for a, b in ((0, 1), (1, 2), (0, 2)):
        c = np.zeros((3, s.size))
        c[a], c[b] = r * np.cos(s), r * np.sin(s)
        ax3.plot(*c, color="0.75", lw=0.8)
    ax2.plot(r * np.cos(s), r * np.sin(s), color="0.6", lw=1.0, label=f"shell, r = {r:g}")
    m_scale = 160.0 / max(p.masses)
    for i, rail in enumerate(p.rails):
        col = _COLOURS[i % len(_COLOURS)]
        z = rail.zeta(np.linspace(0, 2 * np.pi, 200))
        zi = rail.zeta(theta[i])
        ax3.plot(z[:, 0], z[:, 1], z[:, 2], color=col, lw=1.5)
        ax3.scatter(*zi, s=m_scale * p.masses[i], color=col, depthshade=False)
        ax2.plot(z[:, 0], z[:, 2], color=col, lw=1.5, label=rf"rail $\zeta_{i + 1}$")
        ax2.scatter(zi[0], zi[2], s=m_scale * p.masses[i], color=col, zorder=3,
                    label=rf"$m_{i + 1} = {p.masses[i]:.3g}$ at $\theta_{i + 1} = {theta[i]:.2f}$")
    z0 = np.asarray(p.zeta0)
    ax3.scatter(*z0, marker="X", s=80, color="k", depthshade=False)
    ax3.scatter(0, 0, 0, marker="+", s=80, color="k", depthshade=False)
    ax3.scatter(0, 0, -r, marker="^", s=60, color="r", depthshade=False)
    ax2.scatter(z0[0], z0[2], marker="X", s=80, color="k", zorder=4,
                label=rf"$m_0 = {p.m0:g}$: centre of mass $\zeta_0$")
    ax2.scatter(0, 0, marker="+", s=80, color="k", zorder=4, label="geometric centre GC")
    ax2.scatter(0, -r, marker="^", s=60, color="r", zorder=4, label=r"contact point CP $= -r\Gamma$")
    ax2.axhline(-r, color="k", lw=0.6)
    for k, name in enumerate(("E_1", "E_2", "E_3")):
        e = np.zeros(3)
        e[k] = 0.45 * r
        ax3.quiver(0, 0, 0, *e, color="k", lw=1.0, arrow_length_ratio=0.15)
        ax3.text(*(1.15 * e), f"${name}$")
    ax2.annotate("", xy=(0.45 * r, 0), xytext=(0, 0), arrowprops=dict(arrowstyle="->"))
    ax2.annotate("", xy=(0, 0.45 * r), xytext=(0, 0), arrowprops=dict(arrowstyle="->"))
    ax2.text(0.47 * r, 0.02 * r, "$E_1$")
    ax2.text(0.02 * r, 0.47 * r, "$E_3$")
    ax3.set_box_aspect((1, 1, 1))
    lim = (-1.05 * r, 1.05 * r)
    ax3.set(xlim=lim, ylim=lim, zlim=lim)
    ax3.set_xlabel(r"$E_1$ (nondimensional)")
    ax3.set_ylabel(r"$E_2$")
    ax3.set_zlabel(r"$E_3$")
    ax3.set_title("(a) body frame, 3-D view")
    ax2.set_aspect("equal")
    ax2.set_xlabel(r"$E_1$ (nondimensional, units of $r$)")
    ax2.set_ylabel(r"$E_3$ (nondimensional)")
    ax2.set_title(r"(b) side view: projection on the $E_1$-$E_3$ plane")
    ax2.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=8, markerscale=0.6)
    if title:
        fig.suptitle(title)
    return fig
