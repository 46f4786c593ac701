//! From plan to vehicle: a saved, validated plan as a trajectory a flight
//! stack can fly, in the world's frame (`[frame]`, [`crate::frame`]).
//!
//! Every value is evaluated analytically from the plan's exact reference
//! (its rest-to-rest segments or smooth knots, as polynomial pieces,
//! [`poly`]): position, velocity, acceleration, jerk and snap, the
//! feed-forward pitch, the controller's model-inversion feed-forward
//! ([`table::feed_forward`]), and, as diagnostics, what the validated flight
//! predicts (τ per rotor, clearance). Formats ([`Format`]): `csv` (every
//! column), `px4` (PX4's `TrajectorySetpoint` in NED, as CSV or MCAP),
//! `ros2` (an MCAP with ROS 2 trajectory messages and a Foxglove scene) and
//! `poly` (the pieces' coefficients, JSON). The same plan gives the same bytes.

pub mod mcap;
pub mod poly;
pub mod ros2;
pub mod table;
pub mod text;

use crate::dynamics::Model;
use crate::error::{num, FieldError};
use crate::frame::WorldFrame;
use crate::report::json::{DocumentError, PlanDocument, MAX_FLIGHT_ROWS};
use crate::scenario::Scenario;
use poly::Piece;
pub use table::{ColumnFrame, Row};

/// Largest export rate \[Hz\].
pub const MAX_RATE_HZ: f64 = 1000.0;
/// Export rate when none is given \[Hz\].
pub const DEFAULT_RATE_HZ: f64 = 50.0;

/// Why a plan cannot be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// An option is out of range, or the plan may not be handed to a
    /// flight stack (no validated flight, or one that collides).
    #[error("{0}")]
    Request(FieldError),
    /// The saved plan does not read.
    #[error(transparent)]
    Document(#[from] DocumentError),
    /// Reading the plan file failed.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// What failed.
        message: String,
    },
    /// An exported message could not be encoded.
    #[error("export: {0}")]
    Encode(#[from] ros2::Ros2Error),
}

type Error = ExportError;

/// What `arslrm export --format` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// PX4 `TrajectorySetpoint` (NED): CSV, or MCAP for a `.mcap` file.
    Px4,
    /// ROS 2 MCAP: `MultiDOFJointTrajectory`, `JointTrajectory`, Foxglove scene.
    Ros2,
    /// The reference's polynomial pieces (JSON).
    Poly,
    /// Every exported column (CSV).
    Csv,
}

impl std::str::FromStr for Format {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "px4" => Ok(Format::Px4),
            "ros2" => Ok(Format::Ros2),
            "poly" => Ok(Format::Poly),
            "csv" => Ok(Format::Csv),
            _ => Err(format!(
                "unknown format `{s}`: expected px4, ros2, poly or csv"
            )),
        }
    }
}

impl Format {
    /// The file name written when none is given.
    pub fn default_file(self) -> &'static str {
        match self {
            Format::Px4 => "trajectory-px4.csv",
            Format::Ros2 => "trajectory-ros2.mcap",
            Format::Poly => "trajectory-poly.json",
            Format::Csv => "trajectory.csv",
        }
    }
}

/// A saved plan ready to export: its reference as pieces, its world frame
/// and its validated flight.
#[derive(Clone, Debug)]
pub struct Export {
    /// The plan.
    pub document: PlanDocument,
    /// Its scenario (the one embedded in the plan).
    pub scenario: Scenario,
    /// The scenario's `[frame]`, resolved.
    pub frame: WorldFrame,
    /// The reference from 0 to the end of the inspection hover.
    pub pieces: Vec<Piece>,
    model: Model,
}

