"""A rail made by a constructor carries the constructor's name (``CurveRail.name``, a public field),
beside its description.  (Mutation testing: a dropped name, falling back to 'curve', went unseen.)"""

from rollingrobots.ball.rails import ellipse, figure_eight


def test_constructed_rails_carry_their_names():
    e = ellipse([0.1, 0.0, -0.1], 0.6, 0.3, [1, 0, 0], [0, 0, 1])
    f = figure_eight([0.0, 0.05, 0.0], 0.5, 0.4, [0, 1, 0], [0, 0, 1])
    assert (e.name, e.description["type"]) == ("ellipse", "ellipse")
    assert (f.name, f.description["type"]) == ("figure_eight", "figure_eight")
