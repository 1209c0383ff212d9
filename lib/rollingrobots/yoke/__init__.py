"""Fiori's yoke-pendulum spherical robot on SO(3) x SO(3) x SO(3) (seed 002)."""
