//! Visibility of satellites from receivers: elevation above the receiver's
//! ellipsoidal horizon and Earth occultation of the line of sight, in
//! float64 with nalgebra (rotation matrices, local east-north-up frames).
//!
//! Frames: emission points arrive in the geocentric frame of the world lines
//! (GCRS axes) and are rotated into the Earth-fixed frame (ITRS) by the
//! receiver's celestial-to-terrestrial matrix `C2T` (`r_ITRS = C2T r_GCRS`,
//! as `erfa.c2t06a` returns it), where the Earth is the WGS84 ellipsoid.
//!
//! Occultation: the straight segment from the emission point S to the
//! receiver R against the ellipsoid, by scaling the axes to a unit sphere
//! (x/a, y/a, z/b). A receiver below the ellipsoid (negative height) tests
//! against the homothetic ellipsoid through itself, so that it is never
//! "inside the Earth"; above the ellipsoid the WGS84 ellipsoid itself is
//! used. The part of the segment within `RECEIVER_TOL_M` of R is excluded:
//! R is on (or above) the surface, and the rounding of its float64 position
//! must not make every grazing ray look occulted (see `RECEIVER_TOL_M`).

use crate::position::status::Status;
use nalgebra::{Matrix3, Vector3};

/// WGS84 semi-major axis, m.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS84 semi-minor axis, m.
pub const WGS84_B_M: f64 = WGS84_A_M * (1.0 - WGS84_F);

/// Length of the segment next to the receiver that the occultation test
/// ignores, m. The rounding it must cover: the receiver's position is
/// known to ~1e-9 m (float64 at 6.4e6 m) and the chord computed for a ray
/// leaving the surface has an error ~1e-8 m for segments up to 1e8 m
/// (a few ulp of |S - R|); 1 mm is 1e5 times that. What it costs: a ray
/// below the horizon by an angle e crosses the Earth along a chord of
/// 2 rho sin(e) (rho ~ 6.4e6 m), so only rays within 8e-11 rad
/// (5e-9 degrees) below the horizon count as clear, far inside any
/// refraction or elevation mask.
pub const RECEIVER_TOL_M: f64 = 1e-3;

/// Rows east, north, up of the local frame at geodetic latitude `lat` and
/// longitude `lon` (radians); up is the ellipsoid normal.
pub fn enu_frame(lat: f64, lon: f64) -> Matrix3<f64> {
    let (sp, cp) = lat.sin_cos();
    let (sl, cl) = lon.sin_cos();
    Matrix3::new(-sl, cl, 0.0, -sp * cl, -sp * sl, cp, cp * cl, cp * sl, sp)
}

/// One receiver: ITRS position (m), its east-north-up frame and the
/// celestial-to-terrestrial matrix of its instant.
#[derive(Clone, Copy, Debug)]
pub struct Receiver {
    pub itrs: Vector3<f64>,
    pub enu: Matrix3<f64>,
    pub c2t: Matrix3<f64>,
    /// Every entry above is finite (checked once, not per emission point).
    finite: bool,
}

impl Receiver {
    pub fn new(itrs: [f64; 3], lat: f64, lon: f64, c2t: [[f64; 3]; 3]) -> Receiver {
        let (itrs, enu, c2t) = (Vector3::from(itrs), enu_frame(lat, lon), Matrix3::from_fn(|i, j| c2t[i][j]));
        let finite = itrs.iter().chain(enu.iter()).chain(c2t.iter()).all(|v| v.is_finite());
        Receiver { itrs, enu, c2t, finite }
    }

    fn finite(&self) -> bool {
        self.finite
    }

    /// The point `s_gcrs` in the Earth-fixed frame, and its offset from the
    /// receiver in the local east-north-up frame.
    fn local(&self, s_gcrs: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let s = self.c2t * s_gcrs;
        (s, self.enu * (s - self.itrs))
    }
}

/// Elevation (degrees) of a local east-north-up offset `d`.
fn elevation_deg(d: &Vector3<f64>) -> f64 {
    d[2].atan2(d[0].hypot(d[1])).to_degrees()
}

