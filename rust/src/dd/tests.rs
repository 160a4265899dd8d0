//! Identity tests for the double-double core. The oracle tests (exact
//! integer arithmetic and mpmath at 240 bits) live in tests/test_dd_mpmath.py;
//! here: algebraic identities with stated bounds in u^2 = 2^-106, constants
//! known to 106+ bits (from mpmath, quoted as (hi, lo) facts), and special
//! values.
use super::DD;

const U2: f64 = 1.232595164407831e-32; // 2^-106

fn rel(a: DD, b: DD) -> f64 {
    ((a - b).hi / b.hi).abs()
}

fn abs_err(a: DD, b: DD) -> f64 {
    (a - b).hi.abs()
}

fn samples(n: usize, seed: u64) -> Vec<DD> {
    super::sample_dds(n, seed)
}

#[test]
fn constants_match_mpmath_values() {
    // e, sqrt 2, ln 10 to 106 bits (mpmath, 300 bits, rounded to DD)
    let e = DD::from_parts(std::f64::consts::E, 1.4456468917292502e-16);
    assert!(rel(DD::ONE.exp(), e) <= 4.0 * U2);
    let s2 = DD::from_parts(std::f64::consts::SQRT_2, -9.667293313452913e-17);
    assert!(rel(DD::from_f64(2.0).sqrt(), s2) <= 2.0 * U2);
    let ln10 = DD::from_parts(std::f64::consts::LN_10, -2.1707562233822494e-16);
    assert!(rel(DD::from_f64(10.0).ln(), ln10) <= 4.0 * U2);
    let at = DD::from_parts(0.3217505543966422, 7.917392525722143e-18);
    assert!(rel(DD::ONE.atan2(DD::from_f64(3.0)), at) <= 4.0 * U2);
    let (s, c) = DD::from_f64(1e5).sin_cos();
    assert!(abs_err(s, DD::from_parts(0.03574879797201651, 1.5429743706109861e-18)) <= 4.0 * U2);
    assert!(abs_err(c, DD::from_parts(-0.9993608074382124, -2.3447088905187402e-17)) <= 4.0 * U2);
    assert_eq!(DD::TAU, DD::PI.mul_pow2(2.0));
    assert_eq!(DD::FRAC_PI_2, DD::PI.mul_pow2(0.5));
}

#[test]
fn sin_is_relatively_accurate_next_to_its_zeros() {
    // pi - DD::PI = -2.9947698097183397e-33 - 1.11e-49 (mpmath), so
    // sin(DD::PI) equals that to relative 1e-32; cos(FRAC_PI_2) is half.
    let sin_pi = DD::PI.sin();
    assert!((sin_pi.hi / -2.9947698097183397e-33 - 1.0).abs() < 1e-15, "{sin_pi:?}");
    let cos_half = DD::FRAC_PI_2.cos();
    assert!((cos_half.hi / -1.4973849048591698e-33 - 1.0).abs() < 1e-15, "{cos_half:?}");
}

#[test]
fn one_third_times_three_is_one() {
    let third = DD::ONE / 3.0;
    assert!(rel(third * 3.0, DD::ONE) <= 4.0 * U2);
    let third = DD::ONE / DD::from_f64(3.0);
    assert!(rel(third * 3.0, DD::ONE) <= 4.0 * U2);
}

#[test]
fn sqr_is_bit_identical_to_the_product() {
    for x in samples(5000, 8).into_iter().chain([DD::from_sum(1e150, 3e133), DD::from_sum(-3e-140, 1e-157)]) {
        assert_eq!(x.sqr(), x * x, "x = {x:?}");
        assert_eq!((-x).sqr(), x * x, "x = {x:?}");
    }
    assert_eq!(DD::from_f64(1e200).sqr().hi, f64::INFINITY);
}

#[test]
fn alg17_division_is_within_its_proven_bound_of_the_long_division() {
    // The geodesic right-hand side divides with Alg. 17 (proven <= 15u^2 + 56u^3).
    // Oracle: the `/` operator's long division (measured <= 2u^2 against exact
    // rationals in tests/test_dd_mpmath.py), so the two may differ by 17u^2.
    let (xs, ys) = (samples(20000, 3), samples(20000, 4));
    let scales = [1.0, 2f64.powi(300), 2f64.powi(-300), -3.0];
    for (i, (&x, &y)) in xs.iter().zip(&ys).enumerate() {
        let (x, y) = (x * scales[i % 4], y * scales[(i / 4) % 4]);
        let q = x / y;
        let r = ((super::div_dd_alg17(x, y) - q).hi / q.hi).abs();
        assert!(r <= 17.0 * U2, "x = {x:?}, y = {y:?}: {} u^2", r / U2);
    }
}

