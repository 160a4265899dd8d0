"""The whole paper as stages in one output directory (the engine of ``rps-rs paper``).

Stages, in order (see :data:`STAGES`): the Appendix A table; the
radial-distance figures (Figs. 1-6); U-error maps on the Earth-radius sphere
at t = 11, 13, ..., 25 h (Figs. 8-9); maps at t = 19 h on spheres of
1.5e4, 3e4 and 5e4 km with grey above 50 and 100 km (Fig. 10); the
celestial sphere of the user with the largest Δ_d on the 3e4 km sphere
(Fig. 11). Then ``report.md`` and ``provenance.json``.

The solvers are injected through :class:`PaperSolvers`; a stage whose
callables are missing is reported as not run (with the reason) and nothing
is invented for it. Completed stages are skipped on a rerun with the same
directory and parameters; SIGINT/SIGTERM stop cleanly without partial files.
"""

from __future__ import annotations

import functools
import json
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np

from .._core import __version__
from ..constants import R_EARTH_M, R_GALILEO_M
from ..io import outputs, provenance, stages
from ..maps import pipeline as maps
from ..maps import users
from . import appendix_a, celestial, gcrs_section, radial_figures, report

if TYPE_CHECKING:
    from ..maps.solvers import RealSolvers

__all__ = ["STAGES", "MapSpec", "PaperConfig", "PaperSolvers", "StageReport", "run_paper", "PAPER_FIG11_JACOBIAN"]

#: The Jacobian the paper quotes for its Fig. 11 user.
PAPER_FIG11_JACOBIAN = -6.7e-2
#: (name, title, callables of PaperSolvers it needs).
STAGES = (
    ("appendix-a", "Appendix A: accelerations on a Galileo satellite", ()),
    ("radial-figures", "Figs. 1-6: radial distance over two periods", ("radial_distance",)),
    ("maps-earth", "Figs. 8-9: U-error maps on the Earth-radius sphere", ("build_worldlines", "compute")),
    ("maps-t19", "Fig. 10: U-error maps at t = 19 h on three spheres", ("build_worldlines", "compute")),
    (
        "fig11",
        "Fig. 11: celestial sphere of the user with the largest U-error",
        ("build_worldlines", "compute", "emission_positions"),
    ),
)


@dataclass(frozen=True)
class MapSpec:
    """One map of the paper.

    Attributes
    ----------
    key : str
        Its directory under ``maps/``.
    figure : int
        The paper's figure number (8, 9 or 10).
    t_hours : float
        Users' time after the epoch, hours.
    radius_km : float
        Radius of the users' sphere, km.
    cutoff_km : float or None
        Grey above this Delta_d, km (None: no cut-off).
    """

    key: str
    figure: int
    t_hours: float
    radius_km: float
    cutoff_km: float | None


@dataclass(frozen=True)
class PaperConfig:
    """What to reproduce; the defaults are the paper's (a reduced run changes them, e.g. ``nside=4``).

    Attributes
    ----------
    nside : int
        HEALPix Nside of every map.
    satellites : tuple of int
        The four Galileo satellites.
    case : str
        Perturbation case of the perturbed world lines.
    direction : str
        ``"paper"`` or ``"receiver"``.
    earth_times_h : tuple of float
        Times of the maps on the Earth-radius sphere (Figs. 8-9), hours.
    t19_spheres : tuple of (float, float or None)
        (radius_km, cutoff_km) of the t = 19 h maps (Fig. 10).
    fig11_radius_km : float
        Sphere whose worst user Fig. 11 shows, km.
    radial_figures : tuple of RadialFigure
        Which of Figs. 1-6 to draw.
    pdf : bool
        Also write PDFs.
    chunk_size : int
        Users per solver call.
    """

    nside: int = 16
    satellites: tuple = (2, 5, 20, 23)
    case: str = "all"
    direction: str = "paper"
    earth_times_h: tuple = (11.0, 13.0, 15.0, 17.0, 19.0, 21.0, 23.0, 25.0)
    t19_spheres: tuple = ((15000.0, None), (30000.0, 50.0), (50000.0, 100.0))
    fig11_radius_km: float = 30000.0
    radial_figures: tuple = radial_figures.FIGURES
    pdf: bool = True
    chunk_size: int = 1024

    def maps(self) -> list[MapSpec]:
        """The maps of Figs. 8-10 in order.

        Returns
        -------
        list of MapSpec
        """
        earth_km = R_EARTH_M / 1000.0
        out = [MapSpec(f"earth_t{t:04.1f}h", 8 if t < 19 else 9, t, earth_km, None) for t in self.earth_times_h]
        out += [MapSpec(f"t19_r{r:g}km", 10, 19.0, r, c) for r, c in self.t19_spheres]
        return out

    def validate(self) -> None:
        """Check every setting before any work.

        Raises
        ------
        ValueError
            Naming the bad setting.
        """
        users.validate_nside(self.nside)
        maps.validate_satellites(self.satellites)
        maps.validate_case(self.case)
        maps.validate_direction(self.direction)
        for spec in self.maps():
            users.validate_t_hours(spec.t_hours)
            maps.validate_radius_km(spec.radius_km)
            maps.validate_cutoff_km(spec.cutoff_km)


