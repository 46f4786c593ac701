//! The `ros2msg` schema texts rosbag2 stores with each MCAP channel: the
//! top-level `.msg` text, then each type it pulls in, once, after a line of
//! 80 `=` and a `MSG: pkg/Type` line.
//!
//! [`full_text`] rebuilds them the way rosbag2 does (ros2/rosbag2, rolling
//! 25304dd3 and jazzy: `rosbag2_cpp/src/rosbag2_cpp/message_definitions/
//! local_message_definition_source.cpp`; humble d256a5ba, the same algorithm:
//! `rosbag2_storage_mcap/src/message_definition_cache.cpp`): a depth-first walk
//! from the root, each type's dependencies in sorted (`std::set`) order, each
//! preceded by `"\n"` and the delimiter, names as the `.msg` files spell them
//! (`geometry_msgs/Pose`, a bare `Vector3` resolved within its package).
//!
//! The definitions are the real `.msg` files with comments and blank lines
//! removed (which the format allows); field types, names, order, constants
//! and defaults are as in the sources named on each group below.

use std::collections::BTreeSet;

use super::Ros2Error;

/// `(name as referenced in .msg files, .msg text without comments)`.
const DEFINITIONS: &[(&str, &str)] = &[
    // ros2/rcl_interfaces, branch jazzy 003987ecb81a32802ab27dd6d325b8c6b8b813cc
    // (humble 5e01a28f differs in comments only).
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"),
    ("builtin_interfaces/Duration", "int32 sec\nuint32 nanosec\n"),
    // ros2/common_interfaces, branch jazzy 5283bd97b33584eb2246fc6134b2e948027e1c3c
    // (humble 53761cba and rolling c0c0bc57: the same files).
    ("std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n"),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Pose", "Point position\nQuaternion orientation\n"),
    ("geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"),
    ("geometry_msgs/Transform", "Vector3 translation\nQuaternion rotation\n"),
    ("geometry_msgs/Twist", "Vector3  linear\nVector3  angular\n"),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("trajectory_msgs/JointTrajectory", "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n"),
    ("trajectory_msgs/JointTrajectoryPoint", "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\nbuiltin_interfaces/Duration time_from_start\n"),
    ("trajectory_msgs/MultiDOFJointTrajectory", "std_msgs/Header header\nstring[] joint_names\nMultiDOFJointTrajectoryPoint[] points\n"),
    ("trajectory_msgs/MultiDOFJointTrajectoryPoint", "geometry_msgs/Transform[] transforms\ngeometry_msgs/Twist[] velocities\ngeometry_msgs/Twist[] accelerations\nbuiltin_interfaces/Duration time_from_start\n"),
    // PX4/px4_msgs, main a4a9864b3c40f0b7e5176e6543872a251b2e3c70 (2026-07-23; the
    // fields are those of release/1.15 to 1.18, MESSAGE_VERSION added in 1.16).
    ("px4_msgs/TrajectorySetpoint", "uint32 MESSAGE_VERSION = 0\nuint64 timestamp\nfloat32[3] position\nfloat32[3] velocity\nfloat32[3] acceleration\nfloat32[3] jerk\nfloat32 yaw\nfloat32 yawspeed\n"),
    // foxglove/schemas, tag ros-v3.1.0 19ca37c914b1a90bf1e4098e710293e1e78de912,
    // ros_foxglove_msgs/ros2/*.msg (package foxglove_msgs 3.1.0; main dd8b4f38
    // differs in a comment only).
    ("foxglove_msgs/ArrowPrimitive", "geometry_msgs/Pose pose\nfloat64 shaft_length\nfloat64 shaft_diameter\nfloat64 head_length\nfloat64 head_diameter\nfoxglove_msgs/Color color\n"),
    ("foxglove_msgs/Color", "float64 r\nfloat64 g\nfloat64 b\nfloat64 a\n"),
    ("foxglove_msgs/CubePrimitive", "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\nfoxglove_msgs/Color color\n"),
    ("foxglove_msgs/CylinderPrimitive", "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\nfloat64 bottom_scale\nfloat64 top_scale\nfoxglove_msgs/Color color\n"),
    ("foxglove_msgs/KeyValuePair", "string key\nstring value\n"),
    ("foxglove_msgs/LinePrimitive", "uint8 LINE_STRIP=0\nuint8 LINE_LOOP=1\nuint8 LINE_LIST=2\nuint8 type\ngeometry_msgs/Pose pose\nfloat64 thickness\nbool scale_invariant\ngeometry_msgs/Point[] points\nfoxglove_msgs/Color color\nfoxglove_msgs/Color[] colors\nuint32[] indices\n"),
    ("foxglove_msgs/ModelPrimitive", "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nfoxglove_msgs/Color color\nbool override_color\nstring url\nstring media_type\nuint8[] data\n"),
    ("foxglove_msgs/SceneEntity", "builtin_interfaces/Time timestamp\nstring frame_id\nstring id\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\nfoxglove_msgs/KeyValuePair[] metadata\nfoxglove_msgs/ArrowPrimitive[] arrows\nfoxglove_msgs/CubePrimitive[] cubes\nfoxglove_msgs/SpherePrimitive[] spheres\nfoxglove_msgs/CylinderPrimitive[] cylinders\nfoxglove_msgs/LinePrimitive[] lines\nfoxglove_msgs/TriangleListPrimitive[] triangles\nfoxglove_msgs/TextPrimitive[] texts\nfoxglove_msgs/ModelPrimitive[] models\n"),
    ("foxglove_msgs/SceneEntityDeletion", "builtin_interfaces/Time timestamp\nuint8 MATCHING_ID=0\nuint8 ALL=1\nuint8 type\nstring id\n"),
    ("foxglove_msgs/SceneUpdate", "foxglove_msgs/SceneEntityDeletion[] deletions\nfoxglove_msgs/SceneEntity[] entities\n"),
    ("foxglove_msgs/SpherePrimitive", "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\nfoxglove_msgs/Color color\n"),
    ("foxglove_msgs/TextPrimitive", "geometry_msgs/Pose pose\nbool billboard\nfloat64 font_size\nbool scale_invariant\nfoxglove_msgs/Color color\nstring text\n"),
    ("foxglove_msgs/TriangleListPrimitive", "geometry_msgs/Pose pose\ngeometry_msgs/Point[] points\nfoxglove_msgs/Color color\nfoxglove_msgs/Color[] colors\nuint32[] indices\n"),
];

