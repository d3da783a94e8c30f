//! ROS 2 messages, as bytes: the one module that knows CDR and the ROS 2 types tether speaks
//! (docs/ros2.md). A mission's state becomes `geometry_msgs/msg/PoseStamped`,
//! `nav_msgs/msg/Path` and the rest, encoded as plain little-endian CDR behind the 4-byte
//! encapsulation header, with each type's name, its REP-2016 hash (RIHS01, pinned here and
//! recomputed by a test with an independent implementation) and its `.msg` definition with its
//! dependencies (what MCAP's `ros2msg` schemas carry).
//!
//! Sans-IO: it turns values into bytes and names; the MCAP writer and the live publisher put
//! them somewhere.

/// One ROS 2 message type tether publishes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RosType {
    /// `package/msg/Name`.
    pub name: &'static str,
    /// REP-2016's type hash of the Jazzy definition.
    pub rihs01: &'static str,
    /// The `.msg` definition with its dependencies, as MCAP's `ros2msg` encoding wants it.
    pub definition: &'static str,
}

impl RosType {
    /// The DDS type name rmw_zenoh keys carry: `package::msg::dds_::Name_`.
    pub fn dds_name(&self) -> String {
        let mut parts = self.name.split('/');
        let (pkg, _, name) = (
            parts.next().unwrap_or_default(),
            parts.next(),
            parts.next().unwrap_or_default(),
        );
        format!("{pkg}::msg::dds_::{name}_")
    }
}

/// A dependency's definition behind MCAP's `ros2msg` separator line, each written once.
macro_rules! dep {
    ($name:literal, $text:literal) => {
        concat!(
            "================================================================================\nMSG: ",
            $name,
            "\n",
            $text
        )
    };
    (time) => { dep!("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n") };
    (duration) => { dep!("builtin_interfaces/Duration", "int32 sec\nuint32 nanosec\n") };
    (header) => { dep!("std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n") };
    (pose_stamped) => { dep!("geometry_msgs/PoseStamped", "std_msgs/Header header\nPose pose\n") };
    (pose) => { dep!("geometry_msgs/Pose", "Point position\nQuaternion orientation\n") };
    (point) => { dep!("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n") };
    (quaternion) => {
        dep!("geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n")
    };
    (vector3) => { dep!("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n") };
    (color) => { dep!("std_msgs/ColorRGBA", "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n") };
    (compressed_image) => {
        dep!("sensor_msgs/CompressedImage", "std_msgs/Header header\nstring format\nuint8[] data\n")
    };
    (uv) => { dep!("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n") };
    (mesh_file) => { dep!("visualization_msgs/MeshFile", "string filename\nuint8[] data\n") };
    (marker) => {
        dep!(
            "visualization_msgs/Marker",
            "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\n\
             int32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\n\
             int32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\n\
             int32 ARROW_STRIP=12\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n\
             std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
             geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
             builtin_interfaces/Duration lifetime\nbool frame_locked\n\
             geometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\n\
             string texture_resource\nsensor_msgs/CompressedImage texture\n\
             UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\n\
             MeshFile mesh_file\nbool mesh_use_embedded_materials\n"
        )
    };
}

pub mod ugv;

pub const CLOCK: RosType = RosType {
    name: "rosgraph_msgs/msg/Clock",
    rihs01: "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
    definition: concat!("builtin_interfaces/Time clock\n", dep!(time)),
};

pub const POSE_STAMPED: RosType = RosType {
    name: "geometry_msgs/msg/PoseStamped",
    rihs01: "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
    definition: concat!(
        "std_msgs/Header header\nPose pose\n",
        dep!(header),
        dep!(time),
        dep!(pose),
        dep!(point),
        dep!(quaternion)
    ),
};

pub const FLOAT32: RosType = RosType {
    name: "std_msgs/msg/Float32",
    rihs01: "RIHS01_7170d3d8f841f7be3172ce5f4f59f3a4d7f63b0447e8b33327601ad64d83d6e2",
    definition: "float32 data\n",
};

