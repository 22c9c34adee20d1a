"""Manufactured solutions of the 2D Stokes equations with variable
viscosity, planar and axisymmetric, for the order-of-accuracy tests.

The velocity fields are divergence free by construction (stream
functions), their gradients written out by hand; the body force that makes
them exact, f = -div(tau) + grad p (plus the hoop terms when axisymmetric),
is formed by fourth-order central differences of the stress, independently
of the solver's discretisation.
"""

import numpy as np

PI = np.pi
H = 1e-4  # difference step of the stress derivatives (error ~ H^4)


def d_dx(f, x, y, h=H):
    return (-f(x + 2 * h, y) + 8 * f(x + h, y) - 8 * f(x - h, y) + f(x - 2 * h, y)) / (12 * h)


def d_dy(f, x, y, h=H):
    return (-f(x, y + 2 * h) + 8 * f(x, y + h) - 8 * f(x, y - h) + f(x, y - 2 * h)) / (12 * h)


class Planar:
    """u = sin(pi x) cos(pi y), v = -cos(pi x) sin(pi y) on the unit square,
    p = cos(pi x) cos(pi y) + x y, viscosity eta0 m(x, y)."""

    axisymmetric = False

    def __init__(self, eta0=1.0, contrast=8.0, law=None):
        self.eta0, self.contrast, self.law = eta0, contrast, law

    def factor(self, x, y):
        return np.exp(self.contrast * (0.5 * (x + y) - 0.5))

    def velocity(self, x, y):
        return np.sin(PI * x) * np.cos(PI * y), -np.cos(PI * x) * np.sin(PI * y)

    def pressure(self, x, y):
        return np.cos(PI * x) * np.cos(PI * y) + x * y

    def gradients(self, x, y):
        ux = PI * np.cos(PI * x) * np.cos(PI * y)
        uy = -PI * np.sin(PI * x) * np.sin(PI * y)
        vx = PI * np.sin(PI * x) * np.sin(PI * y)
        vy = -ux
        return ux, uy, vx, vy

    def eta(self, x, y):
        m = self.eta0 * self.factor(x, y)
        if self.law is None:
            return m
        ux, uy, vx, vy = self.gradients(x, y)
        gd = np.sqrt(2 * (ux**2 + vy**2) + (uy + vx) ** 2)
        return self.factor(x, y) * self.law(gd.ravel(), self.pressure(x, y).ravel()).reshape(np.shape(x))

    def stress(self, x, y):
        ux, uy, vx, vy = self.gradients(x, y)
        e = self.eta(x, y)
        return 2 * e * ux, e * (uy + vx), 2 * e * vy

    def body_force(self, x, y):
        def txx(a, b):
            return self.stress(a, b)[0]

        def txy(a, b):
            return self.stress(a, b)[1]

        def tyy(a, b):
            return self.stress(a, b)[2]

        p = self.pressure
        fx = -(d_dx(txx, x, y) + d_dy(txy, x, y)) + d_dx(p, x, y)
        fy = -(d_dx(txy, x, y) + d_dy(tyy, x, y)) + d_dy(p, x, y)
        return fx, fy

    def traction_north(self, x, y):
        """sigma.n on y = 1, n = (0, 1)."""
        txx, txy, tyy = self.stress(x, y)
        return txy, -self.pressure(x, y) + tyy


class Axisymmetric:
    """Stream function psi = r^2 (1 - r^2 / 2) sin(pi z) on [0, 1]^2 (r, z):
    u_r = -r (1 - r^2/2) pi cos(pi z), u_z = 2 (1 - r^2) sin(pi z);
    p = cos(pi r) cos(pi z) + z; viscosity eta0 m(r, z)."""

    axisymmetric = True

    def __init__(self, eta0=1.0, contrast=6.0):
        self.eta0, self.contrast = eta0, contrast

    def factor(self, r, z):
        return np.exp(self.contrast * (0.5 * (r * r + z) - 0.5))

    def velocity(self, r, z):
        return -r * (1 - 0.5 * r * r) * PI * np.cos(PI * z), 2 * (1 - r * r) * np.sin(PI * z)

    def pressure(self, r, z):
        return np.cos(PI * r) * np.cos(PI * z) + z

    def stress(self, r, z):
        urr = -(1 - 1.5 * r * r) * PI * np.cos(PI * z)
        urz = r * (1 - 0.5 * r * r) * PI**2 * np.sin(PI * z)
        uzr = -4 * r * np.sin(PI * z)
        uzz = 2 * (1 - r * r) * PI * np.cos(PI * z)
        hoop = -(1 - 0.5 * r * r) * PI * np.cos(PI * z)
        e = self.eta0 * self.factor(r, z)
        return 2 * e * urr, e * (urz + uzr), 2 * e * uzz, 2 * e * hoop

    def body_force(self, r, z):
        def r_trr(a, b):
            return a * self.stress(a, b)[0]

        def r_trz(a, b):
            return a * self.stress(a, b)[1]

        def trz(a, b):
            return self.stress(a, b)[1]

        def tzz(a, b):
            return self.stress(a, b)[2]

        ttt = self.stress(r, z)[3]
        p = self.pressure
        fr = -(d_dx(r_trr, r, z) / r + d_dy(trz, r, z) - ttt / r) + d_dx(p, r, z)
        fz = -(d_dx(r_trz, r, z) / r + d_dy(tzz, r, z)) + d_dy(p, r, z)
        return fr, fz

    def traction_north(self, r, z):
        trr, trz, tzz, _ = self.stress(r, z)
        return trz, -self.pressure(r, z) + tzz


def skewed(amplitude):
    """A non-orthogonal mapping of the unit square onto itself (straight
    sides, skewed interior; x = 0 stays the axis)."""

    def mapping(s, t):
        w = amplitude * np.sin(2 * PI * s) * np.sin(2 * PI * t)
        return s + w, t + w

    return mapping
