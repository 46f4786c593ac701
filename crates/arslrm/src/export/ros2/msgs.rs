//! The ROS 2 messages the export writes, as plain structs: fields in the
//! order, and with the types, of the `.msg` definitions in [`super::schema`]
//! (sources and commits there), each with its CDR [`Encode`].
//!
//! Top-level messages implement [`RosMessage`]: their type name and schema.
//! A `.msg` field named `type` is `kind` here.

use super::cdr::{CdrWriter, Encode};
use super::{schema, Ros2Error};

/// A message that can be a channel's type: its ROS 2 name and schema text.
pub trait RosMessage: Encode {
    /// The full type name, `pkg/msg/Type` (the MCAP Schema record's name).
    const TYPE_NAME: &'static str;

    /// The `ros2msg` schema text, as rosbag2 writes it.
    fn schema_text() -> Result<String, Ros2Error> {
        schema::full_text(Self::TYPE_NAME)
    }
}

/// Implements [`Encode`] by encoding the listed fields in order, each with
/// the [`CdrWriter`] method given (`msg` = a nested [`Encode`]).
macro_rules! encode_fields {
    ($ty:ty { $($field:ident: $how:ident),* $(,)? }) => {
        impl Encode for $ty {
            fn encode(&self, w: &mut CdrWriter) -> Result<(), Ros2Error> {
                $( encode_fields!(@one w, self.$field, $how); )*
                Ok(())
            }
        }
    };
    (@one $w:ident, $v:expr, msg) => { $v.encode($w)? };
    (@one $w:ident, $v:expr, seq) => { $w.seq(&$v)? };
    (@one $w:ident, $v:expr, string) => { $w.string(&$v)? };
    (@one $w:ident, $v:expr, string_seq) => { $w.string_seq(&$v)? };
    (@one $w:ident, $v:expr, f64_seq) => { $w.f64_seq(&$v)? };
    (@one $w:ident, $v:expr, u32_seq) => { $w.u32_seq(&$v)? };
    (@one $w:ident, $v:expr, bytes_seq) => { $w.bytes_seq(&$v)? };
    (@one $w:ident, $v:expr, f32_array) => { $w.f32_array(&$v) };
    (@one $w:ident, $v:expr, $prim:ident) => { $w.$prim($v) };
}

// ---- builtin_interfaces ----------------------------------------------------

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds since the epoch
/// (here: since the plan's start, a ROS time of the caller's choosing).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, `[0, 1e9)`.
    pub nanosec: u32,
}

/// `builtin_interfaces/msg/Duration`: like [`Time`], a span.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Duration {
    /// Whole seconds (floor: -0.5 s is `-1 s + 5e8 ns`).
    pub sec: i32,
    /// Nanoseconds, `[0, 1e9)`.
    pub nanosec: u32,
}

/// `(sec, nanosec)` of `ns` nanoseconds, the seconds floored.
fn split_ns(ns: i128) -> Result<(i32, u32), Ros2Error> {
    let sec = ns.div_euclid(1_000_000_000);
    let nanosec = ns.rem_euclid(1_000_000_000) as u32;
    let sec = i32::try_from(sec).map_err(|_| Ros2Error::TimeOutOfRange {
        secs: ns as f64 * 1e-9,
    })?;
    Ok((sec, nanosec))
}

/// Nanoseconds, rounded, of `secs` seconds; an error if not finite or out of range.
fn secs_to_ns(secs: f64) -> Result<i128, Ros2Error> {
    let ns = (secs * 1e9).round();
    // 2^31 s is 2.1e18 ns: i64 is wide enough to hold any in-range value exactly.
    if !ns.is_finite() || ns.abs() >= 1e19 {
        return Err(Ros2Error::TimeOutOfRange { secs });
    }
    Ok(ns as i128)
}

impl Time {
    /// The time `ns` nanoseconds after zero.
    pub fn from_nanos(ns: u64) -> Result<Self, Ros2Error> {
        let (sec, nanosec) = split_ns(ns.into())?;
        Ok(Self { sec, nanosec })
    }

    /// The time `secs` seconds after zero, rounded to the nanosecond.
    pub fn from_secs_f64(secs: f64) -> Result<Self, Ros2Error> {
        let (sec, nanosec) = split_ns(secs_to_ns(secs)?)?;
        Ok(Self { sec, nanosec })
    }
}

impl Duration {
    /// A span of `ns` nanoseconds.
    pub fn from_nanos(ns: i64) -> Result<Self, Ros2Error> {
        let (sec, nanosec) = split_ns(ns.into())?;
        Ok(Self { sec, nanosec })
    }