@dataclass(frozen=True)
class PaperSolvers:
    """The callables behind the stages; None where not available (the stage is then not run).

    ``radial_distance`` and ``radial_extrema`` (optional: refined R_max -
    R_min for the table and legends): see :mod:`rps_rs.paper.radial_figures`. ``build_worldlines``
    and ``compute``: see :mod:`rps_rs.maps.pipeline`. ``emission_positions(event_dd,
    satellites=..., t_hours=...) -> (4, 3)``: the nominal emission
    positions (m) of the four satellites seen from a (4, 2) user event.
    ``motion``: "prograde" or "retrograde" (said in the report; "" if unknown).
    ``description``: one paragraph for the report (world lines, solvers,
    prograde or retrograde constellation). ``ephemeris_path``: the SPK file.
    """

    radial_distance: Callable | None = None
    radial_extrema: Callable | None = None
    build_worldlines: Callable | None = None
    compute: Callable | None = None
    emission_positions: Callable | None = None
    codes: maps.StatusCodes = field(default_factory=maps.StatusCodes)
    description: str = ""
    motion: str = ""
    ephemeris_path: str | None = None
    solver_tag: str | None = None
    #: ``orbit_summary(case, metric) -> dict`` and GCRS world lines for the section
    #: "The paper's model and the GCRS metric" (:mod:`rps_rs.paper.gcrs_section`); None: no section.
    orbit_summary: Callable | None = None
    build_gcrs_worldlines: Callable | None = None

    @classmethod
    def from_real(cls, solvers: RealSolvers) -> PaperSolvers:
        """Every stage wired to the Rust solvers of :class:`~rps_rs.maps.solvers.RealSolvers`.

        Parameters
        ----------
        solvers : RealSolvers
            The settings shared by every stage (epoch, rtol, SPK file, direction of motion).

        Returns
        -------
        PaperSolvers
        """
        import dataclasses

        from ..maps.solvers import MAP_STATUS_CODES
        from ..worldlines.metric import metric_choice

        return cls(
            radial_distance=solvers.radial_distance,
            radial_extrema=solvers.radial_extrema,
            build_worldlines=solvers.build_worldlines,
            compute=solvers.compute,
            emission_positions=solvers.emission_positions,
            codes=MAP_STATUS_CODES,
            description=solvers.description(),
            motion="prograde" if solvers.prograde else "retrograde",
            ephemeris_path=solvers.ephemeris_path(),
            solver_tag=solvers.tag(),
            orbit_summary=solvers.orbit_summary,
            build_gcrs_worldlines=dataclasses.replace(solvers, metric=metric_choice("gcrs")).build_worldlines,
        )


@dataclass
class StageReport:
    """Outcome of a stage.

    Attributes
    ----------
    name, title : str
        The stage (see :data:`STAGES`).
    state : str
        ``"done"``, ``"skipped"`` (complete from an earlier run) or ``"not run"``.
    wall_s : float
        Wall time, s.
    files : list
        Files written, relative to the output directory.
    data : dict
        Results for the report.
    reason : str
        Why the stage was not run.
    """

    name: str
    title: str
    state: str
    wall_s: float = 0.0
    files: list = field(default_factory=list)
    data: dict = field(default_factory=dict)
    reason: str = ""


