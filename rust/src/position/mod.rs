//! Positioning in Minkowski space-time (the paper's section 4): emission
//! coordinates of events (XT), events from emission coordinates (TX), the
//! Jacobian and tetrahedron volume, U-errors, batch kernels over users, the
//! all-in-view least-squares location, float64 dilution of precision and
//! the best-4-tuple selection; XT and TX on Shapiro light (`shapiro`).

pub mod batch;
pub mod dop;
pub mod fill;
pub mod jacobian;
pub mod least_squares;
pub mod select;
pub mod shapiro;
pub mod status;
pub mod tx;
pub mod xt;

#[cfg(test)]
mod tests;