/// Visibility of one emission point from one receiver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sight {
    /// Elevation above the ellipsoidal horizon, degrees (NaN if not finite).
    pub elevation_deg: f64,
    /// Azimuth from north through east, degrees in [0, 360) (NaN if not finite).
    pub azimuth_deg: f64,
    /// The segment from the emission point to the receiver clears the Earth.
    pub clears: bool,
    /// `clears`, and (with a mask) the elevation is at least the mask.
    pub visible: bool,
    pub status: Status,
}

const NOT_FINITE: Sight =
    Sight { elevation_deg: f64::NAN, azimuth_deg: f64::NAN, clears: false, visible: false, status: Status::NotFinite };

/// Whether the segment from `s` to the receiver `r` (both ITRS, m) clears
/// the WGS84 ellipsoid, the neighbourhood `tol_m` of `r` excluded.
pub fn segment_clears(s: &Vector3<f64>, r: &Vector3<f64>, tol_m: f64) -> bool {
    let scale = Vector3::new(1.0 / WGS84_A_M, 1.0 / WGS84_A_M, 1.0 / WGS84_B_M);
    // receiver u, direction w towards the emission point, unit-sphere units;
    // g(sigma) = |u + sigma w|^2 - q^2 on sigma in [0, 1], sigma = 0 at R
    let u = r.component_mul(&scale);
    let w = (s - r).component_mul(&scale);
    let len_m = (s - r).norm();
    if len_m <= tol_m {
        return true;
    }
    let tol_sigma = tol_m / len_m;
    let uu = u.norm_squared();
    // q^2 = min(1, |u|^2): the homothetic ellipsoid through a receiver below the surface
    let c = (uu - 1.0).max(0.0);
    let b = u.dot(&w);
    let ww = w.norm_squared();
    if b >= 0.0 {
        // g grows from sigma = 0: the segment leaves the (convex) body at once
        return true;
    }
    if c == 0.0 {
        // R on the surface: g = sigma (ww sigma + 2 b), inside on (0, -2b/ww)
        return -2.0 * b / ww <= tol_sigma;
    }
    let disc = b * b - ww * c;
    if disc <= 0.0 {
        return true;
    }
    let q = -b + disc.sqrt();
    let (s1, s2) = (c / q, q / ww);
    // inside on (s1, s2); occulted when that meets (tol_sigma, 1]
    !(s1 < 1.0 && s2 > tol_sigma)
}

/// Elevation, azimuth and occultation of the emission point `s_gcrs` (m)
/// seen from `rx`; `mask_deg` None is the occultation-only mode (visible =
/// clears, for users off the Earth), Some(m) requires elevation >= m too.
pub fn sight(rx: &Receiver, s_gcrs: [f64; 3], mask_deg: Option<f64>) -> Sight {
    let s_gcrs = Vector3::from(s_gcrs);
    if !rx.finite() || !s_gcrs.iter().all(|v| v.is_finite()) {
        return NOT_FINITE;
    }
    let (s, d) = rx.local(&s_gcrs);
    let elevation_deg = elevation_deg(&d);
    let az = d[0].atan2(d[1]).to_degrees();
    let azimuth_deg = if az < 0.0 { az + 360.0 } else { az };
    let clears = segment_clears(&s, &rx.itrs, RECEIVER_TOL_M);
    let visible = clears
        && match mask_deg {
            None => true,
            Some(m) => elevation_deg >= m,
        };
    Sight { elevation_deg, azimuth_deg, clears, visible, status: Status::Ok }
}

/// Half-width of the band around the mask inside which `visible` takes the
/// elevation by atan2 as `sight` does, degrees: outside it the sine test
/// decides. Its float64 error, a few ulp of up / |d|, is an angle of ~ulp /
/// cos(elevation): ~1e-14 degrees, 1e7 times smaller than the band, for
/// masks up to `SINE_TEST_MAX_DEG`.
pub const MASK_BAND_DEG: f64 = 1e-7;