pub const PATH: RosType = RosType {
    name: "nav_msgs/msg/Path",
    rihs01: "RIHS01_1957a5bb3cee5da65c4e52e52b65a93df227efce4c20f8458b36e73066ca334b",
    definition: concat!(
        "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
        dep!(header),
        dep!(time),
        dep!(pose_stamped),
        dep!(pose),
        dep!(point),
        dep!(quaternion)
    ),
};

pub const POINT_STAMPED: RosType = RosType {
    name: "geometry_msgs/msg/PointStamped",
    rihs01: "RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897",
    definition: concat!(
        "std_msgs/Header header\nPoint point\n",
        dep!(header),
        dep!(time),
        dep!(point)
    ),
};

pub const MARKER_ARRAY: RosType = RosType {
    name: "visualization_msgs/msg/MarkerArray",
    rihs01: "RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf",
    definition: concat!(
        "Marker[] markers\n",
        dep!(marker),
        dep!(header),
        dep!(time),
        dep!(pose),
        dep!(point),
        dep!(quaternion),
        dep!(vector3),
        dep!(color),
        dep!(duration),
        dep!(compressed_image),
        dep!(uv),
        dep!(mesh_file)
    ),
};

pub const STRING: RosType = RosType {
    name: "std_msgs/msg/String",
    rihs01: "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
    definition: "string data\n",
};

/// Every type tether publishes.
pub const TYPES: [RosType; 7] = [
    CLOCK,
    POSE_STAMPED,
    FLOAT32,
    PATH,
    POINT_STAMPED,
    MARKER_ARRAY,
    STRING,
];

/// A plain CDR (XCDR1, little endian) body behind its encapsulation header: each primitive
/// aligned to its size from the body's start, strings as a u32 length with the NUL counted,
/// sequences as a u32 count then their elements.
#[derive(Debug, Clone, Default)]
pub struct Cdr {
    buf: Vec<u8>,
}

/// The encapsulation header of little-endian plain CDR.
pub const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

impl Cdr {
    pub fn new() -> Self {
        Self {
            buf: CDR_LE.to_vec(),
        }
    }

    fn align(&mut self, n: usize) {
        let at = self.buf.len() - CDR_LE.len();
        let pad = (n - at % n) % n;
        self.buf.extend(std::iter::repeat_n(0u8, pad));
    }

    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.buf.push(v);
        self
    }
    pub fn bool(&mut self, v: bool) -> &mut Self {
        self.u8(v as u8)
    }
    /// A primitive's little-endian bytes, aligned to its size.
    fn primitive<const N: usize>(&mut self, bytes: [u8; N]) -> &mut Self {
        self.align(N);
        self.buf.extend_from_slice(&bytes);
        self
    }
    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.primitive(v.to_le_bytes())
    }
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.primitive(v.to_le_bytes())
    }
    pub fn f32(&mut self, v: f32) -> &mut Self {
        self.primitive(v.to_le_bytes())
    }
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.primitive(v.to_le_bytes())
    }
    pub fn string(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
        self
    }
    /// A sequence's length; its elements follow.
    pub fn len(&mut self, n: usize) -> &mut Self {
        self.u32(n as u32)
    }

    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

/// The frame every pose and point is in: metres, the scenario's axes.
pub const FRAME: &str = "map";

/// `builtin_interfaces/Time` of mission time `t` (s).
fn time(c: &mut Cdr, t: f64) {
    let ns = (t.max(0.0) * 1e9).round() as u64;
    c.i32((ns / 1_000_000_000) as i32)
        .u32((ns % 1_000_000_000) as u32);
}

fn header(c: &mut Cdr, t: f64) {
    time(c, t);
    c.string(FRAME);
}

/// A planar pose: (x, y) m on the ground plane z = 0, yaw rad about z.
fn pose(c: &mut Cdr, x: f64, y: f64, yaw: f64) {
    c.f64(x).f64(y).f64(0.0);
    let h = yaw / 2.0;
    c.f64(0.0).f64(0.0).f64(h.sin()).f64(h.cos());
}

