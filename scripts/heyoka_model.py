"""Independent model of the paper preset's perturbed world lines, for heyoka.

This module is deliberately independent of the Rust code in ``rust/``: the
constants are re-typed from ``paper-preset.md``, the initial conditions are
computed here in mpmath (50 digits), the DE421 states are read here with
jplephem, and the equations are the paper's joint system, eqs. (41)-(44)
plus the Newtonian body equations, all integrated together in proper time
tau (the Rust code instead integrates the bodies once in coordinate time).

Units: c = 1. Times and lengths in metres, GM in metres (GM / c^2), velocities
of the bodies as v / c.
"""

from __future__ import annotations

import os

import heyoka as hy
import mpmath as mp
import numpy as np

mp.mp.dps = 50

C_M_PER_S = mp.mpf(299792458)
GM_SI_M3_PER_S2 = {
    "earth": mp.mpf("3.986004418e14"),
    "moon": mp.mpf("4.902800066e12"),
    "sun": mp.mpf("1.32712440041e20"),
}
R_EARTH_M = mp.mpf(6378137)
J2 = mp.mpf("1.08263e-3")

# Epoch 2018-12-13T17:00:00 UTC; TDB = UTC + 69.184 s (TT - UTC in 2018,
# TDB - TT neglected).  Two-part Julian date: whole day + fraction.
EPOCH_UTC = "2018-12-13T17:00:00"
TDB_JD_WHOLE = 2458465.5
TDB_JD_FRACTION = (17 * 3600 + 69.184) / 86400.0

GALILEO_RADIUS_M = mp.mpf(29600318)
GALILEO_THETA_DEG = mp.mpf(56)

# case name -> perturbations switched on (the Earth monopole is always on)
CASES = {
    "earth": (),
    "moon": ("moon",),
    "sun": ("sun",),
    "moon+sun": ("moon", "sun"),
    "j2": ("j2",),
    "all": ("moon", "sun", "j2"),
}


def gm_m(body: str) -> mp.mpf:
    """GM of a body in metres (GM / c^2)."""
    return GM_SI_M3_PER_S2[body] / C_M_PER_S**2


def case_bodies(case: str) -> list[str]:
    """Bodies present in the system of a case, Earth first."""
    return ["earth"] + [b for b in ("moon", "sun") if b in CASES[case]]


def de421_path() -> str:
    """Path of the DE421 kernel shipped by skyfield-data."""
    import skyfield_data

    return os.path.join(os.path.dirname(skyfield_data.__file__), "data", "de421.bsp")


def de421_geocentric_states() -> dict:
    """Geocentric Moon and Sun states at the epoch from DE421 (jplephem).

    Returns {body: (position_m[3], velocity_over_c[3])} as mpmath numbers,
    from jplephem's float64 evaluation with the two-part TDB Julian date.
    Moon = (3,301) - (3,399); Sun = (0,10) - (0,3) - (3,399).
    """
    from jplephem.spk import SPK

    kernel = SPK.open(de421_path())
    try:

        def seg(a, b):
            p, v = kernel[a, b].compute_and_differentiate(TDB_JD_WHOLE, TDB_JD_FRACTION)
            return np.asarray(p, dtype=float), np.asarray(v, dtype=float)

        p_em, v_em = seg(3, 399)  # EMB -> Earth
        p_mo, v_mo = seg(3, 301)  # EMB -> Moon
        p_sb, v_sb = seg(0, 10)  # SSB -> Sun
        p_eb, v_eb = seg(0, 3)  # SSB -> EMB
    finally:
        kernel.close()
    km = mp.mpf(1000)
    km_per_day = mp.mpf(1000) / mp.mpf(86400) / C_M_PER_S
    out = {}
    for name, pos_parts, vel_parts in (
        ("moon", [(p_mo, 1), (p_em, -1)], [(v_mo, 1), (v_em, -1)]),
        ("sun", [(p_sb, 1), (p_eb, -1), (p_em, -1)], [(v_sb, 1), (v_eb, -1), (v_em, -1)]),
    ):
        pos = [sum(s * mp.mpf(float(p[k])) for p, s in pos_parts) * km for k in range(3)]
        vel = [sum(s * mp.mpf(float(v[k])) for v, s in vel_parts) * km_per_day for k in range(3)]
        out[name] = (pos, vel)
    return out


