//! Hand-worked CDR bytes of each message type, the schema texts, and a
//! sample MCAP file with every type (written to `$ARSLRM_MCAP_SAMPLE` when
//! set, for `scripts/check_mcap.py`).

use super::msgs::*;
use super::schema::{full_text, DELIMITER};
use super::{McapOut, Ros2Error};

/// Expected bytes, spelt out field by field; padding is given by hand
/// (`pad(n)`), not computed, so the writer's alignment is checked.
#[derive(Default)]
struct Bytes(Vec<u8>);

impl Bytes {
    fn new() -> Self {
        Self(vec![0, 1, 0, 0])
    }
    fn pad(mut self, n: usize) -> Self {
        self.0.extend(std::iter::repeat_n(0, n));
        self
    }
    fn raw(mut self, b: &[u8]) -> Self {
        self.0.extend_from_slice(b);
        self
    }
    fn u32(self, v: u32) -> Self {
        self.raw(&v.to_le_bytes())
    }
    fn i32(self, v: i32) -> Self {
        self.raw(&v.to_le_bytes())
    }
    fn f32(self, v: f32) -> Self {
        self.raw(&v.to_le_bytes())
    }
    fn f64(self, v: f64) -> Self {
        self.raw(&v.to_le_bytes())
    }
    /// Offset of the next byte after the encapsulation header.
    fn at(&self) -> usize {
        self.0.len() - 4
    }
}

#[test]
fn joint_trajectory_bytes() {
    let msg = JointTrajectory {
        header: Header {
            stamp: Time { sec: 0, nanosec: 0 },
            frame_id: "map".into(),
        },
        joint_names: vec!["q7".into()],
        points: vec![JointTrajectoryPoint {
            positions: vec![1.5],
            time_from_start: Duration {
                sec: 0,
                nanosec: 500_000_000,
            },
            ..Default::default()
        }],
    };
    let want = Bytes::new()
        .i32(0) // 0 stamp.sec
        .u32(0) // 4 stamp.nanosec
        .u32(4) // 8 frame_id: length with NUL
        .raw(b"map\0") // 12
        .u32(1) // 16 joint_names count
        .u32(3) // 20 "q7" length
        .raw(b"q7\0") // 24..27
        .pad(1) // 27: a u32 next, aligned after the string
        .u32(1) // 28 points count
        .u32(1); // 32 positions count
    assert_eq!(want.at(), 36);
    let want = want
        .pad(4) // 36: float64 after a uint32 goes to 40
        .f64(1.5) // 40
        .u32(0) // 48 velocities: empty sequence, count alone
        .u32(0) // 52 accelerations
        .u32(0) // 56 effort
        .i32(0) // 60 time_from_start.sec
        .u32(500_000_000); // 64
    assert_eq!(to_cdr(&msg).unwrap(), want.0);
    assert_eq!(want.0.len(), 72);
}

#[test]
fn multi_dof_trajectory_bytes() {
    let msg = MultiDofJointTrajectory {
        header: Header {
            stamp: Time { sec: 2, nanosec: 3 },
            frame_id: "w".into(),
        },
        joint_names: vec!["uav".into()],
        points: vec![MultiDofJointTrajectoryPoint {
            transforms: vec![Transform {
                translation: Vector3 {
                    x: 1.0,
                    y: 2.0,
                    z: 3.0,
                },
                rotation: Quaternion::default(),
            }],
            time_from_start: Duration { sec: 1, nanosec: 5 },
            ..Default::default()
        }],
    };
    let want = Bytes::new()
        .i32(2)
        .u32(3)
        .u32(2) // 8
        .raw(b"w\0") // 12..14
        .pad(2) // 14
        .u32(1) // 16 joint_names
        .u32(4) // 20
        .raw(b"uav\0") // 24..28
        .u32(1) // 28 points
        .u32(1) // 32 transforms
        .pad(4) // 36 → 40
        .f64(1.0)
        .f64(2.0)
        .f64(3.0) // translation 40..64
        .f64(0.0)
        .f64(0.0)
        .f64(0.0)
        .f64(1.0) // rotation 64..96, identity by default as in the .msg
        .u32(0) // 96 velocities
        .u32(0) // 100 accelerations
        .i32(1) // 104
        .u32(5); // 108
    assert_eq!(to_cdr(&msg).unwrap(), want.0);
    assert_eq!(want.0.len(), 116);
}