/// `rosgraph_msgs/msg/Clock` at mission time `t` (s).
pub fn clock(t: f64) -> Vec<u8> {
    let mut c = Cdr::new();
    time(&mut c, t);
    c.finish()
}

/// `geometry_msgs/msg/PoseStamped` stamped `t` (s), at (x, y) m facing `yaw` rad.
pub fn pose_stamped(t: f64, x: f64, y: f64, yaw: f64) -> Vec<u8> {
    let mut c = Cdr::new();
    header(&mut c, t);
    pose(&mut c, x, y, yaw);
    c.finish()
}

/// `std_msgs/msg/Float32`.
pub fn float32(v: f32) -> Vec<u8> {
    let mut c = Cdr::new();
    c.f32(v);
    c.finish()
}

/// `nav_msgs/msg/Path` stamped `t` (s) through `points` (m), each pose facing the next.
pub fn path(t: f64, points: &[[f64; 2]]) -> Vec<u8> {
    let mut c = Cdr::new();
    header(&mut c, t);
    c.len(points.len());
    for (i, p) in points.iter().enumerate() {
        let next = points.get(i + 1).unwrap_or(p);
        let yaw = if next == p {
            0.0
        } else {
            (next[1] - p[1]).atan2(next[0] - p[0])
        };
        header(&mut c, t);
        pose(&mut c, p[0], p[1], yaw);
    }
    c.finish()
}

/// `geometry_msgs/msg/PointStamped` stamped `t` (s) at (x, y) m.
pub fn point_stamped(t: f64, x: f64, y: f64) -> Vec<u8> {
    let mut c = Cdr::new();
    header(&mut c, t);
    c.f64(x).f64(y).f64(0.0);
    c.finish()
}

/// `std_msgs/msg/String`.
pub fn string(s: &str) -> Vec<u8> {
    let mut c = Cdr::new();
    c.string(s);
    c.finish()
}

/// A target's state, as its marker's colour says it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TargetLook {
    /// Not yet processed: grey.
    Pending,
    /// Being processed: yellow.
    Processing,
    /// Processed: green.
    Done,
    /// Abandoned, to be retried: orange.
    Abandoned,
    /// Given up: red.
    Unserviceable,
}

impl TargetLook {
    /// RGBA, 0-1.
    pub fn rgba(self) -> [f32; 4] {
        match self {
            TargetLook::Pending => [0.6, 0.6, 0.6, 1.0],
            TargetLook::Processing => [1.0, 0.85, 0.0, 1.0],
            TargetLook::Done => [0.1, 0.7, 0.2, 1.0],
            TargetLook::Abandoned => [1.0, 0.5, 0.0, 1.0],
            TargetLook::Unserviceable => [0.85, 0.1, 0.1, 1.0],
        }
    }
}

/// Metres: the diameter of a target's sphere.
pub const TARGET_MARKER_M: f64 = 1.0;