def nominal_start(radius_m, theta_deg, psi_deg=0, a0_deg=0) -> dict:
    """Nominal circular Schwarzschild world line (Appendix B) at tau = 0.

    Retrograde convention of the preset: a(tau) = a0 - Omega gamma tau.
    Returns mpmath values: position_m, u_spatial (= dx/dtau), gamma,
    omega_per_m (per metre of coordinate time), tau_end_m (two periods).
    """
    r = mp.mpf(radius_m)
    th = mp.radians(mp.mpf(theta_deg))
    ps = mp.radians(mp.mpf(psi_deg))
    a = mp.radians(mp.mpf(a0_deg))
    m = gm_m("earth")
    omega = mp.sqrt(m / r**3)
    gamma = 1 / mp.sqrt(1 - 3 * m / r)
    pos = [
        r * (mp.cos(a) * mp.cos(ps) + mp.sin(a) * mp.sin(ps) * mp.cos(th)),
        -r * (mp.cos(a) * mp.sin(ps) - mp.sin(a) * mp.cos(ps) * mp.cos(th)),
        -r * mp.sin(a) * mp.sin(th),
    ]
    dpos_da = [
        r * (-mp.sin(a) * mp.cos(ps) + mp.cos(a) * mp.sin(ps) * mp.cos(th)),
        -r * (-mp.sin(a) * mp.sin(ps) - mp.cos(a) * mp.cos(ps) * mp.cos(th)),
        -r * mp.cos(a) * mp.sin(th),
    ]
    da_dtau = -omega * gamma
    u = [d * da_dtau for d in dpos_da]
    return {
        "position_m": pos,
        "u_spatial": u,
        "gamma": gamma,
        "omega_per_m": omega,
        "tau_end_m": 2 * 2 * mp.pi / (omega * gamma),
    }


def phi_mp(case: str, sat_pos, bodies_pos: dict) -> mp.mpf:
    """phi of the case at a satellite position (mpmath), bodies_pos[name] = xyz."""
    on = CASES[case]
    xe = bodies_pos["earth"]
    d = [sat_pos[k] - xe[k] for k in range(3)]
    r_e = mp.sqrt(sum(v * v for v in d))
    phi = 2 * gm_m("earth") / r_e
    for b in ("moon", "sun"):
        if b in on:
            xb = bodies_pos[b]
            r_b = mp.sqrt(sum((sat_pos[k] - xb[k]) ** 2 for k in range(3)))
            phi += 2 * gm_m(b) / r_b
    if "j2" in on:
        cos_t = d[2] / r_e
        p2 = (3 * cos_t**2 - 1) / 2
        phi += -2 * J2 * gm_m("earth") * R_EARTH_M**2 * p2 / r_e**3
    return phi


def initial_state_mp(case: str, nominal: dict, de421: dict) -> tuple[list, dict]:
    """Full initial state (mpmath) in the order of `build_system`'s variables.

    Returns (state, info) with info["u0"], info["phi0"].
    """
    bodies_pos = {"earth": [mp.mpf(0)] * 3}
    bodies_vel = {"earth": [mp.mpf(0)] * 3}
    for b in ("moon", "sun"):
        bodies_pos[b], bodies_vel[b] = de421[b]
    x = nominal["position_m"]
    u = nominal["u_spatial"]
    phi0 = phi_mp(case, x, bodies_pos)
    uu = sum(v * v for v in u)
    u0 = mp.sqrt((1 + (1 + phi0) * uu) / (1 - phi0))
    state = [mp.mpf(0), *x, u0, *u]
    for b in case_bodies(case):
        state += list(bodies_pos[b]) + list(bodies_vel[b])
    return state, {"u0": u0, "phi0": phi0}


def state_variables(bodies):
    """Variable names in state order, the heyoka variables by name, and the GM parameters."""
    names = ["t", "x", "y", "z", "u0", "ux", "uy", "uz"]
    for b in bodies:
        names += [f"{b}_{c}" for c in ("x", "y", "z", "vx", "vy", "vz")]
    v = dict(zip(names, hy.make_vars(*names)))
    return names, v, {"earth": hy.par[0], "moon": hy.par[1], "sun": hy.par[2]}


