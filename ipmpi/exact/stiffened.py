"""Exact Riemann solution for two different stiffened gases, p = (gamma_K - 1) rho e - gamma_K pinf_K
on each side K (ideal gas: pinf = 0), for the water-air shock tube and any two-material tube.

In the shifted pressure pbar = p + pinf_K each side is an ideal gas of its own gamma_K (Ivings, Causon
and Toro, Int. J. Numer. Meth. Fluids 28 (1998) 395; Toro 2009 ch. 4 for the ideal-gas formulas):
- shock branch:       f_K(p) = (p - p_K) sqrt(A_K / (p + pinf_K + B_K)),
                      A_K = 2 / ((gamma_K + 1) rho_K), B_K = (gamma_K - 1)/(gamma_K + 1) (p_K + pinf_K);
- rarefaction branch: f_K(p) = 2 c_K / (gamma_K - 1) [((p + pinf_K)/(p_K + pinf_K))^((gamma_K - 1)/(2 gamma_K)) - 1],
                      c_K^2 = gamma_K (p_K + pinf_K) / rho_K;
- p* is the root of f_L(p) + f_R(p) + u_R - u_L (monotone; found by bisection to round-off),
  u* = (u_L + u_R + f_R(p*) - f_L(p*)) / 2, and the states are sampled as in Toro sec. 4.5 with pbar.
The contact (the material interface) moves with u*.
"""
import math

import numpy as np


class Side:
    def __init__(self, rho, u, p, gamma, pinf):
        self.rho, self.u, self.p, self.g, self.pinf = float(rho), float(u), float(p), float(gamma), float(pinf)
        self.pb = self.p + self.pinf
        if not (self.rho > 0 and self.pb > 0):
            raise ValueError("each side needs rho > 0 and p + p_inf > 0")
        self.c = math.sqrt(self.g * self.pb / self.rho)

    def f(self, p):
        g, pb = self.g, p + self.pinf
        if p > self.p:
            A = 2.0 / ((g + 1.0) * self.rho)
            B = (g - 1.0) / (g + 1.0) * self.pb
            return (p - self.p) * math.sqrt(A / (pb + B))
        return 2.0 * self.c / (g - 1.0) * ((pb / self.pb) ** ((g - 1.0) / (2.0 * g)) - 1.0)

    def star_density(self, p):
        g, ratio = self.g, (p + self.pinf) / self.pb
        if p > self.p:
            k = (g - 1.0) / (g + 1.0)
            return self.rho * (ratio + k) / (k * ratio + 1.0)
        return self.rho * ratio ** (1.0 / g)


class TwoMaterialRiemann:
    """The exact solution of left (rho, u, p, gamma, pinf) against right (..) at x0, t = 0."""

    def __init__(self, left, right):
        self.L, self.R = Side(*left), Side(*right)
        L, R = self.L, self.R
        du = R.u - L.u
        lo = max(-L.pinf, -R.pinf) * (1.0 - 1e-15) + 1e-300
        F = lambda p: L.f(p) + R.f(p) + du  # noqa: E731
        if F(lo) > 0:
            raise ValueError("the two states open a vacuum (cavitation); not handled")
        hi = max(L.p, R.p, 1.0)
        while F(hi) < 0:
            hi *= 2.0
        for _ in range(400):
            mid = 0.5 * (lo + hi)
            if F(mid) < 0:
                lo = mid
            else:
                hi = mid
            if hi - lo <= 1e-15 * abs(hi):
                break
        self.p_star = ps = 0.5 * (lo + hi)
        self.u_star = 0.5 * (L.u + R.u + R.f(ps) - L.f(ps))
        self.rho_star_L = L.star_density(ps)
        self.rho_star_R = R.star_density(ps)

    def _sample_side(self, S, xi, sign):
        """The state at x/t = xi on one side (sign -1 left, +1 right) of the contact."""
        ps, us = self.p_star, self.u_star
        g, c = S.g, S.c
        if ps > S.p:      # shock
            Ssh = S.u + sign * c * math.sqrt((g + 1.0) / (2.0 * g) * (ps + S.pinf) / S.pb + (g - 1.0) / (2.0 * g))
            if sign * (xi - Ssh) > 0:
                return S.rho, S.u, S.p
            return S.star_density(ps), us, ps
        cs = c * ((ps + S.pinf) / S.pb) ** ((g - 1.0) / (2.0 * g))
        head, tail = S.u + sign * c, us + sign * cs
        if sign * (xi - head) > 0:
            return S.rho, S.u, S.p
        if sign * (xi - tail) < 0:
            return S.star_density(ps), us, ps
        # inside the fan: Toro (4.56) / (4.63) with pbar
        k = 2.0 / (g + 1.0)
        cf = k * c - sign * (g - 1.0) / (g + 1.0) * (S.u - xi)
        u = k * (-sign * c + (g - 1.0) / 2.0 * S.u + xi)
        rho = S.rho * (cf / c) ** (2.0 / (g - 1.0))
        pb = S.pb * (cf / c) ** (2.0 * g / (g - 1.0))
        return rho, u, pb - S.pinf

    def sample(self, x, t, x0):
        """(rho, u, p, side) arrays at positions x and time t > 0; side 0 left material, 1 right."""
        x = np.asarray(x, dtype=float)
        out = np.zeros((4, x.size))
        for k, xx in enumerate(x.ravel()):
            xi = (xx - x0) / t
            if xi < self.u_star:
                out[:3, k] = self._sample_side(self.L, xi, -1.0)
            else:
                out[:3, k] = self._sample_side(self.R, xi, 1.0)
                out[3, k] = 1
        return out[0], out[1], out[2], out[3]
