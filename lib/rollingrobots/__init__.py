"""rollingrobots: the companion library of the rolling-robot book.

Shared parts: :mod:`rollingrobots.so3` (SO(3), quaternions), :mod:`rollingrobots.symbolic`
(SymPy helpers), :mod:`rollingrobots.codegen` (SymPy -> NumPy generator),
:mod:`rollingrobots.registry` (reproducible results).  One package per model:
:mod:`rollingrobots.sphero` (Ohsawa's kinematic Sphero model).
"""

__version__ = "0.1.0"