/// `visualization_msgs/msg/MarkerArray` stamped `t` (s): one sphere per target (namespace
/// `targets`, id = the target's index) at its position, coloured by its state.
pub fn target_markers(t: f64, targets: &[([f64; 2], TargetLook)]) -> Vec<u8> {
    let mut c = Cdr::new();
    c.len(targets.len());
    for (i, (p, look)) in targets.iter().enumerate() {
        header(&mut c, t);
        c.string("targets").i32(i as i32).i32(2).i32(0); // SPHERE, ADD
        pose(&mut c, p[0], p[1], 0.0);
        c.f64(TARGET_MARKER_M)
            .f64(TARGET_MARKER_M)
            .f64(TARGET_MARKER_M);
        for v in look.rgba() {
            c.f32(v);
        }
        c.i32(0).u32(0).bool(false); // lifetime 0: for ever; not frame-locked
        c.len(0).len(0); // points, colors
        c.string(""); // texture_resource
        header(&mut c, t); // texture: an empty CompressedImage
        c.string("").len(0);
        c.len(0); // uv_coordinates
        c.string("").string(""); // text, mesh_resource
        c.string("").len(0); // mesh_file
        c.bool(false);
    }
    c.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdr_aligns_from_the_body_and_counts_the_nul() {
        let mut c = Cdr::new();
        c.u8(1).f64(2.0).string("ab");
        let b = c.finish();
        assert_eq!(&b[..4], &CDR_LE);
        assert_eq!(b[4], 1);
        assert_eq!(&b[5..12], &[0; 7], "f64 aligned to 8 from the body's start");
        assert_eq!(&b[12..20], &2.0f64.to_le_bytes());
        assert_eq!(&b[20..24], &3u32.to_le_bytes());
        assert_eq!(&b[24..], b"ab\0");
    }

    #[test]
    fn a_pose_stamped_is_byte_for_byte_what_cdr_says() {
        let b = pose_stamped(1.5, 3.0, 4.0, 0.0);
        let mut want = CDR_LE.to_vec();
        want.extend(1i32.to_le_bytes());
        want.extend(500_000_000u32.to_le_bytes());
        want.extend(4u32.to_le_bytes());
        want.extend(b"map\0");
        for v in [3.0f64, 4.0, 0.0, 0.0, 0.0, 0.0, 1.0] {
            want.extend(v.to_le_bytes());
        }
        assert_eq!(b, want);
    }

    #[test]
    fn dds_names_follow_rmw_zenoh() {
        assert_eq!(
            POSE_STAMPED.dds_name(),
            "geometry_msgs::msg::dds_::PoseStamped_"
        );
        assert!(TYPES.iter().all(|t| t.rihs01.len() == 7 + 64));
    }
}

/// A topic tether publishes, and its type (docs/ros2.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    Clock,
    UavPose,
    UgvPose,
    UavFuel,
    Plan,
    RefuelSite,
    Targets,
    Events,
}

impl Topic {
    pub const ALL: [Topic; 8] = [
        Topic::Clock,
        Topic::UavPose,
        Topic::UgvPose,
        Topic::UavFuel,
        Topic::Plan,
        Topic::RefuelSite,
        Topic::Targets,
        Topic::Events,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Topic::Clock => "/clock",
            Topic::UavPose => "/tether/uav/pose",
            Topic::UgvPose => "/tether/ugv/pose",
            Topic::UavFuel => "/tether/uav/fuel",
            Topic::Plan => "/tether/plan",
            Topic::RefuelSite => "/tether/refuel_site",
            Topic::Targets => "/tether/targets",
            Topic::Events => "/tether/events",
        }
    }

    pub fn ros_type(self) -> RosType {
        match self {
            Topic::Clock => CLOCK,
            Topic::UavPose | Topic::UgvPose => POSE_STAMPED,
            Topic::UavFuel => FLOAT32,
            Topic::Plan => PATH,
            Topic::RefuelSite => POINT_STAMPED,
            Topic::Targets => MARKER_ARRAY,
            Topic::Events => STRING,
        }
    }
}

/// Turns event-log lines into the ROS 2 messages of [`Topic`], in order: the MCAP export and
/// the live publisher both read a mission through it, so both carry the same messages.
#[derive(Debug, Clone, Default)]
pub struct Translator {
    targets: Vec<([f64; 2], TargetLook)>,
}