#[test]
fn trajectory_setpoint_bytes() {
    let nan = f32::NAN;
    let msg = TrajectorySetpoint {
        timestamp: 0x0102_0304_0506_0708,
        position: [1.0, 2.0, -3.0],
        velocity: [0.5, 0.0, 0.0],
        acceleration: [0.0; 3],
        jerk: [nan; 3],
        yaw: 0.25,
        yawspeed: nan,
    };
    let mut want = Bytes::new().raw(&[8, 7, 6, 5, 4, 3, 2, 1]); // uint64 at 0, no count
    for v in [
        1.0, 2.0, -3.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, nan, nan, nan, 0.25, nan,
    ] {
        want = want.f32(v); // float32[3] × 4 and two float32, no counts or padding
    }
    assert_eq!(to_cdr(&msg).unwrap(), want.0);
    assert_eq!(want.0.len(), 4 + 8 + 14 * 4);
}

#[test]
fn scene_update_bytes() {
    assert_eq!(
        to_cdr(&SceneUpdate::default()).unwrap(),
        [0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    );
    let msg = SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: Time { sec: 1, nanosec: 0 },
            kind: SceneEntityDeletion::ALL,
            id: String::new(),
        }],
        entities: vec![],
    };
    let want = Bytes::new()
        .u32(1) // 0 deletions
        .i32(1) // 4
        .u32(0) // 8
        .raw(&[1]) // 12 type = ALL
        .pad(3) // 13 → 16
        .u32(1) // 16 "" is its NUL alone
        .raw(&[0]) // 20
        .pad(3) // 21 → 24
        .u32(0); // 24 entities
    assert_eq!(to_cdr(&msg).unwrap(), want.0);
}

#[test]
fn scene_entity_bytes() {
    let color = Color {
        r: 1.0,
        g: 0.5,
        b: 0.0,
        a: 1.0,
    };
    let msg = SceneEntity {
        timestamp: Time { sec: 0, nanosec: 7 },
        frame_id: "map".into(),
        id: "path".into(),
        frame_locked: true,
        lines: vec![LinePrimitive {
            kind: LinePrimitive::LINE_STRIP,
            thickness: 0.02,
            points: vec![Point {
                x: 1.0,
                y: 0.0,
                z: 2.0,
            }],
            color,
            ..Default::default()
        }],
        ..Default::default()
    };
    let pose = |b: Bytes| (0..7).fold(b, |b, i| b.f64(if i == 6 { 1.0 } else { 0.0 }));
    let want = Bytes::new()
        .i32(0)
        .u32(7)
        .u32(4) // 8
        .raw(b"map\0") // 12
        .u32(5) // 16
        .raw(b"path\0") // 20..25
        .pad(3) // → 28
        .i32(0) // 28 lifetime
        .u32(0) // 32
        .raw(&[1]) // 36 frame_locked
        .pad(3) // → 40
        .u32(0) // 40 metadata
        .u32(0) // arrows
        .u32(0) // cubes
        .u32(0) // spheres
        .u32(0) // cylinders
        .u32(1) // 60 lines
        .raw(&[LinePrimitive::LINE_STRIP]); // 64 type
    assert_eq!(want.at(), 65);
    let want = pose(want.pad(7)) // pose at 72
        .f64(0.02) // 128 thickness
        .raw(&[0]) // 136 scale_invariant
        .pad(3)
        .u32(1) // 140 points
        .f64(1.0) // 144
        .f64(0.0)
        .f64(2.0)
        .f64(1.0) // 168 color
        .f64(0.5)
        .f64(0.0)
        .f64(1.0)
        .u32(0) // 200 colors
        .u32(0) // 204 indices
        .u32(0) // 208 triangles
        .u32(0) // texts
        .u32(0); // models
    assert_eq!(to_cdr(&msg).unwrap(), want.0);
}

