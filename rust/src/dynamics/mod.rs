//! The dynamics of the perturbed satellites: Newtonian Earth–Moon–Sun
//! motion in coordinate time, integrated once and shared (`bodies`), its
//! positions re-expressed for fast evaluation inside every satellite stage
//! (`body_positions`), and the potential phi with the timelike-geodesic
//! right-hand side of a satellite in proper time (`geodesic`), or the same
//! satellite in the GCRS metric of IAU 2000 B1.3 (`gcrs`). Built on the
//! Runge–Kutta engine (`crate::rk`); the world lines (`crate::worldline`)
//! integrate these systems.

pub mod bodies;
pub mod body_positions;
pub mod encke;
pub mod gcrs;
pub mod geodesic;
pub mod relative_table;

/// Which metric the satellites' geodesics follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    /// The paper's g = eta + phi delta (`geodesic`), the default.
    Paper,
    /// The GCRS metric of IAU 2000 Resolution B1.3 (`gcrs`), with the
    /// EGM2008 zonal harmonics J3..J`zonal` added to the case's Earth
    /// (`zonal` = 2: none beyond the case's J2).
    Gcrs { zonal: u8 },
}

/// The metrics, by name.
pub const METRIC_NAMES: [&str; 2] = ["paper", "gcrs"];

impl Metric {
    pub fn parse(name: &str) -> Option<Metric> {
        match name {
            "paper" => Some(Metric::Paper),
            "gcrs" => Some(Metric::Gcrs { zonal: 2 }),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Metric::Paper => "paper",
            Metric::Gcrs { .. } => "gcrs",
        }
    }
}