/// Masks beyond +-this many degrees are decided by atan2 alone: near the
/// zenith or nadir the sine is flat, an ulp of it is 1e-5 degrees at
/// 90 - 1e-5 degrees (cos ~2e-7), and 89.99 keeps the sine test's angle
/// error below 1e-11 degrees.
pub const SINE_TEST_MAX_DEG: f64 = 89.99;

/// An elevation mask with the sines `visible` compares against.
#[derive(Clone, Copy, Debug)]
pub struct Mask {
    deg: f64,
    /// sin(mask +- band), or None beyond `SINE_TEST_MAX_DEG` (atan2 decides).
    sines: Option<(f64, f64)>,
}

impl Mask {
    pub fn new(deg: f64) -> Mask {
        let (hi, lo) = (deg + MASK_BAND_DEG, deg - MASK_BAND_DEG);
        let sines = (deg.abs() <= SINE_TEST_MAX_DEG).then(|| (hi.to_radians().sin(), lo.to_radians().sin()));
        Mask { deg, sines }
    }
}

/// Distances |d| (m) the sine test takes: away from 0 (a point at the
/// receiver, whose atan2(0, 0) elevation is 0) and from float64 overflow
/// and underflow of the products; others go to atan2.
const SINE_TEST_RANGE_M: (f64, f64) = (1e-100, 1e100);

/// `sight(rx, s_gcrs, Some(mask)).visible`, the same bool, without the
/// angles where the sine of the elevation (up / |d|) is clear of the mask
/// by more than `MASK_BAND_DEG`, and without the occultation test below
/// the mask.
pub fn visible(rx: &Receiver, s_gcrs: [f64; 3], mask: &Mask) -> bool {
    let s_gcrs = Vector3::from(s_gcrs);
    if !rx.finite() || !s_gcrs.iter().all(|v| v.is_finite()) {
        return false;
    }
    let (s, d) = rx.local(&s_gcrs);
    let r = d.norm();
    let sines = mask.sines.filter(|_| r > SINE_TEST_RANGE_M.0 && r < SINE_TEST_RANGE_M.1);
    let above = match sines {
        Some((sin_hi, _)) if d[2] >= sin_hi * r => true,
        Some((_, sin_lo)) if d[2] < sin_lo * r => false,
        _ => elevation_deg(&d) >= mask.deg,
    };
    above && segment_clears(&s, &rx.itrs, RECEIVER_TOL_M)
}

/// Whether the elevation of the point `s_gcrs` (m) seen from `rx` may be
/// at least the angle whose sine is `sin_min`: sin(elevation) = up . d /
/// |d| with d the ITRS offset from the receiver, the same elevation `sight`
/// takes by atan2 (a screen with a margin: the two differ by a few ulp of
/// the angle). Non-finite input counts as may (a screen never hides).
pub fn may_rise_above(rx: &Receiver, s_gcrs: [f64; 3], sin_min: f64) -> bool {
    let d = rx.c2t * Vector3::from(s_gcrs) - rx.itrs;
    let up = rx.enu.row(2);
    let h = up[0] * d[0] + up[1] * d[1] + up[2] * d[2];
    // below the horizon with a minimum sine in (0, 1]: h < 0 <= sin_min |d| (+inf for an infinite |d|),
    // the same bool without the norm; a NaN h fails h < 0 and takes the full test
    if h < 0.0 && sin_min > 0.0 && sin_min <= 1.0 {
        return false;
    }
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN counts as may
    let may = !(h < sin_min * d.norm());
    may
}

#[cfg(test)]
mod tests {
    use super::*;

    const I3: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    fn equator_rx(h: f64) -> Receiver {
        Receiver::new([WGS84_A_M + h, 0.0, 0.0], 0.0, 0.0, I3)
    }