#[test]
fn model_and_text_bytes() {
    let model = ModelPrimitive {
        url: String::new(),
        media_type: "model/gltf-binary".into(),
        data: vec![0xde, 0xad],
        ..Default::default()
    };
    let bytes = to_cdr(&model).unwrap();
    // pose 56 + scale 24 + color 32 = 112, bool at 112, pad 3, url (4 + 1) at
    // 116, pad 3, media_type (4 + 18) at 124, pad 2, data count at 148, 2 bytes.
    assert_eq!(bytes.len(), 4 + 154);
    assert_eq!(&bytes[4 + 148..], &[2, 0, 0, 0, 0xde, 0xad]);
    let text = TextPrimitive {
        text: "q7".into(),
        ..Default::default()
    };
    let bytes = to_cdr(&text).unwrap();
    // pose 56, billboard at 56, pad to 64, font_size, bool at 72, pad,
    // color at 80, text at 112.
    assert_eq!(bytes.len(), 4 + 112 + 4 + 3);
    assert_eq!(&bytes[4 + 112..], &[3, 0, 0, 0, b'q', b'7', 0]);
}

#[test]
fn times_split_and_range() {
    assert_eq!(
        Time::from_nanos(1_500_000_001).unwrap(),
        Time {
            sec: 1,
            nanosec: 500_000_001
        }
    );
    assert_eq!(
        Duration::from_secs_f64(-0.25).unwrap(),
        Duration {
            sec: -1,
            nanosec: 750_000_000
        }
    );
    assert_eq!(
        Time::from_secs_f64(2.000_000_000_4).unwrap(),
        Time { sec: 2, nanosec: 0 }
    );
    assert!(matches!(
        Time::from_nanos(u64::MAX),
        Err(Ros2Error::TimeOutOfRange { .. })
    ));
    assert!(Duration::from_secs_f64(f64::NAN).is_err());
    assert!(Duration::from_secs_f64(3e9).is_err());
}

#[test]
fn joint_trajectory_schema_text() {
    let d = DELIMITER;
    let want = format!(
        "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n\
         \n{d}MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
         \n{d}MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n\
         \n{d}MSG: trajectory_msgs/JointTrajectoryPoint\nfloat64[] positions\nfloat64[] velocities\n\
         float64[] accelerations\nfloat64[] effort\nbuiltin_interfaces/Duration time_from_start\n\
         \n{d}MSG: builtin_interfaces/Duration\nint32 sec\nuint32 nanosec\n"
    );
    assert_eq!(JointTrajectory::schema_text().unwrap(), want);
    assert_eq!(d.len(), 81);
}

/// The `MSG:` names of a schema text, in order.
fn blocks(text: &str) -> Vec<&str> {
    text.lines()
        .filter_map(|l| l.strip_prefix("MSG: "))
        .collect()
}

#[test]
fn schema_blocks_in_rosbag2_order() {
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let text = TrajectorySetpoint::schema_text().unwrap();
    assert!(blocks(&text).is_empty());
    assert!(text.starts_with("uint32 MESSAGE_VERSION = 0\nuint64 timestamp\nfloat32[3] position\n"));
    assert_eq!(
        blocks(&MultiDofJointTrajectory::schema_text().unwrap()),
        s(&[
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "trajectory_msgs/MultiDOFJointTrajectoryPoint",
            "builtin_interfaces/Duration",
            "geometry_msgs/Transform",
            "geometry_msgs/Quaternion",
            "geometry_msgs/Vector3",
            "geometry_msgs/Twist",
        ])
    );
    let fg = |t: &str| format!("foxglove_msgs/{t}");
    let want: Vec<String> = [
        fg("SceneEntity"),
        "builtin_interfaces/Duration".into(),
        "builtin_interfaces/Time".into(),
        fg("ArrowPrimitive"),
        fg("Color"),
        "geometry_msgs/Pose".into(),
        "geometry_msgs/Point".into(),
        "geometry_msgs/Quaternion".into(),
        fg("CubePrimitive"),
        "geometry_msgs/Vector3".into(),
        fg("CylinderPrimitive"),
        fg("KeyValuePair"),
        fg("LinePrimitive"),
        fg("ModelPrimitive"),
        fg("SpherePrimitive"),
        fg("TextPrimitive"),
        fg("TriangleListPrimitive"),
        fg("SceneEntityDeletion"),
    ]
    .into();
    assert_eq!(blocks(&SceneUpdate::schema_text().unwrap()), want);
    assert!(matches!(
        full_text("nav_msgs/msg/Path"),
        Err(Ros2Error::UnknownType(_))
    ));
}