    /// A span of `secs` seconds, rounded to the nanosecond.
    pub fn from_secs_f64(secs: f64) -> Result<Self, Ros2Error> {
        let (sec, nanosec) = split_ns(secs_to_ns(secs)?)?;
        Ok(Self { sec, nanosec })
    }
}

encode_fields!(Time {
    sec: i32,
    nanosec: u32
});
encode_fields!(Duration {
    sec: i32,
    nanosec: u32
});

// ---- std_msgs, geometry_msgs ------------------------------------------------

/// `std_msgs/msg/Header`: stamp and frame of reference.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Header {
    /// Time of the data.
    pub stamp: Time,
    /// Frame the data is in.
    pub frame_id: String,
}
encode_fields!(Header {
    stamp: msg,
    frame_id: string
});

/// `geometry_msgs/msg/Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}
encode_fields!(Vector3 {
    x: f64,
    y: f64,
    z: f64
});

/// `geometry_msgs/msg/Point`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Point {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}
encode_fields!(Point {
    x: f64,
    y: f64,
    z: f64
});

/// `geometry_msgs/msg/Quaternion`; the default is the identity, as in the
/// `.msg` (`float64 w 1`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}
impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}
encode_fields!(Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64
});

/// `geometry_msgs/msg/Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    /// Position.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}
encode_fields!(Pose {
    position: msg,
    orientation: msg
});

/// `geometry_msgs/msg/Transform`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Transform {
    /// Translation.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}
encode_fields!(Transform {
    translation: msg,
    rotation: msg
});

/// `geometry_msgs/msg/Twist`: linear and angular velocity (or acceleration,
/// in a trajectory point).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Twist {
    /// Linear part.
    pub linear: Vector3,
    /// Angular part.
    pub angular: Vector3,
}
encode_fields!(Twist {
    linear: msg,
    angular: msg
});

// ---- trajectory_msgs --------------------------------------------------------

/// `trajectory_msgs/msg/MultiDOFJointTrajectoryPoint`: one transform (and
/// optional velocity and acceleration) per joint, at `time_from_start`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MultiDofJointTrajectoryPoint {
    /// One per joint name.
    pub transforms: Vec<Transform>,
    /// Empty, or one per joint.
    pub velocities: Vec<Twist>,
    /// Empty, or one per joint.
    pub accelerations: Vec<Twist>,
    /// Time of this point after `header.stamp`.
    pub time_from_start: Duration,
}
encode_fields!(MultiDofJointTrajectoryPoint {
    transforms: seq,
    velocities: seq,
    accelerations: seq,
    time_from_start: msg,
});

/// `trajectory_msgs/msg/MultiDOFJointTrajectory`: the UAV's trajectory (one
/// "joint", the body).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MultiDofJointTrajectory {
    /// Start time and frame.
    pub header: Header,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Points.
    pub points: Vec<MultiDofJointTrajectoryPoint>,
}
encode_fields!(MultiDofJointTrajectory {
    header: msg,
    joint_names: string_seq,
    points: seq
});
impl RosMessage for MultiDofJointTrajectory {
    const TYPE_NAME: &'static str = "trajectory_msgs/msg/MultiDOFJointTrajectory";
}

/// `trajectory_msgs/msg/JointTrajectoryPoint`: one value per joint.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointTrajectoryPoint {
    /// Joint positions.
    pub positions: Vec<f64>,
    /// Empty, or one per joint.
    pub velocities: Vec<f64>,
    /// Empty, or one per joint.
    pub accelerations: Vec<f64>,
    /// Empty, or one per joint.
    pub effort: Vec<f64>,
    /// Time of this point after `header.stamp`.
    pub time_from_start: Duration,
}
encode_fields!(JointTrajectoryPoint {
    positions: f64_seq,
    velocities: f64_seq,
    accelerations: f64_seq,
    effort: f64_seq,
    time_from_start: msg,
});

/// `trajectory_msgs/msg/JointTrajectory`: the arm's joint trajectory.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointTrajectory {
    /// Start time and frame.
    pub header: Header,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Points.
    pub points: Vec<JointTrajectoryPoint>,
}
encode_fields!(JointTrajectory {
    header: msg,
    joint_names: string_seq,
    points: seq
});
impl RosMessage for JointTrajectory {
    const TYPE_NAME: &'static str = "trajectory_msgs/msg/JointTrajectory";
}

// ---- px4_msgs ---------------------------------------------------------------

