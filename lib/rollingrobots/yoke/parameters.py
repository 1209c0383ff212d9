"""The yoke-pendulum robot's parameter values (Fiori, seed 002): Sec. 5.2's and the audit's.

A model-floor module: the results glue (:mod:`rollingrobots.yoke.results`,
:mod:`rollingrobots.yoke.optimal_results`), the model (:mod:`rollingrobots.yoke.optimal`), the
tests and the chapters import the values from here, so no model module imports the results.

- :data:`SEC52`: the masses and sizes of Fiori Sec. 5.2 (r = 0.3 m, m_S = 2 kg; yoke b = 0.2 m,
  h = 0.5 m, single rods m_b = 2 kg, m_h = 5 kg; pendulum l = 0.2 m, m_P = 1 kg), read from
  ``data/fiori_simulations.json`` (its ``parameters``, where the simulations of Sec. 5.3 read
  them) without ``g``: the paper's g = 9.81 m/s^2 is the default of
  :class:`~rollingrobots.yoke.lagrangian.YokeParameters`, and a setting may override it.
- :data:`AUDIT_PARAMETERS`: the generic positive values of the audit of the Lagrangian
  (Secs. 2.2-2.7): the identities checked there hold for any values, so these are not the paper's
  (any positive ones with l <= r would do; these are of the robot's order).
"""

from __future__ import annotations

from rollingrobots import paths
from rollingrobots.yoke import lagrangian as Lg

__all__ = ["SEC52", "AUDIT_PARAMETERS", "sec52_parameters"]

#: Fiori Sec. 5.2's masses [kg] and lengths [m], in the order of ``YokeParameters.ORDER``
#: without ``g`` (``data/fiori_simulations.json``, read once at import).
SEC52 = {k: float(v) for k, v in paths.load_json("fiori_simulations.json")["parameters"].items()
         if k != "g"}

#: The Lagrangian audit's generic values (any positive ones with l <= r would do).
AUDIT_PARAMETERS = dict(m_S=1.0, r=0.3, m_b=0.1, b=0.4, m_h=0.15, h=0.35, m_P=2.0, l=0.25)


def sec52_parameters(params: dict) -> Lg.YokeParameters:
    """Sec. 5.2's parameters with ``params`` overriding (``g`` included); an unknown name or an
    invalid value raises ``ValueError`` naming it.

    >>> sec52_parameters({"m_P": 2.0}).m_P, sec52_parameters({}).g
    (2.0, 9.81)
    """
    unknown = set(params) - set(SEC52) - {"g"}
    if unknown:
        raise ValueError(f"unknown parameter(s) {sorted(unknown)}; "
                         f"valid: {', '.join([*SEC52, 'g'])}")
    return Lg.YokeParameters(**{**SEC52, **{k: float(v) for k, v in params.items()}})