// ---- the sample file --------------------------------------------------------

/// Topic names of the sample (and of the exporter).
const UAV: &str = "/arslrm/uav_trajectory";
const ARM: &str = "/arslrm/arm_trajectory";
const SETPOINT: &str = "/fmu/in/trajectory_setpoint";
const SCENE: &str = "/arslrm/scene";

const MS: u64 = 1_000_000;

/// A UAV trajectory of three points starting `k` × 0.1 m further right.
fn uav_msg(k: usize, stamp_ns: u64) -> MultiDofJointTrajectory {
    let points = (0..3)
        .map(|i| {
            let t = 0.5 * i as f64;
            let x = 0.1 * k as f64 + t;
            let half_pitch = 0.05 * t;
            MultiDofJointTrajectoryPoint {
                transforms: vec![Transform {
                    translation: Vector3 { x, y: 0.0, z: 1.5 },
                    rotation: Quaternion {
                        x: 0.0,
                        y: half_pitch.sin(),
                        z: 0.0,
                        w: half_pitch.cos(),
                    },
                }],
                velocities: vec![Twist {
                    linear: Vector3 {
                        x: 1.0,
                        y: 0.0,
                        z: 0.0,
                    },
                    angular: Vector3 {
                        x: 0.0,
                        y: 0.1,
                        z: 0.0,
                    },
                }],
                accelerations: vec![Twist::default()],
                time_from_start: Duration::from_secs_f64(t).unwrap(),
            }
        })
        .collect();
    MultiDofJointTrajectory {
        header: Header {
            stamp: Time::from_nanos(stamp_ns).unwrap(),
            frame_id: "map".into(),
        },
        joint_names: vec!["base_link".into()],
        points,
    }
}

/// An arm trajectory (joint q7) of two points.
fn arm_msg(k: usize, stamp_ns: u64) -> JointTrajectory {
    JointTrajectory {
        header: Header {
            stamp: Time::from_nanos(stamp_ns).unwrap(),
            frame_id: "base_link".into(),
        },
        joint_names: vec!["q7".into()],
        points: (0..2)
            .map(|i| JointTrajectoryPoint {
                positions: vec![-1.0 + 0.25 * (k + i) as f64],
                velocities: vec![0.5],
                accelerations: vec![],
                effort: vec![],
                time_from_start: Duration::from_secs_f64(0.5 * i as f64).unwrap(),
            })
            .collect(),
    }
}

/// A PX4 setpoint at `t_ns` (NED: up is -z); jerk and yawspeed uncontrolled.
fn setpoint_msg(k: usize, t_ns: u64) -> TrajectorySetpoint {
    TrajectorySetpoint {
        timestamp: t_ns / 1000,
        position: [0.1 * k as f32, 0.0, -1.5],
        velocity: [1.0, 0.0, 0.0],
        acceleration: [0.0, 0.0, 0.0],
        jerk: [f32::NAN; 3],
        yaw: 0.0,
        yawspeed: f32::NAN,
    }
}