    /// Oracle: plane geometry at the equator/prime meridian, where up = +x,
    /// east = +y, north = +z.
    #[test]
    fn elevation_and_azimuth_at_the_equator() {
        let rx = equator_rx(0.0);
        let zenith = sight(&rx, [WGS84_A_M + 2e7, 0.0, 0.0], Some(0.0));
        assert!((zenith.elevation_deg - 90.0).abs() < 1e-12 && zenith.visible);
        let east45 = sight(&rx, [WGS84_A_M + 1e7, 1e7, 0.0], Some(0.0));
        assert!((east45.elevation_deg - 45.0).abs() < 1e-12, "{east45:?}");
        assert!((east45.azimuth_deg - 90.0).abs() < 1e-12);
        let north = sight(&rx, [WGS84_A_M + 1e6, 0.0, 1e7], Some(0.0));
        assert!(north.azimuth_deg.abs() < 1e-12);
        let masked = sight(&rx, [WGS84_A_M + 1e6, 1e7, 0.0], Some(10.0));
        assert!(masked.clears && !masked.visible && masked.elevation_deg < 10.0);
        // the antipode's sky: behind the Earth, occulted in both modes
        let behind = sight(&rx, [-WGS84_A_M - 2e7, 1e5, 0.0], None);
        assert!(!behind.clears && !behind.visible && behind.elevation_deg < -80.0);
    }

    /// Oracle: tangent rays. A receiver on the surface sees a point just
    /// above its horizon clear and one a little below it occulted; a
    /// receiver below the ellipsoid is not buried by the homothety.
    #[test]
    fn grazing_rays_and_receivers_below_the_surface() {
        for h in [0.0, -500.0, 300.0] {
            let rx = equator_rx(h);
            let r = WGS84_A_M + h;
            let above = sight(&rx, [r + 1.0, 2e7, 0.0], None);
            assert!(above.clears, "h {h}: {above:?}");
            // 1e-6 rad below the local horizon: chord ~ 2 rho 1e-6 = 13 m
            let below = sight(&rx, [r - 20.0, 2e7, 0.0], None);
            if h <= 0.0 {
                assert!(!below.clears, "h {h}: {below:?}");
            }
        }
        // a high receiver sees below its horizon, down to the Earth's limb
        let high = equator_rx(1e6);
        let limb_dip = (WGS84_A_M / (WGS84_A_M + 1e6)).acos(); // angle below horizon of the limb
        let d = 3e7;
        let ok = sight(&high, [WGS84_A_M + 1e6 - d * (0.9 * limb_dip).sin(), d * (0.9 * limb_dip).cos(), 0.0], None);
        let hidden =
            sight(&high, [WGS84_A_M + 1e6 - d * (1.1 * limb_dip).sin(), d * (1.1 * limb_dip).cos(), 0.0], None);
        assert!(ok.clears && ok.elevation_deg < 0.0 && !hidden.clears, "{ok:?} {hidden:?}");
    }

