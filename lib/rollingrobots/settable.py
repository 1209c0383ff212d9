"""What ``--set NAME=VALUE`` may change, for every registry id: names, valid ranges, defaults.

One contract for every id of :mod:`rollingrobots.registry`:

* an id that depends on a model accepts that model's parameters (and the reproduction uses them);
  a few ids take settings of their own (a loop size, an integrator switch);
* an id whose result is symbolic (true for every parameter value: ``ohsawa-integrability``,
  ``fiori-inertia``) or that depends on no model (the desired paths, the obstacle potentials)
  takes none;
* an unknown name raises :class:`UnknownSetting` (a ``ValueError``) listing the valid names
  with their ranges and defaults; a value outside its range raises ``ValueError`` naming the
  value and the range.  The models' own constructors check the relations between parameters
  (a rail inside the ball, the pendulum shorter than the shell radius).

The defaults are read from where the reproductions read them (the data files, the run
function's signature), so the listing cannot drift from what runs.

>>> [s.name for s in settings_for("ohsawa-fig5")]
['r', 'rho', 'h', 'w', 'I_s', 'J', 'alpha', 'beta']
>>> validate("ohsawa-kinematics", {"rho": 0.25})
{'rho': 0.25}
>>> validate("fiori-inertia", {"zz": 1.0})  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
rollingrobots.settable.UnknownSetting: unknown parameter(s) ['zz'] for fiori-inertia...
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass

__all__ = ["Setting", "UnknownSetting", "settings_for", "validate", "describe", "NO_SETTINGS"]


class UnknownSetting(ValueError):
    """A ``--set`` name that the id does not take."""


@dataclass(frozen=True)
class Setting:
    """One settable name: ``low``/``high`` bound it (``low_inclusive``: >= instead of >);
    ``kind`` is ``real``, ``int``, ``flag`` (0 or 1) or ``choice`` (one of the strings ``choices``,
    e.g. ``pairing = physical or trace``).

    >>> Setting("pairing", "physical", "torque pairing", kind="choice",
    ...         choices=("physical", "trace")).check("trace")
    'trace'
    >>> Setting("pairing", "physical", "torque pairing", kind="choice",
    ...         choices=("physical", "trace")).check("phys")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: parameter pairing = 'phys' is out of range (valid range: pairing = ...)
    """

    name: str
    default: float | int | None
    meaning: str
    low: float | None = None
    low_inclusive: bool = False
    high: float | None = None
    kind: str = "real"
    choices: tuple[str, ...] = ()

    @property
    def range(self) -> str:
        if self.kind == "choice":
            return f"{self.name} = " + " or ".join(self.choices)
        if self.kind == "flag":
            return f"{self.name} = 0 or 1"
        parts = []
        if self.low is not None:
            parts.append(f"{self.name} {'>=' if self.low_inclusive else '>'} {self.low:g}")
        if self.high is not None:
            parts.append(f"{self.name} < {self.high:g}")
        text = " and ".join(parts) if parts else f"{self.name} finite"
        return f"integer {text}" if self.kind == "int" else text

    def check(self, value) -> float | int:
        """``value`` converted to the setting's kind; ``ValueError`` naming it and the range if invalid."""
        bad = ValueError(f"parameter {self.name} = {value!r} is out of range (valid range: {self.range})")
        if self.kind == "choice":
            if str(value) not in self.choices:
                raise bad
            return str(value)
        if isinstance(value, str):
            try:
                value = float(value)
            except ValueError:
                raise ValueError(f"parameter {self.name} = {value!r} must be a number "
                                 f"(valid range: {self.range})") from None
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise bad from None
        if not math.isfinite(v):
            raise bad
        if self.kind in ("int", "flag"):
            if v != int(v) or (self.kind == "flag" and v not in (0, 1)):
                raise bad
            v = int(v)
        if self.low is not None and (v < self.low or (v == self.low and not self.low_inclusive)):
            raise bad
        if self.high is not None and v >= self.high:
            raise bad
        return v


def _positive(name, default, meaning, inclusive=False):
    return Setting(name, default, meaning, low=0.0, low_inclusive=inclusive)


# --- the models' parameters ---------------------------------------------------------------

_SPHERO_MEANING = {"r": "sphere radius", "rho": "wheel radius",
                   "h": "centre to the plane of the wheel contacts", "w": "half the track width",
                   "I_s": "moment of inertia of the shell", "J": "moment of inertia of the unit"}