class _Bars:
    """Rich progress bars on stderr: one for the stages, one per stage's items, one per map's users."""

    def __init__(self, enabled: bool):
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self.progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=Console(stderr=True),
            disable=not enabled,
        )

    def __enter__(self):
        self.progress.__enter__()
        return self

    def __exit__(self, *exc):
        return self.progress.__exit__(*exc)

    def task(self, description: str, total: int):
        return self.progress.add_task(description, total=total)

    def set(self, task, completed: int, total: int | None = None) -> None:
        self.progress.update(task, completed=completed, total=total)

    def done(self, task) -> None:
        self.progress.remove_task(task)


def _tag(solvers: PaperSolvers, *fns) -> str:
    return solvers.solver_tag or " + ".join(
        f"{getattr(f, '__module__', '?')}.{getattr(f, '__qualname__', '?')}" for f in fns
    )


def _stage_appendix_a(job, solvers, config, bars) -> StageReport:
    table = appendix_a.appendix_a_table()

    def body(st):
        st.write_json("tables/appendix_a.json", table)
        st.write_text("tables/appendix_a.md", appendix_a.as_markdown(appendix_a.appendix_a_rows()))

    out = job.run_stage("appendix-a", {"rps_rs": __version__, "inputs": table["inputs"]}, body)
    return StageReport(
        "appendix-a", STAGES[0][1], "skipped" if out.skipped else "done", out.wall_s, out.files, {"rows": table["rows"]}
    )


def _stage_radial(job, solvers, config, bars) -> StageReport:
    figs = config.radial_figures
    needed = radial_figures.curves_needed(figs)
    extrema_fn = solvers.radial_extrema
    params = {
        "figures": [f.stem for f in figs],
        "pdf": config.pdf,
        "solver": _tag(solvers, solvers.radial_distance),
        "extrema": None if extrema_fn is None else _tag(solvers, extrema_fn),
    }

    def body(st):
        task = bars.task("radial curves", len(needed))
        curves = radial_figures.compute_curves(solvers.radial_distance, needed, lambda i, n: bars.set(task, i))
        bars.done(task)
        extrema = None if extrema_fn is None else radial_figures.compute_extrema(extrema_fn, needed)
        spreads = None if extrema is None else {k: e["r_max_minus_r_min_m"] for k, e in extrema.items()}
        for f in figs:
            png = st.path(f"figures/{f.stem}.png")
            pdf = st.path(f"figures/{f.stem}.pdf") if config.pdf else None
            radial_figures.draw_radial_figure(f, curves, png, pdf, spreads=spreads)
            st.adopt(f"figures/{f.stem}.png")
            if pdf is not None:
                st.adopt(f"figures/{f.stem}.pdf")
        rows = [
            {
                "case": c,
                "radius_km": r / 1000.0,
                "spread_m": radial_figures.spread_m(curves[(c, r)][1]) if spreads is None else spreads[(c, r)],
                "sampled_spread_m": radial_figures.spread_m(curves[(c, r)][1]),
                "n_samples": int(curves[(c, r)][1].size),
                "refined": spreads is not None,
                "paper_spread_m": radial_figures.PAPER_SPREAD_GALILEO_M.get(c) if r == R_GALILEO_M else None,
            }
            for c, r in needed
        ]
        st.write_json("tables/radial_spread.json", rows)
        arrays = {
            f"{c}@{r / 1000:g}km_{q}": a for (c, r), pair in curves.items() for q, a in zip(("tau_s", "r_m"), pair)
        }
        st.write("tables/radial_curves.npz", lambda tmp: np.savez(tmp, **arrays))

    out = job.run_stage("radial-figures", params, body)
    spreads = json.loads((job.path / "tables/radial_spread.json").read_text())
    return StageReport(
        "radial-figures",
        STAGES[1][1],
        "skipped" if out.skipped else "done",
        out.wall_s,
        out.files,
        {"spread": spreads, "figures": [(f.number, f.stem, f.title) for f in figs]},
    )