#[test]
fn mul_then_div_is_identity() {
    let (xs, ys) = (samples(2000, 1), samples(2000, 2));
    for (&x, &y) in xs.iter().zip(&ys) {
        // <= mul 2u^2 + div 2u^2 measured bounds, rounded up
        assert!(rel((x * y) / y, x) <= 6.0 * U2, "x = {x:?}, y = {y:?}");
        assert!(rel((x / y.hi) * y.hi, x) <= 6.0 * U2, "x = {x:?}, y = {y:?}");
    }
}

#[test]
fn add_then_sub_is_identity_for_similar_magnitudes() {
    let (xs, ys) = (samples(2000, 3), samples(2000, 4));
    for (&x, &y) in xs.iter().zip(&ys) {
        // |x + y| <= 4 max(|x|,|y|): two additions of <= 3u^2 each
        assert!(rel((x + y) - y, x) <= 24.0 * U2, "x = {x:?}, y = {y:?}");
        assert_eq!(x - x, DD::ZERO);
    }
}

#[test]
fn sqrt_squares_back() {
    // relative 8 u^2, plus a few units of the smallest subnormal: near 1e-300 the low part of s * s
    // (~1e-332) is subnormal, its spacing 2^-1074 (the product's rounding there differs between the
    // FMA TwoProd of a -C target-cpu=native build and Dekker's)
    let tiny = 4.0 * f64::from_bits(1);
    for &x in &[2.0, 3.0, 1e-300, 7.5e200, 0.1, 1.7e308, 5e-324] {
        let s = DD::from_f64(x).sqrt();
        assert!(abs_err(s * s, DD::from_f64(x)) <= 8.0 * U2 * x + tiny, "x = {x}");
    }
    for x in samples(2000, 5) {
        let s = x.sqrt();
        assert!(rel(s * s, x) <= 8.0 * U2, "x = {x:?}");
    }
}

#[test]
fn sin2_plus_cos2_is_one_and_double_angle_holds() {
    for i in 0..4000 {
        let x = DD::from_f64(i as f64 * 25.317 - 50_000.0) + DD::from_f64(1e-13 * i as f64);
        let (s, c) = x.sin_cos();
        assert!(rel(s * s + c * c, DD::ONE) <= 16.0 * U2, "x = {x:?}");
        let (s2, c2) = x.mul_pow2(2.0).sin_cos();
        assert!(abs_err(s2, (s * c).mul_pow2(2.0)) <= 16.0 * U2, "x = {x:?}");
        assert!(abs_err(c2, c * c - s * s) <= 16.0 * U2, "x = {x:?}");
    }
}

#[test]
fn exp_is_a_homomorphism_and_ln_inverts_it() {
    let (xs, ys) = (samples(1000, 6), samples(1000, 7));
    for (&x, &y) in xs.iter().zip(&ys) {
        let (a, b) = (x.mul_pow2(64.0) - 64.0, y.mul_pow2(16.0) - 16.0);
        // exp's condition number |a + b| amplifies the 3u^2 of the sum
        let bound = (2.0 * 32.0 + 4.0 + 3.0 * (a + b).hi.abs()) * U2;
        assert!(rel((a + b).exp(), a.exp() * b.exp()) <= bound, "a = {a:?}, b = {b:?}");
        assert!(rel(x.ln() + y.ln(), (x * y).ln()).min(abs_err(x.ln() + y.ln(), (x * y).ln())) <= 32.0 * U2);
        assert!(rel(a.exp().ln(), a).min(abs_err(a.exp().ln(), a)) <= 32.0 * U2, "a = {a:?}");
        assert!(rel(x.ln().exp(), x) <= 32.0 * U2, "x = {x:?}");
    }
}

#[test]
fn atan2_inverts_sin_cos_and_has_its_symmetries() {
    for i in -3000..3000 {
        let a = DD::from_f64(i as f64 * 0.001047) + DD::from_f64(1e-19);
        let (s, c) = a.sin_cos();
        let r = DD::from_f64(3.7e-5);
        let b = (s * r).atan2(c * r);
        assert!(abs_err(b, a) <= 16.0 * U2, "a = {a:?}");
        assert_eq!((-s).atan2(c), -(s.atan2(c)));
        if s.hi > 0.0 {
            assert!(abs_err(s.atan2(-c), DD::PI - s.atan2(c)) <= 16.0 * U2, "a = {a:?}");
        }
    }
}

#[test]
fn powi_matches_repeated_product() {
    let x = DD::ONE / 7.0 + 1.0;
    let mut p = DD::ONE;
    for n in 1..=40 {
        p *= x;
        assert!(rel(x.powi(n), p) <= 4.0 * n as f64 * U2, "n = {n}");
        assert!(rel(x.powi(-n) * p, DD::ONE) <= 8.0 * n as f64 * U2, "n = {n}");
    }
    assert_eq!(x.powi(0), DD::ONE);
    assert_eq!(DD::ZERO.powi(-1).hi, f64::INFINITY);
}