impl Translator {
    /// The messages one log line makes, each `(topic, CDR bytes)`; `json` is the line's text
    /// (`/tether/events` carries it as it is).
    pub fn line(&mut self, line: &crate::LogLine, json: &str) -> Vec<(Topic, Vec<u8>)> {
        use crate::Event as E;
        let t = line.t;
        let mut out = Vec::with_capacity(4);
        match &line.event {
            E::MissionStart { targets, .. } => {
                self.targets = targets.iter().map(|p| (*p, TargetLook::Pending)).collect();
                out.push((Topic::Targets, target_markers(t, &self.targets)));
            }
            &E::Uav { x, y, fuel, .. } => {
                out.push((Topic::Clock, clock(t)));
                out.push((Topic::UavPose, pose_stamped(t, x, y, 0.0)));
                out.push((Topic::UavFuel, float32(fuel as f32)));
            }
            &E::Ugv { x, y, heading, .. } => {
                out.push((Topic::UgvPose, pose_stamped(t, x, y, heading)))
            }
            E::Plan { segments } => {
                let mut points: Vec<[f64; 2]> = Vec::new();
                for s in segments {
                    let on: Vec<[f64; 2]> = s
                        .targets
                        .iter()
                        .filter_map(|&i| self.targets.get(i).map(|t| t.0))
                        .collect();
                    for p in std::iter::once(s.start).chain(on).chain([s.end]) {
                        if points.last() != Some(&p) {
                            points.push(p);
                        }
                    }
                }
                out.push((Topic::Plan, path(t, &points)));
            }
            &E::SiteUpdate { x, y, .. } => out.push((Topic::RefuelSite, point_stamped(t, x, y))),
            E::ProcessingStart { target } => {
                self.look(*target, TargetLook::Processing, t, &mut out)
            }
            E::ProcessingDone { target, .. } => self.look(*target, TargetLook::Done, t, &mut out),
            E::ProcessingAbandoned { target } | E::ProcessingSkipped { target } => {
                self.look(*target, TargetLook::Abandoned, t, &mut out)
            }
            E::TargetUnserviceable { target, .. } => {
                self.look(*target, TargetLook::Unserviceable, t, &mut out)
            }
            _ => {}
        }
        out.push((Topic::Events, string(json)));
        out
    }

    fn look(&mut self, i: usize, look: TargetLook, t: f64, out: &mut Vec<(Topic, Vec<u8>)>) {
        if let Some(target) = self.targets.get_mut(i) {
            target.1 = look;
        }
        out.push((Topic::Targets, target_markers(t, &self.targets)));
    }
}

/// How tether's publishers appear in a ROS 2 graph on rmw_zenoh (Jazzy, 0.2.x): the keys,
/// the liveliness tokens and the attachment every sample carries (docs/ros2.md).
pub mod graph {
    use super::{RosType, Topic};

    /// The node's name and namespace (root) and enclave (root), as `ros2 node list` shows it.
    pub const NODE: &str = "tether";

    /// The QoS the publishers declare, as rmw_zenoh writes it in a token: best effort (2),
    /// volatile (2), the rest rmw_zenoh's defaults (empty fields). Samples are dropped under
    /// congestion rather than slow the mission, so nothing stronger is promised.
    pub const QOS: &str = "2:2:,:,:,:,,";

    /// `/` in a name, as a key expression's chunk must hold it.
    pub fn mangle(name: &str) -> String {
        name.replace('/', "%")
    }

    /// The key a topic's samples are put on: `<domain>/<topic>/<dds type>/<RIHS01 hash>`.
    pub fn data_key(domain: u32, topic: Topic) -> String {
        key(domain, topic.name(), topic.ros_type())
    }

    /// The data key of any topic `name` of type `ty`.
    pub fn key(domain: u32, name: &str, ty: RosType) -> String {
        format!(
            "{domain}/{}/{}/{}",
            name.trim_start_matches('/'),
            ty.dds_name(),
            ty.rihs01
        )
    }

    /// A Zenoh session id as rmw_zenoh prints it: the bytes most significant first, each in hex
    /// without padding.
    pub fn zid_string(le_bytes: &[u8]) -> String {
        le_bytes.iter().rev().map(|b| format!("{b:x}")).collect()
    }

    /// The node's liveliness token (entity id = node id = 0).
    pub fn node_token(domain: u32, zid: &str) -> String {
        format!("@ros2_lv/{domain}/{zid}/0/0/NN/%/%/{NODE}")
    }

    /// A publisher's liveliness token; `id` is its entity id within the node (from 1).
    pub fn publisher_token(domain: u32, zid: &str, id: u32, topic: Topic) -> String {
        entity_token(
            domain,
            zid,
            id,
            Entity::Publisher,
            topic.name(),
            topic.ros_type(),
        )
    }