def _run_maps(job, solvers, config, bars, specs, name, title) -> StageReport:
    t0 = time.perf_counter()
    task = bars.task(name, len(specs))
    results, all_skipped = [], True
    for i, spec in enumerate(specs):
        users_task = bars.task(f"  {spec.key}", 12 * config.nside**2)
        run = maps.uerror_map(
            config.nside,
            spec.radius_km,
            spec.t_hours,
            config.satellites,
            config.case,
            config.direction,
            spec.cutoff_km,
            job.path / "maps" / spec.key,
            solvers.compute,
            build_worldlines=solvers.build_worldlines,
            codes=solvers.codes,
            chunk_size=config.chunk_size,
            on_chunk=functools.partial(bars.set, users_task),
            pdf=config.pdf,
            solver_tag=solvers.solver_tag,
        )
        bars.done(users_task)
        bars.set(task, i + 1)
        all_skipped &= run.skipped
        jac = np.abs(np.load(run.out_dir / "jacobian.npy"))
        jac_stats = (
            {"abs_j_median": float(np.nanmedian(jac)), "abs_j_min": float(np.nanmin(jac))}
            if np.any(np.isfinite(jac))
            else {"abs_j_median": None, "abs_j_min": None}
        )
        results.append({"spec": spec, "summary": run.summary, "png": f"maps/{spec.key}/map.png", **jac_stats})
    bars.done(task)
    return StageReport(
        name,
        title,
        "skipped" if all_skipped else "done",
        time.perf_counter() - t0,
        [r["png"] for r in results],
        {"maps": results},
    )


def _stage_maps_earth(job, solvers, config, bars) -> StageReport:
    specs = [s for s in config.maps() if s.figure in (8, 9)]
    rep = _run_maps(job, solvers, config, bars, specs, "maps-earth", STAGES[2][1])
    by_t = {m["spec"].t_hours: m for m in rep.data["maps"]}
    if 11.0 in by_t and 25.0 in by_t:  # one Galileo period apart: the paper says the maps are almost alike
        a, b = (np.log(np.load(job.path / "maps" / by_t[t]["spec"].key / "delta_d_m.npy")) for t in (11.0, 25.0))
        ok = np.isfinite(a) & np.isfinite(b)
        rep.data["corr_log_d_11h_25h"] = float(np.corrcoef(a[ok], b[ok])[0, 1]) if ok.sum() > 2 else None
    return rep


def _stage_maps_t19(job, solvers, config, bars) -> StageReport:
    specs = [s for s in config.maps() if s.figure == 10]
    return _run_maps(job, solvers, config, bars, specs, "maps-t19", STAGES[3][1])


def _stage_fig11(job, solvers, config, bars) -> StageReport:
    spec = next((s for s in config.maps() if s.figure == 10 and s.radius_km == config.fig11_radius_km), None)
    title = STAGES[4][1]
    if spec is None or not (job.path / "maps" / spec.key / "summary.json").exists():
        return StageReport("fig11", title, "not run", reason=f"no complete map at {config.fig11_radius_km:g} km")
    src = job.path / "maps" / spec.key
    d_m = np.load(src / "delta_d_m.npy")
    if not np.any(np.isfinite(d_m)):
        return StageReport("fig11", title, "not run", reason=f"no user was solved on the {spec.radius_km:g} km sphere")
    params = {
        "map": stages.sha256_file(src / "delta_d_m.npy"),
        "jacobian": stages.sha256_file(src / "jacobian.npy"),
        "pdf": config.pdf,
        "solver": _tag(solvers, solvers.emission_positions),
    }
    pixel = int(np.nanargmax(d_m))
    jac = float(np.load(src / "jacobian.npy")[pixel])
    vt_map = float(np.load(src / "tetra_volume.npy")[pixel])
    crowd = users.healpix_users(config.nside, spec.radius_km * 1000.0, spec.t_hours)

    def body(st):
        emission = np.asarray(
            solvers.emission_positions(
                crowd.events_dd[pixel], satellites=tuple(config.satellites), t_hours=spec.t_hours
            ),
            dtype=np.float64,
        )
        png = st.path("figures/fig11_celestial_sphere.png")
        pdf = st.path("figures/fig11_celestial_sphere.pdf") if config.pdf else None
        fig_title = (
            f"satellites {', '.join(str(s) for s in config.satellites)}, case {config.case}, "
            f"t = {spec.t_hours:g} h, R = {spec.radius_km:g} km\npixel {pixel}, "
            f"Δ_d = {d_m[pixel] / 1000:.4g} km"
        )
        drawn = celestial.celestial_sphere_figure(
            crowd.events_m[pixel, 1:],
            emission,
            png,
            pdf_path=pdf,
            labels=list(config.satellites),
            title=fig_title,
            jacobian=jac,
        )
        st.adopt("figures/fig11_celestial_sphere.png")
        if pdf is not None:
            st.adopt("figures/fig11_celestial_sphere.pdf")
        st.write_json(
            "tables/fig11.json",
            {
                "pixel": pixel,
                "radius_km": spec.radius_km,
                "t_hours": spec.t_hours,
                "user_position_m": crowd.events_m[pixel, 1:].tolist(),
                "emission_positions_m": emission.tolist(),
                "delta_d_km": float(d_m[pixel] / 1000.0),
                "jacobian": jac,
                "paper_jacobian": PAPER_FIG11_JACOBIAN,
                "tetra_volume_map": vt_map,
                "tetra_volume_figure": drawn["tetra_volume"],
            },
        )

    out = job.run_stage("fig11", params, body)
    data = json.loads((job.path / "tables/fig11.json").read_text())
    return StageReport("fig11", title, "skipped" if out.skipped else "done", out.wall_s, out.files, data)


