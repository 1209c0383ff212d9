"""A schematic drawing of the yoke-pendulum robot from the model's own data (Fiori Sec. 2.2-2.3).

The paper's Fig. 1 is lost in the text extraction; this draws the robot from
:class:`~rollingrobots.yoke.lagrangian.YokeParameters`: the shell (radius r), the yoke -- a
rectangular frame of two rods of length b along y at x = +-h/2 and two of length h along x at
y = +-b/2 (the arrangement the printed j_xx, j_yy imply), spinning about the shell's x axis -- and
the pendulum (a rod of length l hanging from the centre along -z, swinging about the yoke's y axis),
at the joint angles theta_Y, theta_P, with the frames' axes and the contact point.
"""

from __future__ import annotations

import numpy as np

from rollingrobots.yoke.lagrangian import YokeParameters, rot_x, rot_y

__all__ = ["schematic"]


def schematic(p: YokeParameters, theta_Y: float = 0.35, theta_P: float = 0.6):
    """Two views (3-D and the shell's y-z plane) of the robot at rest on the plane; a Figure."""
    from matplotlib.figure import Figure

    RY, RP = rot_x(theta_Y), rot_y(theta_P)
    c = np.array([0.0, 0.0, p.r])                 # the centre, shell frame = inertial (R_S = I)
    s = np.linspace(0, 2 * np.pi, 120)
    frame = np.array([[p.h / 2, p.b / 2, 0], [-p.h / 2, p.b / 2, 0], [-p.h / 2, -p.b / 2, 0],
                      [p.h / 2, -p.b / 2, 0], [p.h / 2, p.b / 2, 0]])
    yoke = c + frame @ RY.T
    tip = c + RY @ RP @ np.array([0.0, 0.0, -p.l])
    fig = Figure(figsize=(10, 4.6), layout="constrained")
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    for circ in (np.stack([np.cos(s), np.sin(s), 0 * s], -1), np.stack([np.cos(s), 0 * s, np.sin(s)], -1),
                 np.stack([0 * s, np.cos(s), np.sin(s)], -1)):
        pts = c + p.r * circ
        ax.plot(*pts.T, color="0.7", lw=0.8)
    ax.plot(*yoke.T, color="C0", lw=2.5, label=f"yoke: rods b = {p.b} m (along y), h = {p.h} m (along x)")
    ax.plot(*np.c_[c, tip], color="C3", lw=3, label=f"pendulum: rod l = {p.l} m")
    ax.scatter(*tip, color="C3", s=20)
    ax.scatter(0, 0, 0, color="k", s=20, label="contact point C")
    for k, (col, name) in enumerate(zip(("tab:red", "tab:green", "tab:blue"), "xyz")):
        e = np.eye(3)[k] * 1.3 * p.r
        ax.quiver(*c, *e, color=col, lw=1, arrow_length_ratio=0.08)
        ax.text(*(c + 1.05 * e), f"${name}_S$", color=col)
    L = 1.4 * p.r
    xx, yy = np.meshgrid([-L, L], [-L, L])
    ax.plot_surface(xx, yy, 0 * xx, color="0.9", alpha=0.4)
    ax.set_xlim(-L, L)
    ax.set_ylim(-L, L)
    ax.set_zlim(0, 2 * L)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(rf"shell r = {p.r} m, $\theta_Y$ = {theta_Y} rad, $\theta_P$ = {theta_P} rad")
    ax.legend(fontsize=7, loc="upper left")
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.plot(p.r * np.cos(s), p.r + p.r * np.sin(s), color="0.6", lw=1, label="shell")
    ax2.plot(yoke[:, 1], yoke[:, 2], color="C0", lw=2.5, label=r"yoke (turned by $\theta_Y$ about $x_S$)")
    ax2.plot([c[1], tip[1]], [c[2], tip[2]], color="C3", lw=3, label="pendulum (projected)")
    ax2.axhline(0, color="k", lw=0.8)
    ax2.plot(0, 0, "ko", ms=4)
    ax2.annotate("C", (0, 0), (0.01, 0.015))
    ax2.set_aspect("equal")
    ax2.set_xlabel("y [m]")
    ax2.set_ylabel("z [m]")
    ax2.set_title("seen along the shell's x axis (the yoke's joint axis)")
    ax2.legend(fontsize=7, loc="upper right")
    return fig
