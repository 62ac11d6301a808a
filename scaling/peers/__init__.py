"""Reference codes for the speed-against-error study (issue 3, item 4).

* :mod:`.godunov` - textbook first-order Godunov scheme for the 1D Euler
  equations in numba, with HLLC or exact-Riemann interface fluxes (Toro 2009);
* :mod:`.pyro`    - runs the pyro2 ``compressible`` solver (optional extra,
  ``pip install .[compare]``) on Sod and 2D Sedov and scores it against
  ipmpi's exact solutions.
"""