/// The scene: every primitive type once (a planned path as a line strip).
fn scene_msg(stamp_ns: u64) -> SceneUpdate {
    let stamp = Time::from_nanos(stamp_ns).unwrap();
    let grey = Color {
        r: 0.5,
        g: 0.5,
        b: 0.5,
        a: 1.0,
    };
    let at = |x: f64, z: f64| Pose {
        position: Point { x, y: 0.0, z },
        orientation: Quaternion::default(),
    };
    let size = Vector3 {
        x: 0.2,
        y: 0.2,
        z: 0.2,
    };
    SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: stamp,
            kind: SceneEntityDeletion::MATCHING_ID,
            id: "old".into(),
        }],
        entities: vec![
            SceneEntity {
                timestamp: stamp,
                frame_id: "map".into(),
                id: "planned_path".into(),
                metadata: vec![KeyValuePair {
                    key: "planner".into(),
                    value: "rada".into(),
                }],
                lines: vec![LinePrimitive {
                    kind: LinePrimitive::LINE_STRIP,
                    pose: Pose::default(),
                    thickness: 0.02,
                    scale_invariant: false,
                    points: (0..4)
                        .map(|i| Point {
                            x: 0.5 * i as f64,
                            y: 0.0,
                            z: 1.5 + 0.1 * i as f64,
                        })
                        .collect(),
                    color: Color {
                        r: 0.0,
                        g: 0.8,
                        b: 0.2,
                        a: 1.0,
                    },
                    colors: vec![],
                    indices: vec![],
                }],
                ..Default::default()
            },
            SceneEntity {
                timestamp: stamp,
                frame_id: "map".into(),
                id: "all_primitives".into(),
                lifetime: Duration::from_secs_f64(2.5).unwrap(),
                frame_locked: true,
                arrows: vec![ArrowPrimitive {
                    pose: at(0.0, 1.5),
                    shaft_length: 0.3,
                    shaft_diameter: 0.02,
                    head_length: 0.1,
                    head_diameter: 0.05,
                    color: grey,
                }],
                cubes: vec![CubePrimitive {
                    pose: at(2.0, 0.5),
                    size,
                    color: grey,
                }],
                spheres: vec![SpherePrimitive {
                    pose: at(1.0, 1.0),
                    size,
                    color: grey,
                }],
                cylinders: vec![CylinderPrimitive {
                    pose: at(1.5, 1.0),
                    size,
                    bottom_scale: 1.0,
                    top_scale: 0.5,
                    color: grey,
                }],
                triangles: vec![TriangleListPrimitive {
                    pose: Pose::default(),
                    points: vec![
                        Point::default(),
                        Point {
                            x: 1.0,
                            ..Default::default()
                        },
                        Point {
                            z: 1.0,
                            ..Default::default()
                        },
                    ],
                    color: grey,
                    colors: vec![grey, grey, grey],
                    indices: vec![0, 1, 2],
                }],
                texts: vec![TextPrimitive {
                    pose: at(0.0, 2.0),
                    billboard: true,
                    font_size: 12.0,
                    scale_invariant: true,
                    color: grey,
                    text: "goal".into(),
                }],
                models: vec![ModelPrimitive {
                    pose: at(0.0, 0.0),
                    scale: Vector3 {
                        x: 1.0,
                        y: 1.0,
                        z: 1.0,
                    },
                    color: grey,
                    override_color: false,
                    url: "package://arslrm/uav.glb".into(),
                    media_type: String::new(),
                    data: vec![],
                }],
                ..Default::default()
            },
        ],
    }
}

/// The sample file: 2 UAV and arm trajectories, 5 setpoints at 10 Hz, 2
/// scene updates, written in time order.
fn sample() -> Result<Vec<u8>, Ros2Error> {
    let mut out = McapOut::new()?;
    let uav = out.add_channel::<MultiDofJointTrajectory>(UAV)?;
    let arm = out.add_channel::<JointTrajectory>(ARM)?;
    let sp = out.add_channel::<TrajectorySetpoint>(SETPOINT)?;
    let scene = out.add_channel::<SceneUpdate>(SCENE)?;
    for k in 0..5 {
        let t = 1_000 * MS + k as u64 * 100 * MS;
        if k % 2 == 0 && k < 4 {
            out.write(&scene, t, &scene_msg(t))?;
            out.write(&uav, t + 1, &uav_msg(k, t))?;
            out.write(&arm, t + 2, &arm_msg(k, t))?;
        }
        out.write(&sp, t + 3, &setpoint_msg(k, t + 3))?;
    }
    out.finish()
}