/// The line before each dependency's name.
pub const DELIMITER: &str =
    "================================================================================\n";

/// The `.msg` field types that are not messages.
const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string",
];

/// `pkg/msg/Type` or `pkg/Type` → `pkg/Type`, the key of [`DEFINITIONS`].
fn short_name(name: &str) -> String {
    name.replacen("/msg/", "/", 1)
}

/// The `.msg` text of `name` (`pkg/Type` or `pkg/msg/Type`), comments removed.
pub fn definition(name: &str) -> Option<&'static str> {
    let key = short_name(name);
    DEFINITIONS
        .iter()
        .find(|(n, _)| *n == key)
        .map(|&(_, text)| text)
}

/// The message types a `.msg` text refers to, as rosbag2's field-type regex
/// finds them: each line's first word less any `[..]`, primitives left out,
/// bare names put in `package`; sorted and unique.
fn dependencies(text: &str, package: &str) -> BTreeSet<String> {
    text.lines()
        .filter_map(|line| line.split_whitespace().next())
        .map(|word| word.split('[').next().unwrap_or(word))
        .filter(|ty| !ty.starts_with('#') && !PRIMITIVES.contains(ty))
        .map(|ty| {
            if ty.contains('/') {
                ty.to_string()
            } else {
                format!("{package}/{ty}")
            }
        })
        .collect()
}

/// The complete `ros2msg` schema of `root` (`pkg/msg/Type`), as rosbag2
/// writes it into an MCAP Schema record.
pub fn full_text(root: &str) -> Result<String, Ros2Error> {
    fn walk(name: &str, seen: &mut BTreeSet<String>, out: &mut String) -> Result<(), Ros2Error> {
        let text = definition(name).ok_or_else(|| Ros2Error::UnknownType(name.to_string()))?;
        out.push_str(text);
        let package = name.split('/').next().unwrap_or_default();
        for dep in dependencies(text, package) {
            if seen.insert(dep.clone()) {
                out.push('\n');
                out.push_str(DELIMITER);
                out.push_str("MSG: ");
                out.push_str(&dep);
                out.push('\n');
                walk(&dep, seen, out)?;
            }
        }
        Ok(())
    }
    let mut out = String::new();
    walk(root, &mut BTreeSet::new(), &mut out)?;
    Ok(out)
}
