//! Positioning in Minkowski space-time (the paper's section 4): emission
//! coordinates of events (XT), events from emission coordinates (TX), the
//! Jacobian and tetrahedron volume, U-errors, batch kernels over users, the
//! all-in-view least-squares location, float64 dilution of precision and
//! the best-4-tuple selection; XT and TX on Shapiro light (`shapiro`); XT
//! and TX of several users at once in SIMD lanes (`lanes`, `xt_lanes`,
//! `tx_lanes`), bit for bit the scalar solves.

pub mod bancroft;
pub mod batch;
mod centre;
pub mod dop;
pub mod fill;
pub mod in_view;
pub mod jacobian;
pub mod lanes;
pub mod least_squares;
pub mod select;
pub mod shapiro;
pub mod status;
pub mod tx;
pub mod tx_lanes;
pub mod xt;
pub mod xt_lanes;

#[cfg(test)]
mod tests;