#[test]
fn sample_file_is_deterministic_and_reads_back() {
    let bytes = sample().unwrap();
    assert_eq!(bytes, sample().unwrap(), "same messages, same bytes");
    assert!(bytes.starts_with(b"\x89MCAP0\r\n") && bytes.ends_with(b"\x89MCAP0\r\n"));

    let mut counts = std::collections::BTreeMap::new();
    let mut last = std::collections::BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.clone();
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(
            (
                m.channel.message_encoding.as_str(),
                schema.encoding.as_str()
            ),
            ("cdr", "ros2msg")
        );
        let n = counts.entry(topic.clone()).or_insert(0u32);
        *n += 1;
        assert_eq!(m.sequence, *n);
        assert_eq!(m.log_time, m.publish_time);
        assert!(last.insert(topic.clone(), m.log_time) < Some(m.log_time));
        let t = m.log_time;
        let k = ((t - 1_000 * MS) / (100 * MS)) as usize;
        let (want, name) = match topic.as_str() {
            UAV => (
                to_cdr(&uav_msg(k, t - 1)),
                MultiDofJointTrajectory::TYPE_NAME,
            ),
            ARM => (to_cdr(&arm_msg(k, t - 2)), JointTrajectory::TYPE_NAME),
            SETPOINT => (to_cdr(&setpoint_msg(k, t)), TrajectorySetpoint::TYPE_NAME),
            SCENE => (to_cdr(&scene_msg(t)), SceneUpdate::TYPE_NAME),
            other => panic!("unexpected topic {other}"),
        };
        assert_eq!(schema.name, name);
        assert_eq!(&m.data[..], &want.unwrap()[..]);
    }
    let counts: Vec<_> = counts.iter().map(|(t, n)| (t.as_str(), *n)).collect();
    assert_eq!(counts, [(ARM, 2), (SCENE, 2), (UAV, 2), (SETPOINT, 5)]);
    // Sizes: a setpoint is 68 bytes; the file's Header record (opcode 1 after
    // the 8-byte magic, u64 length) starts with the profile string "ros2".
    assert_eq!(to_cdr(&setpoint_msg(0, 0)).unwrap().len(), 68);
    assert_eq!(bytes[8], 0x01);
    assert_eq!(&bytes[17..25], b"\x04\x00\x00\x00ros2");
    assert!(bytes
        .windows(super::mcap_out::LIBRARY.len())
        .any(|w| w == super::mcap_out::LIBRARY.as_bytes()));
    if let Some(path) = std::env::var_os("ARSLRM_MCAP_SAMPLE") {
        std::fs::write(&path, &bytes).unwrap();
    }
}

#[test]
fn writer_refuses_bad_input() {
    let mut out = McapOut::new().unwrap();
    let sp = out.add_channel::<TrajectorySetpoint>(SETPOINT).unwrap();
    assert!(matches!(
        out.add_channel::<SceneUpdate>(SETPOINT),
        Err(Ros2Error::DuplicateTopic(_))
    ));
    out.write(&sp, 5, &TrajectorySetpoint::default()).unwrap();
    assert!(matches!(
        out.write(&sp, 5, &TrajectorySetpoint::default()),
        Err(Ros2Error::TimeNotIncreasing {
            prev_ns: 5,
            time_ns: 5,
            ..
        })
    ));
    let mut other = McapOut::new().unwrap();
    let scene = other.add_channel::<SceneUpdate>(SCENE).unwrap();
    assert!(matches!(
        out.write(&scene, 9, &SceneUpdate::default()),
        Err(Ros2Error::UnknownChannel(_))
    ));
    out.finish().unwrap();
}