#[test]
fn comparisons_abs_and_conversions() {
    let a = DD::from_sum(1.0, 1e-20);
    let b = DD::from_sum(1.0, -1e-20);
    assert_eq!(a.partial_cmp(&b), Some(std::cmp::Ordering::Greater));
    assert_eq!(b.partial_cmp(&a), Some(std::cmp::Ordering::Less));
    assert!(a != b);
    assert!(a.partial_cmp(&a) == Some(std::cmp::Ordering::Equal));
    assert!(DD::from_f64(-2.0) < b);
    assert_eq!(a.max(b), a);
    assert_eq!(a.min(b), b);
    assert_eq!((-a).abs(), a);
    assert_eq!(DD::from_parts(0.0, -1e-300).abs().lo, 1e-300);
    assert_eq!(a.to_parts(), (1.0, 1e-20));
    assert_eq!(a.to_f64(), 1.0);
    assert!(a.is_normalised() && !DD::from_parts(1.0, 1.0).is_normalised());
    let s = DD::from_sum(1e-20, 1.0);
    assert_eq!(s.to_parts(), (1.0, 1e-20));
    let p = DD::from_prod(1.0 + f64::EPSILON, 1.0 - f64::EPSILON);
    assert_eq!(p.to_parts(), (1.0, -f64::EPSILON * f64::EPSILON));
    assert!(DD::from_f64(f64::NAN).partial_cmp(&DD::ONE).is_none());
}

#[test]
fn huge_and_tiny_magnitudes_stay_finite_and_accurate() {
    let big = DD::from_sum(1.0e305, 1.0e288);
    let q = big * DD::from_f64(1e-10);
    assert!(q.is_finite() && rel(q / DD::from_f64(1e-10), big) <= 8.0 * U2, "{q:?}");
    assert!(rel(big / big, DD::ONE) <= 4.0 * U2);
    let tiny = DD::from_sum(3.0e-270, 1.0e-287);
    assert!(rel(tiny.sqrt() * tiny.sqrt(), tiny) <= 8.0 * U2);
    assert!(rel((tiny * 1e250) / 1e250, tiny) <= 8.0 * U2);
    let e700 = DD::from_parts(9.85967654375977e-305, 8.5e-322);
    assert!(rel(DD::from_f64(-700.0).exp(), e700) <= 1e-16, "subnormal low part: f64 accuracy only");
}

#[test]
fn special_values_propagate_without_panic() {
    let inf = DD::from_f64(f64::INFINITY);
    let nan = DD::NAN;
    assert_eq!((inf + 1.0).hi, f64::INFINITY);
    assert_eq!((inf + DD::ONE).hi, f64::INFINITY);
    assert_eq!((inf * DD::from_f64(2.0)).hi, f64::INFINITY);
    assert_eq!((DD::from_f64(-3.0) * inf).hi, f64::NEG_INFINITY);
    assert!((inf - inf).is_nan());
    assert!((inf * DD::ZERO).is_nan());
    assert_eq!((DD::ONE / 0.0).hi, f64::INFINITY);
    assert_eq!((DD::ONE / DD::ZERO).hi, f64::INFINITY);
    assert_eq!((DD::ONE / inf).hi, 0.0);
    assert_eq!((DD::ONE / 1e-320).hi, f64::INFINITY);
    assert!((DD::ZERO / DD::ZERO).is_nan());
    assert_eq!((DD::from_f64(1e308) * 10.0).hi, f64::INFINITY);
    assert_eq!((DD::from_f64(1e308) + DD::from_f64(1e308)).hi, f64::INFINITY);
    assert!(DD::from_f64(-1.0).sqrt().is_nan());
    assert_eq!(DD::from_f64(-0.0).sqrt(), DD::ZERO);
    assert_eq!(inf.sqrt().hi, f64::INFINITY);
    assert!(DD::ZERO.ln().is_nan() && DD::from_f64(-1.0).ln().is_nan());
    assert_eq!(inf.ln().hi, f64::INFINITY);
    assert_eq!(DD::from_f64(1000.0).exp().hi, f64::INFINITY);
    assert_eq!(DD::from_f64(-1000.0).exp(), DD::ZERO);
    assert_eq!(inf.exp().hi, f64::INFINITY);
    assert_eq!((-inf).exp().hi, 0.0);
    assert!(inf.sin().is_nan() && inf.cos().is_nan());
    assert!(DD::from_f64(super::SIN_COS_MAX_ARG * 2.0).sin().is_nan());
    assert!(DD::from_f64(super::SIN_COS_MAX_ARG).sin().is_finite());
    assert_eq!(DD::ONE.atan2(DD::ZERO).hi, std::f64::consts::FRAC_PI_2);
    assert_eq!(DD::ZERO.atan2(DD::from_f64(-1.0)).hi, std::f64::consts::PI);
    for r in [
        nan + 1.0,
        nan * nan,
        nan / DD::ONE,
        DD::ONE / nan,
        nan.sqrt(),
        nan.exp(),
        nan.ln(),
        nan.sin(),
        nan.atan2(DD::ONE),
        DD::ONE.atan2(nan),
        nan.powi(3),
    ] {
        assert!(r.is_nan(), "{r:?}");
    }
}