def build_system(case: str):
    """heyoka expressions of the joint system of a case.

    Returns (sys, names, aux) where sys is a list of (variable, rhs) pairs,
    names the variable names in state order, and aux a dict of expressions
    of the state: phi, constraint g(u,u)+1, half dR^2/dtau, R^2.
    Parameters: par[0] = GM_earth, par[1] = GM_moon, par[2] = GM_sun (metres),
    par[3] = J2 GM_earth R_earth^2 (m^3).
    """
    on = CASES[case]
    bodies = case_bodies(case)
    names, v, gm = state_variables(bodies)
    j2_coef = hy.par[3]
    sat = [v["x"], v["y"], v["z"]]
    u0 = v["u0"]
    us = [v["ux"], v["uy"], v["uz"]]
    bpos = {b: [v[f"{b}_x"], v[f"{b}_y"], v[f"{b}_z"]] for b in bodies}
    bvel = {b: [v[f"{b}_vx"], v[f"{b}_vy"], v[f"{b}_vz"]] for b in bodies}

    d_e = [sat[k] - bpos["earth"][k] for k in range(3)]
    r_e2 = hy.sum([c * c for c in d_e])
    r_e = hy.sqrt(r_e2)
    phi = 2.0 * gm["earth"] / r_e
    for b in ("moon", "sun"):
        if b in on:
            r_b = hy.sqrt(hy.sum([(sat[k] - bpos[b][k]) ** 2 for k in range(3)]))
            phi += 2.0 * gm[b] / r_b
    if "j2" in on:
        # -2 J2 GM R^2 P2(cos) / r^3 with P2 = (3 cos^2 - 1)/2
        phi += -j2_coef * (3.0 * d_e[2] ** 2 / r_e2 - 1.0) / (r_e2 * r_e)
    grad = [hy.diff(phi, s) for s in sat]
    phi_u = hy.sum([grad[k] * us[k] for k in range(3)])
    uu = hy.sum([c * c for c in us])
    sys = [(v["t"], u0)]
    sys += [(sat[k], us[k]) for k in range(3)]
    sys.append((u0, phi_u * u0 / (1.0 - phi)))
    sys += [(us[k], (0.5 * grad[k] * (u0 * u0 + uu) - us[k] * phi_u) / (1.0 + phi)) for k in range(3)]
    sys += body_equations(bodies, bpos, bvel, gm, u0)
    du_geo = [us[k] - bvel["earth"][k] * u0 for k in range(3)]
    aux = {
        "phi": phi,
        "constraint": -(1.0 - phi) * u0 * u0 + (1.0 + phi) * uu + 1.0,
        "half_dr2": hy.sum([d_e[k] * du_geo[k] for k in range(3)]),
        "r2": r_e2,
    }
    return sys, names, aux


def body_equations(bodies, bpos, bvel, gm, u0) -> list:
    """Newtonian bodies in proper time: dx_P/dtau = v_P u0, dv_P/dtau = -sum GM_Q (x_P - x_Q)/|x_P - x_Q|^3 u0."""
    sys = []
    for p in bodies:
        acc = [0.0, 0.0, 0.0]
        for q in bodies:
            if q == p:
                continue
            dpq = [bpos[p][k] - bpos[q][k] for k in range(3)]
            r3 = hy.sum([c * c for c in dpq]) ** 1.5
            acc = [acc[k] - gm[q] * dpq[k] / r3 for k in range(3)]
        sys += [(bpos[p][k], bvel[p][k] * u0) for k in range(3)]
        sys += [(bvel[p][k], acc[k] * u0 if not isinstance(acc[k], float) else hy.expression(0.0)) for k in range(3)]
    return sys


def pars_mp(case: str) -> list:
    """Parameter values (mpmath) for `build_system` of a case.

    heyoka wants exactly as many values as the highest parameter index used
    plus one, so the list is cut after the last perturbation that is on.
    """
    values = [gm_m("earth"), gm_m("moon"), gm_m("sun"), J2 * gm_m("earth") * R_EARTH_M**2]
    used = [0] + [i for i, key in ((1, "moon"), (2, "sun"), (3, "j2")) if key in CASES[case]]
    return values[: max(used) + 1]


def to_real128(values) -> np.ndarray:
    """mpmath numbers -> numpy array of heyoka real128 (correctly rounded from 40 digits)."""
    return np.array([hy.real128(mp.nstr(mp.mpf(x), 40, strip_zeros=False)) for x in values], dtype=hy.real128)


