"""Independent oracles shared by the tests: equations of motion typed from the paper and a stiff
integrator at tight tolerance. Nothing here imports the package's models or simulation.

* ``QC``, ``FC``: Table 2, typed from the paper (Ksr as printed).
* :func:`qc_eom`: eq. (2.1); :func:`fc_eom`: eq. (2.9) line by line with the typo of eq. (2.11)
  corrected (docs/decisions.md §1); both with the PID force of docs/decisions.md §4,
  ``Fa = -(Kp s + Ki int(s) + Kd s')``, ``s = Zs - Zu``, acting +Fa on the body corner and -Fa
  on the wheel. Each returns ``f(x, zr, zr_dot) -> (x', Fa)``, vectorised over trailing axes
  (``x`` (n, ...), ``zr`` (wheels, ...)).
* :func:`integrate`: ``scipy.integrate.solve_ivp(method="Radau")``, rtol 1e-9, over a road
  piecewise linear between its samples, segment by segment so that no step crosses a kink.
* :func:`sample_signals`: accelerations, jerk and actuator forces at the samples from the EOM.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

QC = dict(ms=375.0, mu=59.0, ks=35000.0, cs=1000.0, kt=190000.0, ct=2.0)
FC = dict(ms=1500.0, mu=59.0, ksf=35000.0, ksr=3800.0, csf=1000.0, csr=1100.0, kt=190000.0,
          ct=2.0, ixx=460.0, iyy=2100.0, a=1.4, b=1.7, w=3.0)
CORNERS = ("fl", "fr", "rl", "rr")


def qc_eom(ks=QC["ks"], cs=QC["cs"], kp=0.0, ki=0.0, kd=0.0, p=QC, force_limit=None):
    """Eq. (2.1) with the PID force; state [zs, zs', zu, zu', int(s)]. ``force_limit``: the
    force saturated at +-force_limit (then f is no longer linear: use
    :func:`integrate_nonlinear`)."""
    ms, mu, kt, ct = p["ms"], p["mu"], p["kt"], p["ct"]

    def f(x, zr, zr_dot):
        zs, vs, zu, vu, integral = x
        s, s_dot = zs - zu, vs - vu
        fa = -(kp * s + ki * integral + kd * s_dot)
        if force_limit is not None:
            fa = np.clip(fa, -force_limit, force_limit)
        zs_dd = (-cs * s_dot - ks * s + fa) / ms
        zu_dd = (cs * s_dot + ks * s - ct * (vu - zr_dot[0]) - kt * (zu - zr[0]) - fa) / mu
        return np.array([vs, zs_dd, vu, zu_dd, s]), np.array([fa])

    return f


def fc_eom(ksf=FC["ksf"], ksr=FC["ksr"], csf=FC["csf"], csr=FC["csr"], kp=0.0, ki=0.0, kd=0.0,
           p=FC):
    """Eq. (2.9) (typo of 2.11 corrected) with one PID per corner (gains: scalar or 4 values,
    fl, fr, rl, rr). State [Z, Z', th, th', ph, ph', Zu_fl, Zu_fl', ..., Zu_rr', I_fl..I_rr]."""
    Ms, Mu, Kt, Ct = p["ms"], p["mu"], p["kt"], p["ct"]
    Ixx, Iyy, a, b, w = p["ixx"], p["iyy"], p["a"], p["b"], p["w"]
    Ksf, Ksr, Csf, Csr = ksf, ksr, csf, csr
    kp, ki, kd = (np.broadcast_to(np.asarray(g, float), (4,)) for g in (kp, ki, kd))

    def f(x, zr, zrd):
        Z, Zd, th, thd, ph, phd = x[:6]
        Zfl, Vfl, Zfr, Vfr, Zrl, Vrl, Zrr, Vrr = x[6:14]
        integral = x[14:18]
        # eq. (2.12): body corner displacements and velocities
        zs = np.array([Z - a * th + w / 2 * ph, Z - a * th - w / 2 * ph,
                       Z + b * th + w / 2 * ph, Z + b * th - w / 2 * ph])
        vs = np.array([Zd - a * thd + w / 2 * phd, Zd - a * thd - w / 2 * phd,
                       Zd + b * thd + w / 2 * phd, Zd + b * thd - w / 2 * phd])
        s = zs - np.array([Zfl, Zfr, Zrl, Zrr])
        s_dot = vs - np.array([Vfl, Vfr, Vrl, Vrr])
        ex = (slice(None),) + (None,) * np.ndim(Z)
        Ffl, Ffr, Frl, Frr = F = -(kp[ex] * s + ki[ex] * integral + kd[ex] * s_dot)
        Zdd = (-(2 * Ksf + 2 * Ksr) * Z - (2 * Csf + 2 * Csr) * Zd
               + (2 * a * Ksf - 2 * b * Ksr) * th + (2 * a * Csf - 2 * b * Csr) * thd
               + Ksf * Zfl + Csf * Vfl + Ksf * Zfr + Csf * Vfr
               + Ksr * Zrl + Csr * Vrl + Ksr * Zrr + Csr * Vrr
               + Ffl + Ffr + Frl + Frr) / Ms
        thdd = ((2 * a * Ksf - 2 * b * Ksr) * Z + (2 * a * Csf - 2 * b * Csr) * Zd
                - (2 * a ** 2 * Ksf + 2 * b ** 2 * Ksr) * th
                - (2 * a ** 2 * Csf + 2 * b ** 2 * Csr) * thd
                - a * Ksf * Zfl - a * Csf * Vfl - a * Ksf * Zfr - a * Csf * Vfr
                + b * Ksr * Zrl + b * Csr * Vrl + b * Ksr * Zrr + b * Csr * Vrr
                - a * Ffl - a * Ffr + b * Frl + b * Frr) / Iyy
        phdd = (-0.25 * w ** 2 * (2 * Ksf + 2 * Ksr) * ph
                - 0.25 * w ** 2 * (2 * Csf + 2 * Csr) * phd
                + 0.5 * w * Ksf * Zfl + 0.5 * w * Csf * Vfl
                - 0.5 * w * Ksf * Zfr - 0.5 * w * Csf * Vfr
                + 0.5 * w * Ksr * Zrl + 0.5 * w * Csr * Vrl
                - 0.5 * w * Ksr * Zrr - 0.5 * w * Csr * Vrr
                + 0.5 * w * (Ffl - Ffr + Frl - Frr)) / Ixx
        afl = (Ksf * Z + Csf * Zd - a * Ksf * th - a * Csf * thd
               + 0.5 * w * Ksf * ph + 0.5 * w * Csf * phd
               - (Ksf + Kt) * Zfl - (Csf + Ct) * Vfl + Kt * zr[0] + Ct * zrd[0] - Ffl) / Mu
        afr = (Ksf * Z + Csf * Zd - a * Ksf * th - a * Csf * thd
               - 0.5 * w * Ksf * ph - 0.5 * w * Csf * phd
               - (Ksf + Kt) * Zfr - (Csf + Ct) * Vfr + Kt * zr[1] + Ct * zrd[1] - Ffr) / Mu
        arl = (Ksr * Z + Csr * Zd + b * Ksr * th + b * Csr * thd
               + 0.5 * w * Ksr * ph + 0.5 * w * Csr * phd
               - (Ksr + Kt) * Zrl - (Csr + Ct) * Vrl + Kt * zr[2] + Ct * zrd[2] - Frl) / Mu
        arr = (Ksr * Z + Csr * Zd + b * Ksr * th + b * Csr * thd
               - 0.5 * w * Ksr * ph - 0.5 * w * Csr * phd
               - (Ksr + Kt) * Zrr - (Csr + Ct) * Vrr + Kt * zr[3] + Ct * zrd[3] - Frr) / Mu
        xdot = np.array([Zd, Zdd, thd, thdd, phd, phdd,
                         Vfl, afl, Vfr, afr, Vrl, arl, Vrr, arr, *s])
        return xdot, F

    return f


def road_slope(road):
    """Road velocity per wheel over each segment [t_k, t_k+1) (0 at the last sample)."""
    slope = np.zeros_like(road.z)
    slope[:, :-1] = np.diff(road.z, axis=1) / road.dt
    return slope


def integrate(f, n_states, road, sub=1):
    """Radau (rtol 1e-9, atol 1e-12) over the road, linear between its samples.

    Every sample where a wheel's slope changes is a segment boundary. Within a segment f is
    affine in (x, t); the right-hand side is evaluated as ``J x + g0 + g1 (t - t0)`` with J, g0,
    g1 read off f itself (exact, only faster). Returns the times (``sub`` points per sample
    interval, the sample times included) and the states there, (times,) and (n, times).
    """
    t, dt = road.t, road.dt
    slope = road_slope(road)
    n_w = road.z.shape[0]
    zero_w, zero_x = np.zeros(n_w), np.zeros(n_states)
    J = np.column_stack([f(e, zero_w, zero_w)[0] for e in np.eye(n_states)])
    change = np.flatnonzero(np.any(np.diff(slope[:, :-1], axis=1) != 0, axis=0)) + 1
    breaks = np.unique(np.concatenate([[0], change, [t.size - 1]]))
    x = zero_x.copy()
    grid, states = [], []
    for k0, k1 in zip(breaks[:-1], breaks[1:]):
        t0, v = t[k0], slope[:, k0]
        g0 = f(zero_x, road.z[:, k0], v)[0]
        g1 = f(zero_x, v, zero_w)[0]                   # d/dt of the forcing, zr = z0 + v (t - t0)

        def rhs(tt, xx, g0=g0, g1=g1, t0=t0):
            return J @ xx + g0 + g1 * (tt - t0)

        times = np.linspace(t0, t[k1], sub * (k1 - k0) + 1)
        sol = solve_ivp(rhs, (t0, t[k1]), x, method="Radau", rtol=1e-9, atol=1e-12, jac=J,
                        t_eval=times, max_step=dt)
        assert sol.success, sol.message
        grid.append(times[:-1])
        states.append(sol.y[:, :-1])
        x = sol.y[:, -1]
    grid.append([t[-1]])
    states.append(x[:, None])
    return np.concatenate(grid), np.hstack(states)


def sample_signals(f, X, road):
    """``x'``, jerk (time derivative of ``x'``) and actuator forces at the samples, from the EOM,
    X (n, T). f is linear in (x, zr, zr'), so within a segment ``d/dt f = f(x', zr', 0)``; at a
    sample the road velocity is that of the segment that starts there."""
    slope = road_slope(road)
    xdot, F = f(X, road.z, slope)
    jerk = f(xdot, slope, np.zeros_like(slope))[0]
    return xdot, jerk, F


def road_acceleration(road):
    """d^2 z / dt^2 under each wheel at the samples, of the road's own (continuous) profile:
    the right limit at a bump edge, where the curvature jumps (the jerk has a jump there, and
    the simulation, like this oracle, reports the value just after the sample)."""
    s = road.settings
    x = s.speed * (road.t[None, :] - road.delays[:, None])
    curvature = sum(_cosine_curvature(x - x0, s.length, s.height) for x0 in s.bump_starts)
    return s.speed ** 2 * curvature


def _cosine_curvature(x, length, height):
    """d^2/dx^2 of H/2 (1 - cos(2 pi x / L)) on 0 <= x < L, else 0 (typed from eq. 2.15)."""
    inside = (x >= 0) & (x < length)
    k = 2 * np.pi / length
    return np.where(inside, 0.5 * height * k ** 2 * np.cos(k * x), 0.0)


def _bump_profile(road):
    """The continuous cosine road (eq. 2.15) and its velocity at times t, per wheel."""
    s = road.settings
    k = 2 * np.pi / s.length

    def profile(t):
        x = s.speed * (np.asarray(t)[..., None, None] - road.delays[:, None]) - s.bump_starts
        inside = (x > 0) & (x < s.length)
        z = np.where(inside, 0.5 * s.height * (1 - np.cos(k * x)), 0.0).sum(axis=-1)
        v = np.where(inside, 0.5 * s.height * k * s.speed * np.sin(k * x), 0.0).sum(axis=-1)
        return z, v

    return profile


def _radau_over_bumps(rhs, n_states, road, rtol, atol, max_step, jac=None):
    """Radau on ``x' = rhs(t, x)`` from rest, every bump edge of every wheel a step boundary
    (the road's curvature jumps there); the states at the road's samples, (n, T)."""
    s = road.settings
    edges = (road.delays[:, None] + np.concatenate([s.bump_starts, s.bump_starts + s.length])
             / s.speed).ravel()
    edges = np.unique(np.concatenate([[0.0], edges[edges < road.t[-1]], [road.t[-1]]]))
    X = np.zeros((n_states, road.t.size))
    x = np.zeros(n_states)
    for t0, t1 in zip(edges[:-1], edges[1:]):
        sol = solve_ivp(rhs, (t0, t1), x, method="Radau", rtol=rtol, atol=atol, jac=jac,
                        max_step=max_step, dense_output=True)
        assert sol.success, sol.message
        inside = (road.t >= t0) & (road.t <= t1)
        X[:, inside] = sol.sol(road.t[inside])
        x = sol.sol(t1)
    return X


def integrate_nonlinear(f, n_states, road, rtol=1e-10, atol=1e-12):
    """Radau on ``x' = f(x, z(t), z'(t))`` for any f (a saturated force, say) over the
    continuous cosine road, every bump edge a step boundary; states at the samples, (n, T)."""
    profile = _bump_profile(road)

    def rhs(t, x):
        z, v = profile(t)
        return f(x, z, v)[0]

    return _radau_over_bumps(rhs, n_states, road, rtol, atol, max_step=0.002)


def integrate_continuous(f, n_states, road):
    """Radau (rtol 1e-10, atol 1e-13) over the continuous cosine road itself (eq. 2.15 and its
    slope evaluated at every step, not interpolated between samples), every bump edge of every
    wheel a step boundary. Returns the states at the samples, (n, T), and the road's height
    and velocity there, (wheels, T) each."""
    profile = _bump_profile(road)
    zero_w, zero_x = np.zeros(len(road.delays)), np.zeros(n_states)
    J = np.column_stack([f(e, zero_w, zero_w)[0] for e in np.eye(n_states)])

    def rhs(t, x):
        z, v = profile(t)
        return J @ x + f(zero_x, z, v)[0]

    X = _radau_over_bumps(rhs, n_states, road, 1e-10, 1e-13, max_step=0.01, jac=J)
    z, v = profile(road.t)
    return X, z.T, v.T
