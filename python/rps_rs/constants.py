"""Physical constants of the paper preset, SI units.

The same values as ``rust/src/constants.rs`` (a test reads that file and
compares), for the Python side: user events, the Appendix A table, map
titles. In the solvers c = 1: times are metres of light travel.
"""

from __future__ import annotations

__all__ = [
    "C_M_S",
    "GM_EARTH_M3_S2",
    "GM_MOON_M3_S2",
    "GM_SUN_M3_S2",
    "GM_VENUS_M3_S2",
    "GM_MARS_SYSTEM_M3_S2",
    "GM_JUPITER_SYSTEM_M3_S2",
    "R_EARTH_M",
    "J2_EARTH",
    "G_SI",
    "C_EARTH_KG_M2",
    "OMEGA_EARTH_RAD_S",
    "AU_M",
    "SECONDS_PER_HOUR",
    "GALILEO_SATELLITES",
    "R_GALILEO_M",
]

#: Speed of light, m/s (exact by definition of the metre).
C_M_S = 299_792_458.0
#: GM of the Earth, m^3/s^2 (preset).
GM_EARTH_M3_S2 = 3.986004418e14
#: GM of the Moon, m^3/s^2 (preset).
GM_MOON_M3_S2 = 4.902800066e12
#: GM of the Sun, m^3/s^2 (preset).
GM_SUN_M3_S2 = 1.32712440041e20
#: GM of Venus, of the Mars system and of the Jupiter system, m^3/s^2: DE440/DE441 (Park et al. 2021,
#: AJ 161, 105, Table 8); only the GCRS metric's ``bodies=`` use them.
GM_VENUS_M3_S2 = 3.24858592e14
GM_MARS_SYSTEM_M3_S2 = 4.2828375816e13
GM_JUPITER_SYSTEM_M3_S2 = 1.267127641e17
#: Equatorial radius of the Earth, the J2 reference radius, m (preset).
R_EARTH_M = 6_378_137.0
#: Second zonal harmonic of the Earth (preset); symmetry axis = frame z axis.
J2_EARTH = 1.08263e-3
#: Newtonian constant of gravitation, m^3 kg^-1 s^-2 (CODATA 2018); only for the Earth's spin (GCRS metric).
G_SI = 6.674_30e-11
#: Polar moment of inertia of the Earth, kg m^2 (Yoder 1995); the spin S = C omega along z (GCRS metric).
C_EARTH_KG_M2 = 8.0365e37
#: Mean rotation rate of the Earth, rad/s (IERS Conventions 2010).
OMEGA_EARTH_RAD_S = 7.292_115e-5
#: Astronomical unit, m (IAU 2012, exact); the preset uses it only for Appendix A.
AU_M = 149_597_870_700.0
#: Seconds in one hour of coordinate time.
SECONDS_PER_HOUR = 3600.0
#: Nominal Galileo orbit radius of the preset, m (the radius of Figs. 1-2 and of the maps' satellites).
R_GALILEO_M = 29_600_318.0
#: Galileo satellite numbers of the preset constellation (Walker 56:27/3/1).
GALILEO_SATELLITES = range(1, 28)
#: EGM2008's reference radius (m), the scale of its zonal terms J3..J6 in the GCRS metric.
EGM2008_A_M = 6_378_136.3
