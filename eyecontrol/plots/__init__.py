"""Matplotlib figures, one module per topic (inverse, direct, simulate, saccade, bench).

Import the submodule you need; matplotlib is only loaded then.  Every function
takes its result object(s) and an optional ``path``; it returns the Figure and
saves it when ``path`` is given.
"""