def to_mp(x) -> mp.mpf:
    """heyoka real128 (or float) -> mpmath, exactly (repr round-trips)."""
    return mp.mpf(repr(x)) if not isinstance(x, float) else mp.mpf(x)


# ---------------------------------------------------------------------------
# The GCRS metric of IAU 2000 Resolution B1.3 (Soffel et al. 2003), issue 12.
#
# Built from the metric itself: g_00 = -1 + 2W - 2W^2, g_0i = -4 W_i,
# g_ij = (1 + 2W) delta_ij with W = W_E + W_T in geocentric coordinates,
#   W_E = GM_E / r - J2 GM_E R_E^2 P2(z/r) / r^3,
#   W_T = sum_B GM_B [1/|x - d_B| - 1/|d_B| - x.d_B / |d_B|^3],  d_B = x_B - x_E,
#   W_i = (G S / 2) (e_z x x)_i / r^3,  S = C omega (the Earth's spin along z).
# The tidal bracket is written as it reads (real128 keeps ~26 digits of it at
# the Sun's distance, enough at the 1e-12 m level) and every derivative of
# the metric is taken by heyoka's diff, the time derivative through the
# bodies' coordinate velocities; the geodesic is the Euler-Lagrange form of
# L = g(u,u)/2. The bodies move as in the paper's joint system.
# ---------------------------------------------------------------------------

#: Newtonian G (CODATA 2018), the Earth's polar moment of inertia (Yoder 1995)
#: and rotation rate (IERS 2010): only the spin S = C omega in metres uses them.
G_SI = mp.mpf("6.67430e-11")
C_EARTH_KG_M2 = mp.mpf("8.0365e37")
OMEGA_EARTH_RAD_S = mp.mpf("7.292115e-5")


def spin_m2() -> mp.mpf:
    """G S / c^3 of the Earth in m^2 (S = C omega)."""
    return G_SI * C_EARTH_KG_M2 * OMEGA_EARTH_RAD_S / C_M_PER_S**3


def gcrs_potentials(case: str, sat, bodies_pos: dict, gm: dict, j2_coef, half_spin, sqrt):
    """(W, [W_x, W_y, W_z]) of the GCRS metric at geocentric sat, for mpmath or heyoka operands.

    bodies_pos[name] = position in the bodies' frame (the Earth included); gm[name] = GM (m);
    j2_coef = J2 GM_E R_E^2 (m^3); half_spin = G S / (2 c^3) (m^2).
    """
    on = CASES[case]
    r2 = sat[0] * sat[0] + sat[1] * sat[1] + sat[2] * sat[2]
    r = sqrt(r2)
    w = gm["earth"] / r
    if "j2" in on:
        w = w - j2_coef * (3 * sat[2] * sat[2] / r2 - 1) / (2 * r2 * r)
    xe = bodies_pos["earth"]
    for b in ("moon", "sun"):
        if b not in on:
            continue
        d = [bodies_pos[b][k] - xe[k] for k in range(3)]
        dd2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        dn = sqrt(dd2)
        rho = sqrt((sat[0] - d[0]) ** 2 + (sat[1] - d[1]) ** 2 + (sat[2] - d[2]) ** 2)
        xd = sat[0] * d[0] + sat[1] * d[1] + sat[2] * d[2]
        w = w + gm[b] * (1 / rho - 1 / dn - xd / (dd2 * dn))
    k = half_spin / (r2 * r)
    return w, [-k * sat[1], k * sat[0], 0 * sat[0]]


def gcrs_metric(w, wi) -> list:
    """The 4x4 metric from W and W_i."""
    g = [[None] * 4 for _ in range(4)]
    g[0][0] = -1 + 2 * w - 2 * w * w
    for i in range(3):
        g[0][1 + i] = g[1 + i][0] = -4 * wi[i]
        for j in range(3):
            g[1 + i][1 + j] = (1 + 2 * w) if i == j else 0 * w
    return g