/// `px4_msgs/msg/TrajectorySetpoint`: PX4's offboard setpoint, NED local
/// frame, `float32`; NaN leaves a quantity uncontrolled.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrajectorySetpoint {
    /// Time since system start, µs.
    pub timestamp: u64,
    /// Position, m (NED).
    pub position: [f32; 3],
    /// Velocity, m/s.
    pub velocity: [f32; 3],
    /// Acceleration, m/s².
    pub acceleration: [f32; 3],
    /// Jerk, m/s³ (logged only by PX4).
    pub jerk: [f32; 3],
    /// Yaw, rad in `[-π, π]`.
    pub yaw: f32,
    /// Yaw rate about NED z, rad/s.
    pub yawspeed: f32,
}
impl TrajectorySetpoint {
    /// The `.msg` constant `MESSAGE_VERSION` (not serialised).
    pub const MESSAGE_VERSION: u32 = 0;
}
encode_fields!(TrajectorySetpoint {
    timestamp: u64,
    position: f32_array,
    velocity: f32_array,
    acceleration: f32_array,
    jerk: f32_array,
    yaw: f32,
    yawspeed: f32,
});
impl RosMessage for TrajectorySetpoint {
    const TYPE_NAME: &'static str = "px4_msgs/msg/TrajectorySetpoint";
}

// ---- foxglove_msgs ----------------------------------------------------------

/// `foxglove_msgs/msg/Color`: RGBA in `[0, 1]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Alpha (opacity).
    pub a: f64,
}
encode_fields!(Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64
});

/// `foxglove_msgs/msg/KeyValuePair`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}
encode_fields!(KeyValuePair {
    key: string,
    value: string
});

/// `foxglove_msgs/msg/ArrowPrimitive`: an arrow along the pose's +x.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArrowPrimitive {
    /// Tail position and direction.
    pub pose: Pose,
    /// Shaft length.
    pub shaft_length: f64,
    /// Shaft diameter.
    pub shaft_diameter: f64,
    /// Head length.
    pub head_length: f64,
    /// Head diameter.
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}
encode_fields!(ArrowPrimitive {
    pose: msg,
    shaft_length: f64,
    shaft_diameter: f64,
    head_length: f64,
    head_diameter: f64,
    color: msg,
});

/// `foxglove_msgs/msg/CubePrimitive`: a box.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CubePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Size along each axis.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}
encode_fields!(CubePrimitive {
    pose: msg,
    size: msg,
    color: msg
});

/// `foxglove_msgs/msg/SpherePrimitive`: a sphere or ellipsoid.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpherePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Diameter along each axis.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}
encode_fields!(SpherePrimitive {
    pose: msg,
    size: msg,
    color: msg
});

/// `foxglove_msgs/msg/CylinderPrimitive`: a cylinder or cone along the pose's z.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CylinderPrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Bounding box size.
    pub size: Vector3,
    /// Bottom face diameter / box width, `[0, 1]`.
    pub bottom_scale: f64,
    /// Top face diameter / box width, `[0, 1]`.
    pub top_scale: f64,
    /// Colour.
    pub color: Color,
}
encode_fields!(CylinderPrimitive {
    pose: msg,
    size: msg,
    bottom_scale: f64,
    top_scale: f64,
    color: msg,
});

/// `foxglove_msgs/msg/LinePrimitive`: a polyline, loop or segment list.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinePrimitive {
    /// `type`: [`Self::LINE_STRIP`], [`Self::LINE_LOOP`] or [`Self::LINE_LIST`].
    pub kind: u8,
    /// Origin of the points.
    pub pose: Pose,
    /// Thickness (m, or pixels when `scale_invariant`).
    pub thickness: f64,
    /// Thickness in screen pixels.
    pub scale_invariant: bool,
    /// Points.
    pub points: Vec<Point>,
    /// Colour of the whole line.
    pub color: Color,
    /// Per-point colours, or empty.
    pub colors: Vec<Color>,
    /// Indices into `points`, or empty.
    pub indices: Vec<u32>,
}
impl LinePrimitive {
    /// 0-1, 1-2, ..., (n-1)-n.
    pub const LINE_STRIP: u8 = 0;
    /// A strip closed back to the first point.
    pub const LINE_LOOP: u8 = 1;
    /// Separate segments 0-1, 2-3, ...
    pub const LINE_LIST: u8 = 2;
}
encode_fields!(LinePrimitive {
    kind: u8,
    pose: msg,
    thickness: f64,
    scale_invariant: bool,
    points: seq,
    color: msg,
    colors: seq,
    indices: u32_seq,
});

/// `foxglove_msgs/msg/TriangleListPrimitive`: triangles 0-1-2, 3-4-5, ...
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleListPrimitive {
    /// Origin of the points.
    pub pose: Pose,
    /// Vertices.
    pub points: Vec<Point>,
    /// Colour of the whole shape.
    pub color: Color,
    /// Per-vertex colours, or empty.
    pub colors: Vec<Color>,
    /// Indices into `points`, or empty.
    pub indices: Vec<u32>,
}
encode_fields!(TriangleListPrimitive {
    pose: msg,
    points: seq,
    color: msg,
    colors: seq,
    indices: u32_seq,
});

