"""Generated numeric modules (NumPy only).  Regenerate with ``make generate``; never edit by hand."""