def _sphero() -> list[Setting]:
    """Ohsawa Sec. 2, the Fig. 5 caption's values (``data/ohsawa_parameters.json``)."""
    from rollingrobots import paths

    raw = paths.load_json("ohsawa_parameters.json")
    return [_positive(k, raw[k], m, inclusive=(k == "J")) for k, m in _SPHERO_MEANING.items()]


def _ball(data_file: str, prefix: str = "") -> list[Setting]:
    """Putkaradze & Rogers Sec. 2.1: the scalars, the principal moments d1..d3 and the masses m1..mn.
    The rails and zeta0 (vectors) stay as the data file has them."""
    from rollingrobots import paths

    raw = paths.load_json(data_file)
    out = [_positive(prefix + "r", raw["r"], "radius"),
           _positive(prefix + "g", raw["g"], "gravity", inclusive=True),
           _positive(prefix + "m0", raw["m0"], "mass of the shell and static structure")]
    out += [_positive(f"{prefix}d{i + 1}", d, f"principal moment {i + 1} of m0") for i, d in enumerate(raw["d"])]
    out += [_positive(f"{prefix}m{i + 1}", m, f"moving mass {i + 1}") for i, m in enumerate(raw["masses"])]
    return out


def _ball_overrides(flat: dict, data_file: str, prefix: str = "") -> dict:
    """Flat names (d2, m1, ...) -> the keyword overrides of ``BallParameters.replace``."""
    from rollingrobots import paths

    raw = paths.load_json(data_file)
    out: dict = {}
    for name, v in flat.items():
        key = name[len(prefix):]
        if key in ("r", "g", "m0"):
            out[key] = v
        elif key[0] == "d":
            out.setdefault("d", list(raw["d"]))[int(key[1:]) - 1] = v
        else:
            out.setdefault("masses", list(raw["masses"]))[int(key[1:]) - 1] = v
    return out


_YOKE_MEANING = {"m_S": "shell mass", "r": "shell radius", "m_b": "yoke rod mass (length b)", "b": "yoke rod length",
                 "m_h": "yoke rod mass (length h)", "h": "yoke rod length", "m_P": "pendulum mass",
                 "l": "pendulum length (l <= r)", "g": "gravity"}


def _yoke(which: str) -> list[Setting]:
    """Fiori Sec. 2.3: Sec. 5.2's values (``sec52``) or the Lagrangian audit's generic ones (``audit``)."""
    if which == "sec52":
        from rollingrobots import paths

        values = paths.load_json("fiori_simulations.json")["parameters"]
    else:
        from rollingrobots.yoke.results import AUDIT_PARAMETERS

        values = {**AUDIT_PARAMETERS, "g": 9.81}
    return [_positive(k, values.get(k, 9.81), _YOKE_MEANING[k], inclusive=(k == "g")) for k in _YOKE_MEANING]


def _disk_maneuver() -> list[Setting]:
    """The scalar settings of ``data/pr_disk_tracking.json`` (Putkaradze & Rogers Sec. 3.1)."""
    from rollingrobots import paths

    raw = paths.load_json("pr_disk_tracking.json")
    spec = {"a": ("initial time", None, False), "b": ("final time (b > a)", None, False),
            "z_a": ("initial GC position", None, False), "z_b": ("final GC position", None, False),
            "a_e": ("start of the desired path", None, False), "b_e": ("end of the desired path", None, False),
            "eps": ("smoothing of the desired path", 0.0, False), "phi_a": ("initial disk angle", None, False),
            "alpha_start": ("tracking weight where continuation starts", 0.0, False),
            "alpha": ("tracking weight", 0.0, False), "beta": ("final-state weight", 0.0, True),
            "delta": ("mass-velocity weight", 0.0, True)}
    out = [Setting(k, raw[k], m, low=lo, low_inclusive=inc) for k, (m, lo, inc) in spec.items()]
    out.append(Setting("direct_intervals", raw["direct_intervals"], "collocation intervals of the direct method",
                       low=10, low_inclusive=True, kind="int"))
    out.append(Setting("bvp_tol", raw["bvp_tol"], "tolerance of the indirect (BVP) solve", low=0.0, high=1e-2))
    return out


