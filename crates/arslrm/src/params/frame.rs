//! Where the plan's plane lies in the world: the scenario table `[frame]`
//! (beyond the paper, which plans in one vertical plane). The mapping itself
//! is [`crate::frame::WorldFrame`].

use crate::error::{in_range, FieldError};
use serde::{Deserialize, Serialize};

/// Which way the vehicle's nose points, in the plane's axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Facing {
    /// Along the plane's +x: `q5` is the body's pitch (the paper's reading).
    #[serde(rename = "+x")]
    PlusX,
    /// Along the plane's −x: `q5` is minus the body's pitch.
    #[serde(rename = "-x")]
    MinusX,
    /// Along the plane's normal +y (`y = z × x`): `q5` is the body's roll.
    #[serde(rename = "+y")]
    PlusY,
    /// Along the plane's normal −y: `q5` is minus the body's roll.
    #[serde(rename = "-y")]
    MinusY,
}

impl Facing {
    /// Angle \[rad\] from the plane's +x to the nose, counter-clockwise seen
    /// from above (about the world's up axis).
    pub fn angle(self) -> f64 {
        use std::f64::consts::{FRAC_PI_2, PI};
        match self {
            Facing::PlusX => 0.0,
            Facing::MinusX => PI,
            Facing::PlusY => FRAC_PI_2,
            Facing::MinusY => -FRAC_PI_2,
        }
    }

    /// The name as written in a scenario file.
    pub fn name(self) -> &'static str {
        match self {
            Facing::PlusX => "+x",
            Facing::MinusX => "-x",
            Facing::PlusY => "+y",
            Facing::MinusY => "-y",
        }
    }
}

/// The `[frame]` table. The plane's origin is `origin_enu_m` in a local
/// east-north-up frame (REP-103); that frame's own origin is the WGS84
/// point `geodetic_origin` when given. The plane's `z` is up; its `x` axis
/// points to the compass heading `heading_deg`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrameConfig {
    /// The plane's origin in the local ENU frame \[m\] (east, north, up); default `[0, 0, 0]`.
    pub origin_enu_m: [f64; 3],
    /// WGS84 latitude \[deg\], longitude \[deg\] and ellipsoidal altitude \[m\]
    /// of the local ENU frame's origin; default none (a local frame only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub geodetic_origin: Option<[f64; 3]>,
    /// Compass heading of the plane's +x axis \[deg\], clockwise from north
    /// (0 north, 90 east), in `[-360, 360]`; default 90 (x east, the plane's
    /// normal north).
    pub heading_deg: f64,
    /// The vehicle's nose: `"+x"`, `"-x"`, `"+y"` or `"-y"` in the plane's
    /// axes; default `"+x"`.
    pub facing: Facing,
}

impl Default for FrameConfig {
    fn default() -> Self {
        Self {
            origin_enu_m: [0.0; 3],
            geodetic_origin: None,
            heading_deg: 90.0,
            facing: Facing::PlusX,
        }
    }
}

impl FrameConfig {
    /// Checks the table; the error names the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
        for v in self.origin_enu_m {
            in_range("origin_enu_m", v, -1e7, 1e7)?;
        }
        in_range("heading_deg", self.heading_deg, -360.0, 360.0)?;
        if let Some([lat, lon, alt]) = self.geodetic_origin {
            in_range("geodetic_origin", lat, -90.0, 90.0)?;
            in_range("geodetic_origin", lon, -180.0, 180.0)?;
            in_range("geodetic_origin", alt, -1e4, 1e5)?;
        }
        Ok(())
    }
}
