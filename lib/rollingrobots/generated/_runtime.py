"""Input handling shared by the generated modules (NumPy only, hand-written).

>>> import numpy as np
>>> as_array([1, 2], "phi", (2,)).dtype
dtype('float64')
>>> as_array([1.0, 2.0, 3.0], "phi", (2,))
Traceback (most recent call last):
...
ValueError: phi must have shape (..., 2); got shape (3,)
"""

import numpy


def as_array(value, name, shape):
    """``value`` as an array whose trailing axes are ``shape``; integers become floats."""
    arr = numpy.asarray(value)
    if arr.dtype.kind not in "fciub":
        raise TypeError(f"{name} must be numeric, got dtype {arr.dtype}")
    if arr.dtype.kind in "iub":
        arr = arr.astype(float)
    k = len(shape)
    if arr.ndim < k or (k and tuple(arr.shape[-k:]) != tuple(shape)):
        want = "(...)" if not k else "(..., " + ", ".join(map(str, shape)) + ")"
        raise ValueError(f"{name} must have shape {want}; got shape {arr.shape}")
    return arr


def result_dtype(*arrays):
    """float64, or complex128 when any input is complex (complex-step derivatives)."""
    return numpy.result_type(*arrays, 1.0)


def batch_shape(*pairs):
    """Broadcast of the leading (batch) axes of ``(array, number of trailing axes)`` pairs."""
    shapes = [a.shape[: a.ndim - k] for a, k in pairs]
    try:
        return numpy.broadcast_shapes(*shapes)
    except ValueError as exc:
        raise ValueError(f"leading axes do not broadcast: {shapes}") from exc


def as_floats(value, name, shape):
    """``value`` (one point, trailing ``shape``, no batch axes) as a flat list of Python floats."""
    arr = numpy.asarray(value)
    if arr.dtype.kind not in "fiub":
        raise TypeError(f"{name} must be real (the _scalar functions take one real point), got dtype {arr.dtype}")
    if tuple(arr.shape) != tuple(shape):
        want = "()" if not shape else "(" + ", ".join(map(str, shape)) + ("," if len(shape) == 1 else "") + ")"
        raise ValueError(f"{name} must have shape {want} (one point); got shape {arr.shape}")
    return arr.ravel().tolist()