def _gait() -> list[Setting]:
    """ohsawa-optimal-gait: the steering target (entries of R_target, x_target, T) and the multistart.
    Whether R11..R33 form a rotation is checked by the run function (a relation, like the models')."""
    from rollingrobots.sphero import gait_results as gr

    d = gr.steering_defaults()
    out = [Setting("T_steering", gr.T_STEERING, "horizon of the steering target", low=0.0)]
    out += [Setting(n, d[n], f"steering target R_target[{n[1]},{n[2]}] (a rotation)") for n in gr.R_NAMES]
    out += [Setting(n, d[n], f"steering target x_target[{n[1]}]") for n in ("x1", "x2")]
    out += [Setting("n_starts", 0, "random starts of a fresh multistart (0: re-certify the stored ones)",
                    low=0, low_inclusive=True, kind="int"),
            Setting("seed", 0, "seed of the multistart", low=0, low_inclusive=True, kind="int")]
    return out


def _obstacle(data_file: str) -> list[Setting]:
    """The obstacle's centre, radius and height (``obstacle_x``, ``obstacle_y``, ``obstacle_radius``,
    ``obstacle_height``), defaults from the sigmoid obstacle of ``data_file``.  The centre stays in
    the square the maneuver crosses, widened by one unit; the radius below 1 (the course is about
    1.4 long)."""
    from rollingrobots import paths

    ob = paths.load_json(data_file)["obstacles"]["tanh"][0]
    return [Setting("obstacle_x", ob["center"][0], "obstacle centre, first coordinate (radii)", low=-1.0,
                    low_inclusive=True, high=2.0),
            Setting("obstacle_y", ob["center"][1], "obstacle centre, second coordinate (radii)", low=-1.0,
                    low_inclusive=True, high=2.0),
            Setting("obstacle_radius", ob["radius"], "obstacle radius for the GC (radii)", low=0.0, high=1.0),
            Setting("obstacle_height", ob["height"], "obstacle height h of (3.46)", low=0.0)]


def _fiori_optimal() -> list[Setting]:
    """The maneuver of ``fiori-optimal`` (rollingrobots.yoke.optimal_results.DEFAULTS): the target
    (m), the horizon (s), the reading of Fiori (85), the motors' limit. A target out of reach in T is not refused here:
    the solver reports it (``reproduce`` exits 4 with IPOPT's status and residual)."""
    from rollingrobots.yoke.optimal_results import DEFAULTS

    return [Setting("target_x", DEFAULTS["target_x"], "target x of the contact point [m]", low=-1.0,
                    low_inclusive=True, high=1.0),
            Setting("target_y", DEFAULTS["target_y"], "target y of the contact point [m]", low=-1.0,
                    low_inclusive=True, high=1.0),
            Setting("T", DEFAULTS["T"], "horizon [s] (20 collocation intervals per second)", low=1.0,
                    low_inclusive=True, high=30.0),
            Setting("pairing", DEFAULTS["pairing"], "reading of (85): physical couples (N m) or the trace "
                    "pairing (torques and friction act doubled)", kind="choice", choices=("physical", "trace")),
            Setting("tau_max", DEFAULTS["tau_max"], "motor limit |tau_Y|, |tau_P| <= tau_max (N m when physical)",
                    low=0.0, high=100.0)]


#: ids that take no settings, and why (shown in the error and in ``reproduce ID --help``)
NO_SETTINGS = {
    "ohsawa-integrability": "symbolic: the result holds for every parameter value",
    "fiori-inertia": "symbolic: the result holds for every parameter value",
    "pr-fig3.1": "the paper's path data; it depends on no model",
    "pr-fig3.2": "the paper's path data; it depends on no model",
    "pr-obstacles": "the potentials' shape; it depends on no model",
}