impl Export {
    /// Prepares `document` (named `origin` in errors). A plan whose validated
    /// flight is missing or not collision-free is refused unless `unsafe_ok`:
    /// a flight stack should not be handed it.
    pub fn new(document: PlanDocument, origin: &str, unsafe_ok: bool) -> Result<Self, Error> {
        let scenario = document.scenario(origin)?;
        if !unsafe_ok {
            match &document.execution {
                None => {
                    return Err(Error::Request(FieldError::new(
                        "execution",
                        format!("{origin} holds no validated flight; export refuses an unvalidated plan (--unsafe exports it anyway)"),
                    )))
                }
                Some(e) if e.collided => {
                    return Err(Error::Request(FieldError::new(
                        "execution",
                        format!(
                            "{origin}: the plan's flight in the world {}; export refuses a plan that is not collision-free (--unsafe exports it anyway)",
                            e.verdict()
                        ),
                    )))
                }
                Some(_) => {}
            }
        }
        let reference = document.reference.reference();
        let t_end = document.reference.k_end as f64 * document.reference.dt;
        let pieces = poly::pieces(&reference, t_end);
        Ok(Self {
            frame: WorldFrame::new(&scenario.frame),
            model: Model::new(scenario.vehicle),
            scenario,
            document,
            pieces,
        })
    }

    /// Reads a `plan.json` file and prepares it ([`Export::new`]).
    pub fn load(path: &std::path::Path, unsafe_ok: bool) -> Result<Self, Error> {
        let doc = PlanDocument::read(path, |path, message| Error::Io { path, message })?;
        Self::new(doc, &path.display().to_string(), unsafe_ok)
    }

    /// Length of the exported trajectory \[s\] (motion and inspection hover).
    pub fn duration(&self) -> f64 {
        self.pieces.last().map_or(0.0, |p| p.t1)
    }

    /// Checks an export rate \[Hz\]: in `(0, MAX_RATE_HZ]`, and no more rows
    /// than a flight may have.
    pub fn check_rate(&self, rate_hz: f64) -> Result<(), Error> {
        let bad = |m: String| Error::Request(FieldError::new("rate", m));
        if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= MAX_RATE_HZ) {
            return Err(bad(format!(
                "must be in (0, {}] Hz, got {}",
                num(MAX_RATE_HZ),
                num(rate_hz)
            )));
        }
        let rows = self.duration() * rate_hz;
        if rows > MAX_FLIGHT_ROWS as f64 {
            return Err(bad(format!(
                "{} Hz over {} s gives {} rows, more than {MAX_FLIGHT_ROWS}",
                num(rate_hz),
                num(self.duration()),
                rows.ceil()
            )));
        }
        Ok(())
    }

    /// The trajectory sampled at `rate_hz`, from 0 to the end of the hover.
    pub fn rows(&self, rate_hz: f64) -> Result<Vec<Row>, Error> {
        self.check_rate(rate_hz)?;
        let flight = self.document.execution.as_ref().map(|e| &e.trace);
        Ok(table::rows(
            &self.pieces,
            rate_hz,
            &self.model,
            &self.frame,
            flight,
        ))
    }

    /// The trajectory at `rate_hz` as named columns in `frame` ([`table::columns`]).
    pub fn columns(
        &self,
        rate_hz: f64,
        frame: ColumnFrame,
    ) -> Result<Vec<(&'static str, Vec<f64>)>, Error> {
        let yaw = match frame {
            ColumnFrame::Ned => self.frame.yaw_ned,
            _ => self.frame.yaw_enu,
        };
        Ok(table::columns(&self.rows(rate_hz)?, frame, yaw))
    }

    /// The file `format` gives at `rate_hz` (`mcap`: the PX4 messages as
    /// MCAP rather than CSV).
    pub fn write(&self, format: Format, rate_hz: f64, mcap: bool) -> Result<Vec<u8>, Error> {
        match format {
            Format::Poly => Ok(text::poly_json(self).into_bytes()),
            Format::Csv => Ok(text::csv(self, &self.rows(rate_hz)?).into_bytes()),
            Format::Px4 if !mcap => {
                Ok(text::px4_csv(&self.rows(rate_hz)?, self.frame.yaw_ned).into_bytes())
            }
            Format::Px4 => Ok(mcap::px4(&self.rows(rate_hz)?, self.frame.yaw_ned)?),
            Format::Ros2 => Ok(mcap::ros2(self, &self.rows(rate_hz)?)?),
        }
    }
}
