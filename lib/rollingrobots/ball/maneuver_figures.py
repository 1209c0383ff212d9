"""Panels that the maneuver figures of the disk (Putkaradze & Rogers Fig. 3.1's path, (3.18)) and of
the ball (Fig. 3.3, (3.65)) share: the masses' angles, the controls and the normal force."""

from __future__ import annotations


def masses_controls_normal_force(a2, a3, a4, s, robot, n: int, control_is_pi: bool = False):
    """Panels (b)-(d) shared by the maneuver figures: mass angles, controls, normal force N/(Mg)."""
    t, Y = s["t"], s["y"]
    for i in range(n):
        a2.plot(t, Y[i], label=rf"$\theta_{i + 1}$")
        label = rf"$\ddot\theta_{i + 1} = \pi_{i + 1}$" if control_is_pi else rf"$\ddot\theta_{i + 1}$"
        a3.plot(t, s["u"][i], label=label)
    a2.set_title(r"(b) control masses $\theta_i(t)$")
    a3.set_title(r"(c) controls $\ddot\theta_i(t)$")
    a2.set_ylabel(r"$\theta_i$ (rad)")
    a3.set_ylabel(r"$\ddot\theta_i$ (rad, units of $g/r$)")
    for ax in (a2, a3):
        ax.set_xlabel(r"$t$ (nondimensional, units of $\sqrt{r/g}$)")
        ax.legend(fontsize=8)
    a4.plot(t, s["normal_force"] / (robot.M * robot.g))
    a4.axhline(0, color="k", lw=0.5)
    a4.set_xlabel(r"$t$ (nondimensional, units of $\sqrt{r/g}$)")
    a4.set_ylabel(r"$N/(Mg)$ (ratio)")
    a4.set_title(r"(d) normal force $N/(Mg)$")
