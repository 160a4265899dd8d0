//! Physical constants of the paper preset (shared/design/paper-preset.md),
//! SI; in the equations c = 1, so times and GM are carried in metres.

use crate::dd::DD;

/// Speed of light, m/s (exact).
pub const C_M_S: f64 = 299_792_458.0;
/// GM of the Earth, m^3/s^2 (preset).
pub const GM_EARTH_M3_S2: f64 = 3.986004418e14;
/// GM of the Moon, m^3/s^2 (preset).
pub const GM_MOON_M3_S2: f64 = 4.902800066e12;
/// GM of the Sun, m^3/s^2 (preset).
pub const GM_SUN_M3_S2: f64 = 1.32712440041e20;
/// GM of Venus, of the Mars system and of the Jupiter system, m^3/s^2, the
/// values of the JPL ephemerides DE440/DE441 (Park et al. 2021, AJ 161, 105,
/// Table 8: 324858.592000, 42828.375816 and 126712764.100000 km^3/s^2); only
/// the GCRS metric's tidal potential (`--bodies`) and the bodies' motion use them.
pub const GM_VENUS_M3_S2: f64 = 3.248_585_92e14;
pub const GM_MARS_SYSTEM_M3_S2: f64 = 4.282_837_581_6e13;
pub const GM_JUPITER_SYSTEM_M3_S2: f64 = 1.267_127_641e17;
/// Equatorial radius of the Earth, the J2 reference radius, m (preset).
pub const R_EARTH_M: f64 = 6_378_137.0;
/// Second zonal harmonic of the Earth (preset); axis = frame z axis.
pub const J2_EARTH: f64 = 1.08263e-3;

/// c^2 exactly, as a double-double (c^2 = 89 875 517 873 681 764 needs 57 bits).
pub fn c2() -> DD {
    DD::from_prod(C_M_S, C_M_S)
}

/// GM / c^2 in metres, in double-double.
pub fn gm_m(gm_m3_s2: f64) -> DD {
    DD::from_f64(gm_m3_s2) / c2()
}

/// Degrees to radians in double-double.
pub fn deg(x: f64) -> DD {
    DD::from_f64(x) * DD::PI / 180.0
}

/// Newtonian constant of gravitation, m^3 kg^-1 s^-2 (CODATA 2018); used
/// only to turn the Earth's spin into metres (GCRS metric).
pub const G_SI: f64 = 6.674_30e-11;
/// Polar moment of inertia of the Earth, kg m^2 (C = 8.0365e37; Yoder 1995,
/// AGU Reference Shelf 1 "Global Earth Physics", Table 5).
pub const C_EARTH_KG_M2: f64 = 8.0365e37;
/// Mean rotation rate of the Earth, rad/s (IERS Conventions 2010, Table 1.1).
pub const OMEGA_EARTH_RAD_S: f64 = 7.292_115e-5;

/// G S / c^3 in m^2 for the Earth's spin S = C omega (along the frame's z
/// axis, the preset's J2 axis): about 1.45e-2 m^2. S / M_E = 9.8e8 m^2/s,
/// the value of the IERS Conventions 2010, eq. 10.12 (Lense-Thirring term).
pub fn earth_spin_m2() -> DD {
    DD::from_prod(G_SI, C_EARTH_KG_M2) * OMEGA_EARTH_RAD_S / (c2() * C_M_S)
}

/// EGM2008 (Pavlis et al. 2012, J. Geophys. Res. 117, B04406), tide-free:
/// reference radius (m) and the fully normalised zonal coefficients
/// C̄_n0 for n = 3..6, as published by NGA (EGM2008_to2190_TideFree).
pub const EGM2008_A_M: f64 = 6_378_136.3;
pub const EGM2008_C_BAR_N0: [(u8, f64); 4] =
    [(3, 9.57161207093473e-7), (4, 5.39965866638991e-7), (5, 6.86702913736681e-8), (6, -1.49953927978527e-7)];

/// Highest zonal degree the GCRS metric takes (`--zonal N`, N in 2..=6).
pub const MAX_ZONAL: u8 = 6;

/// The unnormalised zonal harmonic J_n = -sqrt(2n + 1) C̄_n0 of EGM2008, n = 3..6.
pub fn egm2008_j(n: u8) -> Option<DD> {
    EGM2008_C_BAR_N0.iter().find(|(k, _)| *k == n).map(|&(_, c)| -(DD::from(2.0 * n as f64 + 1.0).sqrt() * c))
}
