"""One heyoka integration of the joint system, with R extrema and g(u,u)+1.

Works for three floating-point types: float64, heyoka real128 (113-bit
quad) and heyoka real (MPFR, any precision).  Results are returned as
mpmath numbers so the caller can difference runs of different types.
"""

from __future__ import annotations

import time

import heyoka as hy
import mpmath as mp
import numpy as np

import heyoka_model as model


class FpType:
    """Conversions between mpmath and one heyoka floating-point type."""

    def __init__(self, name: str, prec_bits: int = 0):
        self.name = name
        self.prec_bits = prec_bits
        self.kwargs = {}
        if name == "float64":
            self.hy_type = float
            self.bits = 53
        elif name == "real128":
            self.hy_type = hy.real128
            self.bits = 113
        elif name == "mpfr":
            self.hy_type = hy.real
            self.bits = prec_bits
            self.kwargs = {"prec": prec_bits}
        else:
            raise ValueError(f"unknown floating-point type {name!r}")

    def array(self, values) -> np.ndarray:
        if self.name == "float64":
            return np.array([float(mp.mpf(x)) for x in values], dtype=float)
        if self.name == "real128":
            return model.to_real128(values)
        digits = int(self.bits * 0.30103) + 10
        return np.array([hy.real(mp.nstr(mp.mpf(x), digits, strip_zeros=False), self.bits) for x in values])

    def scalar(self, value):
        return self.array([value])[0]

    @staticmethod
    def to_mp(x) -> mp.mpf:
        if isinstance(x, (float, np.floating)):
            return mp.mpf(float(x))
        return mp.mpf(str(x))


class ExtremaRecorder:
    """Non-terminal event callback at dR^2/dtau = 0: keeps tau and the dense state."""

    def __init__(self):
        self.hits = []

    def __call__(self, ta, tau, d_sgn):
        ta.update_d_output(tau)
        self.hits.append((tau, int(d_sgn), ta.d_output.copy()))


class StepMonitor:
    """Step callback: samples R^2 and g(u,u)+1 at n_sub points of every step."""

    def __init__(self, aux_cf, pars, n_sub: int):
        self.aux_cf = aux_cf
        self.pars = pars
        self.n_sub = n_sub
        self.prev = None
        self.max_constraint = 0.0
        self.r2_samples = []  # (tau, R^2) as floats, for a sampled cross-check

    def _sample(self, tau, state):
        c, r2, _ = self.aux_cf(state, pars=self.pars)
        self.max_constraint = max(self.max_constraint, abs(float(c)))
        self.r2_samples.append((float(tau), float(r2)))

    def __call__(self, ta):
        t1 = ta.time
        if self.prev is None:
            self.prev = t1 * 0
        t0 = self.prev
        for j in range(1, self.n_sub + 1):
            tj = t0 + (t1 - t0) * j / self.n_sub
            ta.update_d_output(tj)
            self._sample(tj, ta.d_output)
        self.prev = t1
        return True


def make_integrator(case: str, state_mp, fp: FpType, tol=None, events=True, metric: str = "paper"):
    """heyoka integrator of the case's joint system in the given type (``metric`` paper or gcrs).

    Returns (ta, aux_cf, pars, compile_wall_s).
    """
    if metric == "gcrs":
        sys, _names, aux = model.build_gcrs_system(case)
        pars = fp.array(model.gcrs_pars_mp(case))
    else:
        sys, _names, aux = model.build_system(case)
        pars = fp.array(model.pars_mp(case))
    kwargs = dict(fp.kwargs)
    if fp.name != "float64":
        kwargs["compact_mode"] = True
    if tol is not None:
        kwargs["tol"] = fp.scalar(tol)
    if events:
        kwargs["nt_events"] = [hy.nt_event(aux["half_dr2"], ExtremaRecorder(), fp_type=fp.hy_type)]
    t0 = time.perf_counter()
    ta = hy.taylor_adaptive(sys, fp.array(state_mp), pars=pars, fp_type=fp.hy_type, **kwargs)
    aux_cf = hy.cfunc(
        [aux["constraint"], aux["r2"], aux["half_dr2"]], vars=[v for v, _ in sys], fp_type=fp.hy_type, **fp.kwargs
    )
    return ta, aux_cf, pars, time.perf_counter() - t0


