"""An animation of the yoke-pendulum robot: the shell's great circles, the yoke frame, the pendulum."""

from __future__ import annotations

import numpy as np

__all__ = ["animate_robot"]


def animate_robot(sim: dict, p, n_frames: int = 40):
    """``sim`` with t, q, R_S, R_Y, R_P (as ``yoke.simulations.run`` returns); a ``FuncAnimation``."""
    from matplotlib.animation import FuncAnimation
    from matplotlib.figure import Figure

    # fixed margins, no layout engine: with one, every frame's savefig draws the figure twice
    # (once to lay it out), and the one 3-D axes never moves
    fig = Figure(figsize=(5, 5), dpi=72)
    fig.subplots_adjust(left=0.02, right=0.93, bottom=0.06, top=0.95)
    ax = fig.add_subplot(projection="3d")
    idx = np.linspace(0, len(sim["t"]) - 1, n_frames).astype(int)
    s = np.linspace(0, 2 * np.pi, 60)
    circles = [np.stack([np.cos(s), np.sin(s), 0 * s], -1), np.stack([np.cos(s), 0 * s, np.sin(s)], -1),
               np.stack([0 * s, np.cos(s), np.sin(s)], -1)]
    corners = np.array([[p.h / 2, p.b / 2, 0], [-p.h / 2, p.b / 2, 0], [-p.h / 2, -p.b / 2, 0], [p.h / 2, -p.b / 2, 0],
                        [p.h / 2, p.b / 2, 0]])
    span = 1.6 * p.r

    # the artists are made once and moved at each frame (not ax.cla() and drawn anew: clearing
    # made the 3-D axes build its ticks, panes and labels again for every frame, most of a
    # frame's time); drawn in the same order with the same styles, the frames are the same
    # pixels (tests/test_fiori_optimal.py compares them with the clearing version's)
    rims = [ax.plot([], [], [], color="0.65", lw=0.8)[0] for _ in circles]
    yoke, = ax.plot([], [], [], color="C0", lw=2)
    rod, = ax.plot([], [], [], color="C3", lw=3)
    bob = ax.scatter([0.0], [0.0], [0.0], color="C3", s=25)
    path, = ax.plot([], [], [], "k", lw=1)

    def draw(k):
        j = idx[k]
        c = np.asarray(sim["q"][j], float)
        RS, RSY = sim["R_S"][j], sim["R_S"][j] @ sim["R_Y"][j]
        for rim, circ in zip(rims, circles):
            pts = c + p.r * circ @ RS.T
            rim.set_data_3d(pts[:, 0], pts[:, 1], pts[:, 2])
        yk = c + corners @ RSY.T
        yoke.set_data_3d(yk[:, 0], yk[:, 1], yk[:, 2])
        tip = c + RSY @ sim["R_P"][j] @ np.array([0.0, 0.0, -p.l])
        rod.set_data_3d([c[0], tip[0]], [c[1], tip[1]], [c[2], tip[2]])
        bob._offsets3d = ([tip[0]], [tip[1]], [tip[2]])
        trail = np.asarray(sim["q"][: j + 1])
        trail = trail[np.all(np.abs(trail[:, :2] - c[:2]) <= span, axis=1)]
        path.set_data_3d(trail[:, 0], trail[:, 1], 0 * trail[:, 0])
        ax.set_xlim(c[0] - span, c[0] + span)
        ax.set_ylim(c[1] - span, c[1] + span)
        ax.set_zlim(0, 2 * span)
        ax.set_box_aspect((1, 1, 1))
        ax.set_title(f"t = {sim['t'][j]:.1f} s")
        return []

    return FuncAnimation(fig, draw, frames=n_frames, interval=150, blit=False)