def gcrs_initial_state_mp(case: str, nominal: dict, de421: dict) -> tuple[list, dict]:
    """Initial state (mpmath) of `build_gcrs_system`: geocentric satellite, u0 from g(u,u) = -1."""
    bodies_pos = {"earth": [mp.mpf(0)] * 3}
    bodies_vel = {"earth": [mp.mpf(0)] * 3}
    for b in ("moon", "sun"):
        bodies_pos[b], bodies_vel[b] = de421[b]
    gm = {b: gm_m(b) for b in ("earth", "moon", "sun")}
    x = nominal["position_m"]
    u = nominal["u_spatial"]
    w, wi = gcrs_potentials(case, x, bodies_pos, gm, J2 * gm["earth"] * R_EARTH_M**2, spin_m2() / 2, mp.sqrt)
    g = gcrs_metric(w, wi)
    a = g[0][0]
    bu = sum(g[0][1 + k] * u[k] for k in range(3))
    cc = g[1][1] * sum(v * v for v in u) + 1
    u0 = (bu + mp.sqrt(bu * bu - a * cc)) / -a
    state = [mp.mpf(0), *x, u0, *u]
    for b in case_bodies(case):
        state += list(bodies_pos[b]) + list(bodies_vel[b])
    return state, {"u0": u0, "phi0": 2 * w}


def build_gcrs_system(case: str):
    """heyoka expressions of the satellite's GCRS geodesic with the moving bodies, in proper time.

    The same variables and parameters as `build_system` (par[4] = G S / (2 c^3)), but the satellite
    state is geocentric. Returns (sys, names, aux) with aux: W, constraint g(u,u)+1, x.u, R^2.
    """
    bodies = case_bodies(case)
    names, v, gm = state_variables(bodies)
    sat = [v["x"], v["y"], v["z"]]
    uvec = [v["u0"], v["ux"], v["uy"], v["uz"]]
    bpos = {b: [v[f"{b}_x"], v[f"{b}_y"], v[f"{b}_z"]] for b in bodies}
    bvel = {b: [v[f"{b}_vx"], v[f"{b}_vy"], v[f"{b}_vz"]] for b in bodies}
    w, wi = gcrs_potentials(case, sat, bpos, gm, hy.par[3], hy.par[4], hy.sqrt)
    g = gcrs_metric(w, wi)

    def d_time(f):
        # d/dT at fixed x: through the bodies' positions, dx_P/dT = v_P
        return hy.sum([hy.diff(f, bpos[p][k]) * bvel[p][k] for p in bodies for k in range(3)])

    def d(lam, f):
        return d_time(f) if lam == 0 else hy.diff(f, sat[lam - 1])

    dg = [[[d(lam, g[a][b]) for b in range(4)] for a in range(4)] for lam in range(4)]
    force = []
    for mu in range(4):
        half = 0.5 * hy.sum([dg[mu][a][b] * uvec[a] * uvec[b] for a in range(4) for b in range(4)])
        trans = hy.sum([dg[a][mu][b] * uvec[a] * uvec[b] for a in range(4) for b in range(4)])
        force.append(half - trans)
    # g = [[A, b^T], [b, c I]]: a^0 = (F_0 - b.F/c) / (A - b.b/c), a^i = (F_i - b_i a^0) / c
    a_, b_, c_ = g[0][0], [g[0][1], g[0][2], g[0][3]], g[1][1]
    bf = hy.sum([b_[k] * force[1 + k] for k in range(3)])
    bb = hy.sum([b_[k] * b_[k] for k in range(3)])
    acc0 = (force[0] - bf / c_) / (a_ - bb / c_)
    acc = [acc0] + [(force[1 + k] - b_[k] * acc0) / c_ for k in range(3)]
    sys = [(v["t"], uvec[0])]
    sys += [(sat[k], uvec[1 + k]) for k in range(3)]
    sys += [(uvec[m], acc[m]) for m in range(4)]
    sys += body_equations(bodies, bpos, bvel, gm, uvec[0])
    norm = hy.sum([g[a][b] * uvec[a] * uvec[b] for a in range(4) for b in range(4)])
    aux = {
        "phi": 2.0 * w,
        "constraint": norm + 1.0,
        "half_dr2": hy.sum([sat[k] * uvec[1 + k] for k in range(3)]),
        "r2": hy.sum([c * c for c in sat]),
    }
    return sys, names, aux


def gcrs_pars_mp(case: str) -> list:
    """Parameter values (mpmath) of `build_gcrs_system`: all five (heyoka takes unused ones)."""
    return [gm_m("earth"), gm_m("moon"), gm_m("sun"), J2 * gm_m("earth") * R_EARTH_M**2, spin_m2() / 2]