def _fig33_obstacle() -> list[Setting]:
    """The obstacle of ``pr-fig3.3`` (``data/pr_ball_obstacles.json``; the same names, shared by every
    id with an obstacle), and the side of it the solution is followed on
    (:mod:`rollingrobots.ball.obstacle_sides`).  Lengths in radii (the model has r = 1)."""
    from rollingrobots import paths

    ob = paths.load_json("pr_ball_obstacles.json")["obstacles"]["tanh"][0]
    return [Setting("obstacle_x", ob["center"][0], "obstacle centre, first coordinate (radii)"),
            Setting("obstacle_y", ob["center"][1], "obstacle centre, second coordinate (radii)"),
            _positive("obstacle_radius", ob["radius"], "obstacle radius for the GC (radii), both functions"),
            _positive("obstacle_height", ob["height"], "height of the selected function's obstacle "
                                                       "(default 20 for (3.46); (3.47) keeps 1e6 unless set)"),
            Setting("side", "left", "the local optimum followed: left (the stored solution's side of the "
                                    "obstacle, seen from z_a) or right", kind="choice", choices=("left", "right")),
            Setting("checks", "full", "full (every check, both functions, figures) or indirect (the selected "
                                      "function's solution and its residual checks: a sweep's point)",
                    kind="choice", choices=("full", "indirect")),
            Setting("bvp_tol", paths.load_json("pr_ball_obstacles.json")["bvp_tol"],
                    "relative tolerance of solve_bvp (a looser one thins the stored mesh first)", low=0.0, high=1e-2),
            Setting("path_step", 0.0, "0: the obstacle moves from the side's reference in one straight segment; "
                                      "h > 0: first along v_1, then v_2, in steps of at most h (radii) through "
                                      "the nodes of a grid of spacing h, each node solved once per process",
                    low=0.0, low_inclusive=True, high=1.0)]


def _loop(name, meaning):
    return Setting(name, None, meaning, low=0.0)


def _flag(name, meaning):
    return Setting(name, 0, meaning, kind="flag")


def _pairing():
    """Fiori (85): the torques as physical couples, or as matrices under the trace pairing (twice as large)."""
    return Setting("pairing", "physical", "reading of the torques in (85): physical couples, or the trace "
                                          "pairing (friction and motor torques doubled)", kind="choice",
                   choices=("physical", "trace"))


def _spec(result_id: str) -> list[tuple[str, list[Setting]]]:
    """(how the settings reach the run function, the settings): ``flat`` passes them as keywords,
    ``ball:FILE`` converts them to ``BallParameters.replace`` keywords, ``robot:FILE`` does the
    same under the keyword ``robot``, ``disk.``/``ball.`` prefixes split two robots."""
    sph = lambda: [("flat", _sphero())]  # noqa: E731
    table = {
        "ohsawa-kinematics": sph, "ohsawa-curvature": sph, "ohsawa-thm4.1": sph, "ohsawa-thm6.1": sph,
        "ohsawa-ex6.3": sph,
        "ohsawa-fig5": lambda: [("flat", _sphero() + [_loop("alpha", "loop width (phi_1 side)"),
                                                       _loop("beta", "loop height (phi_2 side)")])],
        "ohsawa-fig6": lambda: [("flat", _sphero() + [_loop("alpha", "diamond loop (21): alpha"),
                                                       _loop("beta", "diamond loop (21): beta")])],
        "ohsawa-optimal-gait": lambda: [("flat", _sphero() + _gait())],
        "pr-ball-free": lambda: [("ball:pr_ball_three_rails.json", _ball("pr_ball_three_rails.json"))],
        "pr-disk-free": lambda: [("ball:pr_disk_two_rails.json", _ball("pr_disk_two_rails.json"))],
        "pr-disk-controlled": lambda: [("ball:pr_disk_two_rails.json", _ball("pr_disk_two_rails.json"))],
        "pr-ball-controlled": lambda: [("ball:pr_ball_three_rails.json", _ball("pr_ball_three_rails.json"))],
        "pr-appendixA": lambda: [("prefixed:disk:pr_disk_two_rails.json", _ball("pr_disk_two_rails.json", "disk.")),
                                 ("prefixed:ball:pr_ball_three_rails.json",
                                  _ball("pr_ball_three_rails.json", "ball."))],
        "pr-disk-tracking": lambda: [("robot:pr_disk_two_rails.json", _ball("pr_disk_two_rails.json")),
                                     ("flat", _disk_maneuver())],
        "pr-fig3.3": lambda: [("robot:pr_ball_three_rails.json", _ball("pr_ball_three_rails.json")),
                              ("flat", [_flag("relu4", "top-level keys for (3.47) instead of (3.46)"),
                                        _flag("from_scratch", "re-run the whole pipeline (any robot change "
                                                              "does so: the stored warm start is for the "
                                                              "default robot)")] + _fig33_obstacle())],
        "pr-obstacle-branches": lambda: [("robot:pr_ball_three_rails.json", _ball("pr_ball_three_rails.json")),
                                         ("flat", _obstacle("pr_ball_obstacles.json")
                                          + [_flag("from_scratch", "re-run the whole pipeline (Fig. 3.3 from "
                                                                   "nothing, then the traces; any obstacle or "
                                                                   "robot change does so)")])],
        "pr-obstacle-course": lambda: [("robot:pr_ball_three_rails.json", _ball("pr_ball_three_rails.json")),
                                       ("flat", [_flag("from_scratch", "re-run the whole pipeline (any robot "
                                                                       "change does so)")])],
        "fiori-lagrangian": lambda: [("flat", _yoke("audit"))],
        "fiori-eom": lambda: [("flat", _yoke("sec52"))],
        "fiori-lemma1": lambda: [("flat", _yoke("sec52"))],
        "fiori-equilibria": lambda: [("flat", _yoke("sec52"))],
        "fiori-integrator": lambda: [("flat", _yoke("sec52"))],
    }
    for sim in ("fiori-sim1", "fiori-sim2", "fiori-sim3"):
        table[sim] = lambda: [("flat", _yoke("sec52") + [_flag("rule111", "the paper's rule (111) as the main "
                                                                          "integrator instead of the adaptive RKMK"),
                                                          _pairing()])]
    table["fiori-optimal"] = lambda: [("flat", _yoke("sec52") + _fiori_optimal())]
    if result_id in NO_SETTINGS:
        return []
    if result_id not in table:
        raise KeyError(f"{result_id}: no --set declaration in rollingrobots.settable")
    return table[result_id]()


