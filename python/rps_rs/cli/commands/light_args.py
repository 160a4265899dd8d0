"""Flags of the light model, shared by ``rps-rs map`` and ``rps-rs track``."""

from __future__ import annotations


def add_light(p, default_note: str) -> None:
    p.add_argument(
        "--light",
        default=None,
        help="light of XT and TX: minkowski (flat light cones, " + default_note + ") or shapiro (the light cones "
        "of the GCRS metric to first order: the Shapiro delay of --shapiro-bodies)",
    )
    p.add_argument(
        "--shapiro-bodies",
        default="earth",
        help="with --light shapiro: earth (default, 2 GM_E ln((r_A + r + rho) / (r_A + r - rho))) or earth,sun "
        "(+ the Sun's tidal delay, the Sun from DE421 at the users' time)",
    )


def light_from(args, shapiro_implied: bool = False):
    """The Light of the flags (None when --light is not given), validated before any work."""
    from ...positioning.light import Light, parse_shapiro_bodies

    bodies = parse_shapiro_bodies(args.shapiro_bodies)
    light = None if args.light is None else Light(args.light, bodies)
    if args.shapiro_bodies != "earth" and (light is None or light.is_minkowski) and not shapiro_implied:
        raise ValueError(f"--shapiro-bodies {args.shapiro_bodies} needs --light shapiro")
    return light