    /// Oracle: `sight`'s elevation (atan2) on random points, away from the
    /// threshold by more than 1e-9 degrees.
    #[test]
    fn the_elevation_screen_agrees_with_sight() {
        let mut st = 11u64;
        let mut u = || (crate::tests::splitmix64(&mut st) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        let rx = Receiver::new([4.0e6, 1.0e6, 4.8e6], 0.85, 0.24, [[0.6, 0.8, 0.0], [-0.8, 0.6, 0.0], [0.0, 0.0, 1.0]]);
        let mut seen = [0usize; 2];
        for _ in 0..20000 {
            let s = [u() * 3e7, u() * 3e7, u() * 3e7];
            let min_deg = u() * 45.0;
            let el = sight(&rx, s, None).elevation_deg;
            if (el - min_deg).abs() > 1e-9 {
                let may = may_rise_above(&rx, s, min_deg.to_radians().sin());
                assert_eq!(may, el >= min_deg, "{s:?} {el} {min_deg}");
                seen[may as usize] += 1;
            }
        }
        assert!(seen[0] > 1000 && seen[1] > 1000, "{seen:?}");
        assert!(may_rise_above(&rx, [f64::NAN, 0.0, 0.0], 0.5));
    }

    /// Oracle: `sight(..).visible` on random points and masks, and on
    /// points placed within 1e-12..1e-6 degrees of the mask (inside and
    /// outside the band), receivers on, above and below the ellipsoid.
    #[test]
    fn visible_equals_sight() {
        let mut st = 29u64;
        let mut u = || (crate::tests::splitmix64(&mut st) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        let (mut seen, mut in_band) = ([0usize; 2], 0usize);
        for (i, h) in [0.0, 1500.0, -300.0].into_iter().enumerate() {
            let (lat, lon) = (0.3 + 0.4 * i as f64, -1.1 + 0.9 * i as f64);
            let up = [lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin()];
            let itrs = up.map(|c| c * (WGS84_A_M + h));
            let rx = Receiver::new(itrs, lat, lon, [[0.6, 0.8, 0.0], [-0.8, 0.6, 0.0], [0.0, 0.0, 1.0]]);
            for k in 0..20000 {
                let mask_deg = if k % 97 == 0 { 90.0 - 1e-8 * u().abs() } else { u() * 89.0 };
                let mask = Mask::new(mask_deg);
                let mut s = [u() * 3e7, u() * 3e7, u() * 3e7];
                if k % 2 == 0 {
                    // near the mask: bisect along a great circle for a point at mask + tiny
                    let el = sight(&rx, s, None).elevation_deg;
                    let off = 10f64.powf(-12.0 + 6.0 * u().abs()) * u().signum();
                    let want = (mask_deg + off).clamp(-89.9, 89.9);
                    let c2t_inv = rx.c2t.transpose();
                    let d = rx.c2t * Vector3::from(s) - rx.itrs;
                    let local = rx.enu * d;
                    let horiz = local[0].hypot(local[1]);
                    if horiz > 0.0 && el.is_finite() {
                        let r = local.norm();
                        let (ce, se) = (want.to_radians().cos(), want.to_radians().sin());
                        let l = Vector3::new(local[0] / horiz * ce * r, local[1] / horiz * ce * r, se * r);
                        s = (c2t_inv * (rx.enu.transpose() * l + rx.itrs)).into();
                    }
                }
                let sg = sight(&rx, s, Some(mask_deg));
                assert_eq!(visible(&rx, s, &mask), sg.visible, "h {h} s {s:?} mask {mask_deg}");
                seen[sg.visible as usize] += 1;
                in_band += ((sg.elevation_deg - mask_deg).abs() < MASK_BAND_DEG) as usize;
            }
        }
        assert!(seen[0] > 5000 && seen[1] > 5000 && in_band > 3000, "{seen:?} {in_band}");
        let rx = equator_rx(0.0);
        // the review's cases: a mask within 1e-6 degrees of the zenith, a
        // point at the receiver, a distance beyond float64's squares
        let cases = [
            ([WGS84_A_M + 2e7, 0.2, 0.0], 90.0 - 5e-7),
            ([WGS84_A_M + 2e7, 0.2, 0.0], 90.0 - 2e-7),
            ([WGS84_A_M + 2e7, 1e-3, 0.0], 89.999),
            ([WGS84_A_M, 0.0, 0.0], 10.0),
            ([WGS84_A_M, 0.0, 0.0], -10.0),
            ([1e160, 1e160, 0.0], 10.0),
            ([-1e160, 1e160, 0.0], -10.0),
        ];
        for (s, m) in cases {
            assert_eq!(visible(&rx, s, &Mask::new(m)), sight(&rx, s, Some(m)).visible, "{s:?} mask {m}");
        }
        assert!(!visible(&rx, [f64::NAN, 0.0, 0.0], &Mask::new(0.0)));
        assert!(visible(&rx, [WGS84_A_M + 2e7, 0.0, 0.0], &Mask::new(90.0)));
    }

    #[test]
    fn nan_is_not_visible_with_a_status() {
        let rx = equator_rx(0.0);
        let s = sight(&rx, [f64::NAN, 0.0, 0.0], Some(0.0));
        assert_eq!(s.status, Status::NotFinite);
        assert!(!s.visible && !s.clears && s.elevation_deg.is_nan());
        let bad = Receiver::new([WGS84_A_M, 0.0, 0.0], f64::NAN, 0.0, I3);
        assert_eq!(sight(&bad, [2e7, 0.0, 0.0], None).status, Status::NotFinite);
        assert!(segment_clears(&Vector3::new(1.0, 2.0, 3.0), &Vector3::new(1.0, 2.0, 3.0), RECEIVER_TOL_M));
    }
}
