"""OpenSim's side of the bridge, run as a separate process (``main.py``).

OpenSim 4.6 bundles CasADi 3.6.5 under the same library name as the casadi
wheel eyecontrol uses (``libcasadi.so.3.7``), and whichever is loaded first
breaks the other, so OpenSim and eyecontrol cannot share a process.  The
modules here import only the standard library, numpy and ``opensim``, never
eyecontrol; they are run as scripts by :mod:`eyecontrol.opensim.runtime`
and never imported by the package.  Every number they use arrives in a
JSON task written by the package (:mod:`eyecontrol.opensim.model`).
"""