    /// Which side of a topic an entity is, as its token says (`MP`, `MS`).
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Entity {
        Publisher,
        Subscriber,
    }

    /// A publisher's or subscriber's liveliness token for topic `name` of type `ty`.
    pub fn entity_token(
        domain: u32,
        zid: &str,
        id: u32,
        entity: Entity,
        name: &str,
        ty: RosType,
    ) -> String {
        let kind = match entity {
            Entity::Publisher => "MP",
            Entity::Subscriber => "MS",
        };
        format!(
            "@ros2_lv/{domain}/{zid}/0/{id}/{kind}/%/%/{NODE}/{}/{}/{}/{QOS}",
            mangle(name),
            ty.dds_name(),
            ty.rihs01
        )
    }

    /// A publisher's 16-byte GID: two FNV-1a 64-bit hashes of its token (the second seeded
    /// differently), little endian. rmw_zenoh hashes the same key with XXH3-128; a GID only has
    /// to be unique and stable per publisher, which both are.
    pub fn gid(token: &str) -> [u8; 16] {
        let fnv = |seed: u64| {
            token
                .bytes()
                .fold(seed, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
        };
        let mut g = [0u8; 16];
        g[..8].copy_from_slice(&fnv(0xcbf2_9ce4_8422_2325).to_le_bytes());
        g[8..].copy_from_slice(&fnv(0x6c62_272e_07bb_0142).to_le_bytes());
        g
    }

    /// The 33-byte attachment rmw_zenoh subscribers require: the sequence number (i64 LE), the
    /// source timestamp (ns since the Unix epoch, i64 LE), the GID's length (one byte, 16) and
    /// the GID.
    pub fn attachment(seq: i64, unix_ns: i64, gid: &[u8; 16]) -> [u8; 33] {
        let mut a = [0u8; 33];
        a[..8].copy_from_slice(&seq.to_le_bytes());
        a[8..16].copy_from_slice(&unix_ns.to_le_bytes());
        a[16] = 16;
        a[17..].copy_from_slice(gid);
        a
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn keys_tokens_and_attachment_byte_for_byte() {
            assert_eq!(
                data_key(0, Topic::UavPose),
                "0/tether/uav/pose/geometry_msgs::msg::dds_::PoseStamped_/RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8"
            );
            assert_eq!(zid_string(&[0x01, 0xab, 0x00, 0x10]), "100ab1");
            assert_eq!(node_token(3, "ab12"), "@ros2_lv/3/ab12/0/0/NN/%/%/tether");
            assert_eq!(
                publisher_token(0, "ab12", 7, Topic::Clock),
                "@ros2_lv/0/ab12/0/7/MP/%/%/tether/%clock/rosgraph_msgs::msg::dds_::Clock_/RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564/2:2:,:,:,:,,"
            );
            assert_eq!(
                entity_token(
                    0,
                    "ab12",
                    9,
                    Entity::Subscriber,
                    super::super::ugv::ODOM,
                    super::super::ugv::ODOMETRY
                ),
                "@ros2_lv/0/ab12/0/9/MS/%/%/tether/%tether%ugv%odom/nav_msgs::msg::dds_::Odometry_/RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0/2:2:,:,:,:,,"
            );
            assert_eq!(
                key(0, super::super::ugv::CMD_VEL, super::super::ugv::TWIST),
                "0/tether/ugv/cmd_vel/geometry_msgs::msg::dds_::Twist_/RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
            );
            let g = gid("k");
            let a = attachment(5, -1, &g);
            assert_eq!(&a[..8], &[5, 0, 0, 0, 0, 0, 0, 0]);
            assert_eq!(&a[8..16], &[0xff; 8]);
            assert_eq!(a[16], 0x10);
            assert_eq!(&a[17..], &g);
            assert_ne!(gid("k"), gid("l"));
        }
    }
}