def _fill_defaults(result_id: str, settings: list[Setting]) -> list[Setting]:
    """Defaults left None come from the run function's signature (``alpha=7 pi`` of ``fig5``)."""
    from rollingrobots import registry

    run = registry.get(result_id).run
    if not run or all(s.default is not None for s in settings):
        return settings
    import importlib

    module, func = run.split(":")
    sig = inspect.signature(getattr(importlib.import_module(module), func))
    return [s if s.default is not None else Setting(**{**s.__dict__, "default": sig.parameters[s.name].default})
            for s in settings]


def settings_for(result_id: str) -> list[Setting]:
    """Every name ``--set`` accepts for ``result_id``, in display order."""
    return _fill_defaults(result_id, [s for _, group in _spec(result_id) for s in group])


def describe(result_id: str) -> str:
    """The settable names of ``result_id`` as an aligned table (name, valid range, default, meaning)."""
    settings = settings_for(result_id)
    if not settings:
        return f"{result_id} takes no --set settings ({NO_SETTINGS.get(result_id, '')})"
    rows = [(s.name, s.range, f"{s.default:.6g}" if isinstance(s.default, float) else str(s.default), s.meaning)
            for s in settings]
    w = [max(len(r[i]) for r in rows + [("name", "valid range", "default", "")]) for i in range(3)]
    head = f"  {'name':<{w[0]}}  {'valid range':<{w[1]}}  {'default':<{w[2]}}  meaning"
    return "\n".join([f"settable with --set NAME=VALUE for {result_id}:", head]
                     + [f"  {a:<{w[0]}}  {b:<{w[1]}}  {c:<{w[2]}}  {d}" for a, b, c, d in rows])


def validate(result_id: str, params: dict) -> dict:
    """``params`` checked against the id's settings and converted to the run function's keywords."""
    spec = _spec(result_id)
    known = {s.name: s for _, group in spec for s in group}
    unknown = sorted(set(params) - set(known))
    if unknown:
        if not known:
            raise UnknownSetting(f"unknown parameter(s) {unknown} for {result_id}; it takes no settings "
                                 f"({NO_SETTINGS[result_id]})")
        raise UnknownSetting(f"unknown parameter(s) {unknown} for {result_id}; valid names (range, default):\n"
                             + "\n".join(describe(result_id).splitlines()[1:]))
    checked = {k: known[k].check(v) for k, v in params.items()}
    kwargs: dict = {}
    for how, group in spec:
        mine = {s.name: checked[s.name] for s in group if s.name in checked}
        if not mine:
            continue
        if how == "flat":
            kwargs.update(mine)
        elif how.startswith("ball:"):
            kwargs.update(_ball_overrides(mine, how.split(":", 1)[1]))
        elif how.startswith("robot:"):
            kwargs["robot"] = _ball_overrides(mine, how.split(":", 1)[1])
        elif how.startswith("prefixed:"):
            _, key, data_file = how.split(":", 2)
            kwargs[key] = _ball_overrides(mine, data_file, prefix=key + ".")
    return kwargs
