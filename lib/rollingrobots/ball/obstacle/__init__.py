"""The ball's obstacle problem: Fig. 3.3 of Putkaradze & Rogers (the TPBVP (3.65) with the obstacle
term (3.45) of (3.46) or (3.47)) and the book's continuations of it in the obstacle.

- :mod:`~rollingrobots.ball.obstacle.sides`: the obstacle moved, which side the path takes, where a side ends.
- :mod:`~rollingrobots.ball.obstacle.branches`: (3.65) as a family in the obstacle's offset s, traced through its folds.
- :mod:`~rollingrobots.ball.obstacle.branches_cache`: the stored traces of ``pr-obstacle-branches`` and their re-run.
- :mod:`~rollingrobots.ball.obstacle.cold_start`: the direct method from a cold start on each side.
- :mod:`~rollingrobots.ball.obstacle.course`: a course of three sigmoid obstacles (3.46) on Fig. 3.3's maneuver.
- :mod:`~rollingrobots.ball.obstacle.cost_map`: the cost map over the obstacle centre, from a stored sweep.
- :mod:`~rollingrobots.ball.obstacle.map_edges`: where a side of the cost map ends, traced along the grid's edges.
- :mod:`~rollingrobots.ball.obstacle.figures`: the figures of the three results below.
- :mod:`~rollingrobots.ball.obstacle.results`: ``pr-fig3.3``, ``pr-obstacle-course``, ``pr-obstacle-branches``.
- :mod:`~rollingrobots.ball.obstacle.entries`: their registry entries, criteria and ``--set`` settings.
"""