def geocentric(state_mp: list, metric: str = "paper") -> dict:
    """Geocentric satellite quantities from a full state (mpmath list; gcrs: already geocentric)."""
    xe = state_mp[8:11] if metric == "paper" else [mp.mpf(0)] * 3
    ve = state_mp[11:14] if metric == "paper" else [mp.mpf(0)] * 3
    u0 = state_mp[4]
    x_geo = [state_mp[1 + k] - xe[k] for k in range(3)]
    return {
        "t_m": state_mp[0],
        "x_geo_m": x_geo,
        "u": state_mp[4:8],
        "u_geo": [state_mp[5 + k] - ve[k] * u0 for k in range(3)],
        "x_earth_m": list(xe),
        "r_m": mp.sqrt(sum(v * v for v in x_geo)),
    }


def run(case: str, nominal: dict, de421: dict, fp: FpType, tol=None, n_sub: int = 16, metric: str = "paper") -> dict:
    """Integrate a case over [0, tau_end] and collect the reference quantities.

    Returns mpmath values: final geocentric state, R extrema (from heyoka's
    event detection on dR^2/dtau = 0 plus the two end points), max
    |g(u,u)+1| over the step ends and n_sub dense points per step, steps,
    wall time of the propagation.
    """
    initial = model.gcrs_initial_state_mp if metric == "gcrs" else model.initial_state_mp
    state0, info = initial(case, nominal, de421)
    ta, aux_cf, pars, compile_s = make_integrator(case, state0, fp, tol, events=True, metric=metric)
    monitor = StepMonitor(aux_cf, pars, n_sub)
    monitor._sample(ta.time, ta.state)
    tau_end = fp.scalar(nominal["tau_end_m"])
    t0 = time.perf_counter()
    res = ta.propagate_until(tau_end, callback=monitor)
    wall_s = time.perf_counter() - t0
    if str(res[0]) != "taylor_outcome.time_limit":
        raise RuntimeError(f"heyoka stopped early in case {case}: {res[0]}")
    final = [fp.to_mp(x) for x in ta.state]
    extrema = [(mp.mpf(0), geocentric(state0, metric)["r_m"], 0)]
    for tau, d_sgn, st in ta.nt_events[0].callback.hits:
        tau_mp = fp.to_mp(tau)
        if abs(tau_mp) <= nominal["tau_end_m"] * mp.mpf("1e-20"):
            continue  # dR^2/dtau = 0 holds at the circular start: already listed
        g = geocentric([fp.to_mp(x) for x in st], metric)
        extrema.append((tau_mp, g["r_m"], d_sgn))
    end = geocentric(final, metric)
    extrema.append((fp.to_mp(ta.time), end["r_m"], 0))
    i_max = max(range(len(extrema)), key=lambda i: extrema[i][1])
    i_min = min(range(len(extrema)), key=lambda i: extrema[i][1])
    sampled_r = [np.sqrt(r2) for _, r2 in monitor.r2_samples]
    return {
        "case": case,
        "u0": info["u0"],
        "phi0": info["phi0"],
        "final": end,
        "extrema": extrema,
        "r_max": extrema[i_max][1],
        "tau_r_max": extrema[i_max][0],
        "r_min": extrema[i_min][1],
        "tau_r_min": extrema[i_min][0],
        "sampled_r_max": max(sampled_r),
        "sampled_r_min": min(sampled_r),
        "max_abs_constraint": monitor.max_constraint,
        "steps": int(res[3]),
        "order": int(ta.order),
        "tol": fp.to_mp(ta.tol),
        "wall_s": wall_s,
        "compile_s": compile_s,
    }


def timed_final_state(case: str, nominal: dict, de421: dict, fp: FpType, tol=None, repeats=3):
    """Plain propagation (no events, no callback): wall times and final state.

    Returns (geocentric final state (mpmath), list of (wall_s, cpu_s), steps).
    """
    state0, _ = model.initial_state_mp(case, nominal, de421)
    walls = []
    for _ in range(repeats):
        ta, _, _, _ = make_integrator(case, state0, fp, tol, events=False)
        tau_end = fp.scalar(nominal["tau_end_m"])
        t0, c0 = time.perf_counter(), time.process_time()
        res = ta.propagate_until(tau_end)
        walls.append((time.perf_counter() - t0, time.process_time() - c0))
    return geocentric([fp.to_mp(x) for x in ta.state]), walls, int(res[3])


def position_difference_m(a: dict, b: dict) -> mp.mpf:
    """|x_geo(a) - x_geo(b)| in metres at tau_end."""
    return mp.sqrt(sum((a["x_geo_m"][k] - b["x_geo_m"][k]) ** 2 for k in range(3)))