/// `foxglove_msgs/msg/TextPrimitive`: a text label.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TextPrimitive {
    /// Centre of the text box and orientation.
    pub pose: Pose,
    /// Always face the camera.
    pub billboard: bool,
    /// Line height.
    pub font_size: f64,
    /// `font_size` in screen pixels.
    pub scale_invariant: bool,
    /// Colour.
    pub color: Color,
    /// The text.
    pub text: String,
}
encode_fields!(TextPrimitive {
    pose: msg,
    billboard: bool,
    font_size: f64,
    scale_invariant: bool,
    color: msg,
    text: string,
});

/// `foxglove_msgs/msg/ModelPrimitive`: a 3D model by URL or embedded.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelPrimitive {
    /// Origin.
    pub pose: Pose,
    /// Scale along each axis.
    pub scale: Vector3,
    /// Colour, used when `override_color`.
    pub color: Color,
    /// Use `color` instead of the model's materials.
    pub override_color: bool,
    /// Model URL, or empty.
    pub url: String,
    /// Media type of `data` (`model/gltf-binary`).
    pub media_type: String,
    /// Embedded model, or empty.
    pub data: Vec<u8>,
}
encode_fields!(ModelPrimitive {
    pose: msg,
    scale: msg,
    color: msg,
    override_color: bool,
    url: string,
    media_type: string,
    data: bytes_seq,
});

/// `foxglove_msgs/msg/SceneEntity`: one object of the 3D scene, made of
/// primitives sharing a frame; unused primitive lists stay empty.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneEntity {
    /// Time of the entity.
    pub timestamp: Time,
    /// Frame of reference.
    pub frame_id: String,
    /// Identifier; an entity replaces the earlier one with the same id.
    pub id: String,
    /// Removed after this long; zero = until replaced or deleted.
    pub lifetime: Duration,
    /// Follow `frame_id` as it moves (true) or stay in the fixed frame.
    pub frame_locked: bool,
    /// User metadata, unique keys.
    pub metadata: Vec<KeyValuePair>,
    /// Arrows.
    pub arrows: Vec<ArrowPrimitive>,
    /// Cubes.
    pub cubes: Vec<CubePrimitive>,
    /// Spheres.
    pub spheres: Vec<SpherePrimitive>,
    /// Cylinders.
    pub cylinders: Vec<CylinderPrimitive>,
    /// Lines.
    pub lines: Vec<LinePrimitive>,
    /// Triangle lists.
    pub triangles: Vec<TriangleListPrimitive>,
    /// Texts.
    pub texts: Vec<TextPrimitive>,
    /// Models.
    pub models: Vec<ModelPrimitive>,
}
encode_fields!(SceneEntity {
    timestamp: msg,
    frame_id: string,
    id: string,
    lifetime: msg,
    frame_locked: bool,
    metadata: seq,
    arrows: seq,
    cubes: seq,
    spheres: seq,
    cylinders: seq,
    lines: seq,
    triangles: seq,
    texts: seq,
    models: seq,
});

/// `foxglove_msgs/msg/SceneEntityDeletion`: removes entities earlier than
/// `timestamp`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneEntityDeletion {
    /// Only entities before this are deleted.
    pub timestamp: Time,
    /// `type`: [`Self::MATCHING_ID`] or [`Self::ALL`].
    pub kind: u8,
    /// The id to delete, for `MATCHING_ID`.
    pub id: String,
}
impl SceneEntityDeletion {
    /// Delete the entity with `id`.
    pub const MATCHING_ID: u8 = 0;
    /// Delete every entity on the topic.
    pub const ALL: u8 = 1;
}
encode_fields!(SceneEntityDeletion {
    timestamp: msg,
    kind: u8,
    id: string
});

/// `foxglove_msgs/msg/SceneUpdate`: deletions, then entities to add or replace.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneUpdate {
    /// Deletions, applied first.
    pub deletions: Vec<SceneEntityDeletion>,
    /// Entities to add or replace.
    pub entities: Vec<SceneEntity>,
}
encode_fields!(SceneUpdate {
    deletions: seq,
    entities: seq
});
impl RosMessage for SceneUpdate {
    const TYPE_NAME: &'static str = "foxglove_msgs/msg/SceneUpdate";
}

/// `msg` as one CDR payload, header included (a fresh buffer; the MCAP
/// writer reuses its own).
pub fn to_cdr<M: Encode>(msg: &M) -> Result<Vec<u8>, Ros2Error> {
    let mut w = CdrWriter::new();
    msg.encode(&mut w)?;
    Ok(w.into_bytes())
}