_RUNNERS = {
    "appendix-a": _stage_appendix_a,
    "radial-figures": _stage_radial,
    "maps-earth": _stage_maps_earth,
    "maps-t19": _stage_maps_t19,
    "fig11": _stage_fig11,
}


def run_paper(
    out_dir,
    solvers: PaperSolvers = PaperSolvers(),
    config: PaperConfig = PaperConfig(),
    *,
    progress: bool = True,
    command=None,
) -> list[StageReport]:
    """Reproduce the paper into ``out_dir``, stage by stage.

    Writes ``report.md`` (every figure embedded, every table with the paper's value beside
    ours) and ``provenance.json`` (versions, git commit, parameters, ephemeris file, wall time
    per stage) at the end of every run.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output directory (created if missing); completed stages in it are skipped.
    solvers : PaperSolvers, optional
        The callables of the stages (default none: every stage but Appendix A is not run).
    config : PaperConfig, optional
        What to reproduce (default: the paper's).
    progress : bool, optional
        Rich progress bars on stderr.
    command : list of str or None, optional
        The command line, recorded in the provenance.

    Returns
    -------
    list of StageReport
        One per stage, in order.

    Raises
    ------
    ValueError
        For a bad configuration (before any work).
    rps_rs.OutputError
        For an unusable directory (before any work).
    KeyboardInterrupt
        On Ctrl-C or SIGTERM; only complete files are left behind.
    """
    config.validate()
    npix = 12 * config.nside**2
    job = stages.JobDir(out_dir, min_free_bytes=len(config.maps()) * (npix * 64 + 4 * 2**20) + 32 * 2**20)
    reports = []
    with outputs.signals_as_keyboard_interrupt(), _Bars(progress) as bars:
        overall = bars.task("paper", len(STAGES))
        for i, (name, title, needs) in enumerate(STAGES):
            missing = [n for n in needs if getattr(solvers, n) is None]
            if missing:
                reports.append(
                    StageReport(
                        name, title, "not run", reason=f"needs {', '.join(missing)} (not wired into this build)"
                    )
                )
            else:
                reports.append(_RUNNERS[name](job, solvers, config, bars))
            bars.set(overall, i + 1)
        section = None
        if solvers.orbit_summary is not None and solvers.build_gcrs_worldlines is not None and solvers.compute:
            # beside the stages (not in provenance.json's list, so the paper model's files keep their bytes)
            section = gcrs_section.section_lines(
                gcrs_section.run_gcrs_stage(
                    job,
                    config,
                    solvers.orbit_summary,
                    solvers.build_gcrs_worldlines,
                    solvers.compute,
                    _tag(solvers, solvers.orbit_summary, solvers.build_gcrs_worldlines) + " gcrs",
                )
            )
        outputs.write_text_atomic(
            job.path / "report.md",
            report.paper_report(reports, config, solvers.description, solvers.motion, extra=section),
        )
        provenance.write_provenance(
            job.path / "provenance.json",
            command=command,
            ephemeris_path=solvers.ephemeris_path,
            parameters={
                "nside": config.nside,
                "satellites": list(config.satellites),
                "case": config.case,
                "direction": config.direction,
                "earth_times_h": list(config.earth_times_h),
                "t19_spheres_km": [[r, c] for r, c in config.t19_spheres],
                "solvers": solvers.description,
            },
            stages=[
                {"name": r.name, "skipped": r.state != "done", "wall_s": r.wall_s, "state": r.state, "reason": r.reason}
                for r in reports
            ],
        )
    return reports
