//! The two topics through which a robot outside tether is the UGV (`--ugv external`,
//! docs/ros2.md): tether publishes `geometry_msgs/msg/Twist` on `/tether/ugv/cmd_vel` and reads
//! `nav_msgs/msg/Odometry` on `/tether/ugv/odom`. The odometry comes off the network from a
//! process tether does not control, so its reader is bounded and total: every byte string gives
//! a value or a named error, never a panic.

use super::{CDR_LE, Cdr, RosType};

/// The topic the UGV agent's motion goes out on.
pub const CMD_VEL: &str = "/tether/ugv/cmd_vel";
/// The topic the external UGV's pose comes in on.
pub const ODOM: &str = "/tether/ugv/odom";

pub const TWIST: RosType = RosType {
    name: "geometry_msgs/msg/Twist",
    rihs01: "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a",
    definition: concat!("Vector3 linear\nVector3 angular\n", dep!(vector3)),
};

pub const ODOMETRY: RosType = RosType {
    name: "nav_msgs/msg/Odometry",
    rihs01: "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0",
    definition: concat!(
        "std_msgs/Header header\nstring child_frame_id\n\
         geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
        dep!(header),
        dep!(time),
        dep!(
            "geometry_msgs/PoseWithCovariance",
            "Pose pose\nfloat64[36] covariance\n"
        ),
        dep!(pose),
        dep!(point),
        dep!(quaternion),
        dep!(
            "geometry_msgs/TwistWithCovariance",
            "Twist twist\nfloat64[36] covariance\n"
        ),
        dep!("geometry_msgs/Twist", "Vector3 linear\nVector3 angular\n"),
        dep!(vector3)
    ),
};

/// Bytes: the largest odometry sample read. One with frame names of a few dozen characters is
/// about 700 bytes; anything far larger is not an odometry message worth parsing.
pub const MAX_ODOMETRY_BYTES: usize = 4096;

/// Bytes: the longest frame name read.
const MAX_FRAME_BYTES: usize = 256;

/// `geometry_msgs/msg/Twist`: `linear_x` m/s forward, `angular_z` rad/s counter-clockwise, the
/// rest zero (a differential drive).
pub fn twist(linear_x: f64, angular_z: f64) -> Vec<u8> {
    let mut c = Cdr::new();
    c.f64(linear_x).f64(0.0).f64(0.0);
    c.f64(0.0).f64(0.0).f64(angular_z);
    c.finish()
}

/// What tether reads of an odometry sample: its stamp, its frame and the planar pose in it.
#[derive(Debug, Clone, PartialEq)]
pub struct Odometry {
    /// ns of mission time (`header.stamp`).
    pub stamp_ns: u64,
    pub frame_id: String,
    /// m
    pub x: f64,
    /// m
    pub y: f64,
    /// rad about z, from the orientation quaternion.
    pub yaw: f64,
    /// m/s forward and rad/s counter-clockwise (`twist.twist.linear.x`, `.angular.z`).
    pub twist: (f64, f64),
}

impl Odometry {
    /// s of mission time.
    pub fn stamp(&self) -> f64 {
        self.stamp_ns as f64 * 1e-9
    }
}

/// Why an odometry sample was dropped.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OdometryError {
    #[error("{0} bytes, over the {MAX_ODOMETRY_BYTES}-byte bound")]
    TooLarge(usize),
    #[error("not little-endian plain CDR (encapsulation {0:02x?})")]
    Encapsulation([u8; 2]),
    #[error("truncated at byte {0}")]
    Truncated(usize),
    #[error("a string is not a NUL-terminated UTF-8 name of at most {MAX_FRAME_BYTES} bytes")]
    BadString,
    #[error("a negative stamp")]
    NegativeStamp,
    #[error("a position or orientation that is not finite")]
    NotFinite,
    #[error("an orientation that is not a unit quaternion")]
    NotUnit,
}

/// Reads plain little-endian CDR, every read bounded by what is there.
struct Reader<'a> {
    body: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn new(bytes: &'a [u8]) -> Result<Self, OdometryError> {
        if bytes.len() > MAX_ODOMETRY_BYTES {
            return Err(OdometryError::TooLarge(bytes.len()));
        }
        let head = bytes.get(..4).ok_or(OdometryError::Truncated(0))?;
        if head[..2] != CDR_LE[..2] {
            return Err(OdometryError::Encapsulation([head[0], head[1]]));
        }
        Ok(Self {
            body: &bytes[4..],
            at: 0,
        })
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], OdometryError> {
        self.at += (N - self.at % N) % N;
        let end = self.at + N;
        let b = self
            .body
            .get(self.at..end)
            .ok_or(OdometryError::Truncated(self.at + 4))?;
        self.at = end;
        Ok(b.try_into().expect("N bytes"))
    }

    fn u32(&mut self) -> Result<u32, OdometryError> {
        self.take::<4>().map(u32::from_le_bytes)
    }

    fn i32(&mut self) -> Result<i32, OdometryError> {
        self.take::<4>().map(i32::from_le_bytes)
    }

    fn f64(&mut self) -> Result<f64, OdometryError> {
        self.take::<8>().map(f64::from_le_bytes)
    }

    fn string(&mut self) -> Result<String, OdometryError> {
        let n = self.u32()? as usize;
        if n == 0 || n > MAX_FRAME_BYTES + 1 {
            return Err(OdometryError::BadString);
        }
        let b = self
            .body
            .get(self.at..self.at + n)
            .ok_or(OdometryError::Truncated(self.at + 4))?;
        self.at += n;
        let (text, nul) = b.split_at(n - 1);
        if nul != [0] {
            return Err(OdometryError::BadString);
        }
        String::from_utf8(text.to_vec()).map_err(|_| OdometryError::BadString)
    }
}

/// Reads an odometry sample's stamp, frame, planar pose and planar twist (the world
/// extrapolates a tick's pose from a recent sample by it); the covariances are not used.
pub fn decode_odometry(bytes: &[u8]) -> Result<Odometry, OdometryError> {
    let mut r = Reader::new(bytes)?;
    let sec = r.i32()?;
    let nanosec = r.u32()?;
    if sec < 0 {
        return Err(OdometryError::NegativeStamp);
    }
    let frame_id = r.string()?;
    let _child = r.string()?;
    let (x, y, _z) = (r.f64()?, r.f64()?, r.f64()?);
    let (qx, qy, qz, qw) = (r.f64()?, r.f64()?, r.f64()?, r.f64()?);
    // The rest of the message (two covariances around the twist) must be there too.
    let mut twist = [0.0; 6];
    for _ in 0..36 {
        r.f64()?;
    }
    for v in &mut twist {
        *v = r.f64()?;
    }
    for _ in 0..36 {
        r.f64()?;
    }
    if ![x, y, qx, qy, qz, qw, twist[0], twist[5]]
        .iter()
        .all(|v| v.is_finite())
    {
        return Err(OdometryError::NotFinite);
    }
    let norm = (qx * qx + qy * qy + qz * qz + qw * qw).sqrt();
    if (norm - 1.0).abs() > 1e-3 {
        return Err(OdometryError::NotUnit);
    }
    let yaw = (2.0 * (qw * qz + qx * qy)).atan2(1.0 - 2.0 * (qy * qy + qz * qz));
    Ok(Odometry {
        stamp_ns: sec as u64 * 1_000_000_000 + nanosec as u64,
        frame_id,
        x,
        y,
        yaw,
        twist: (twist[0], twist[5]),
    })
}

/// Why a `/clock` sample was dropped.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ClockError {
    #[error("{0} bytes, not the 12 of a rosgraph_msgs/msg/Clock")]
    Size(usize),
    #[error("not little-endian plain CDR")]
    Encapsulation,
    #[error("a negative time")]
    Negative,
    #[error("nanoseconds past a second ({0})")]
    Nanoseconds(u32),
}

/// Reads a `rosgraph_msgs/msg/Clock` off the network: ns of ROS time.
pub fn decode_clock(bytes: &[u8]) -> Result<u64, ClockError> {
    let b: &[u8; 12] = bytes
        .try_into()
        .map_err(|_| ClockError::Size(bytes.len()))?;
    if b[..2] != CDR_LE[..2] {
        return Err(ClockError::Encapsulation);
    }
    let sec = i32::from_le_bytes([b[4], b[5], b[6], b[7]]);
    let ns = u32::from_le_bytes([b[8], b[9], b[10], b[11]]);
    if sec < 0 {
        return Err(ClockError::Negative);
    }
    if ns >= 1_000_000_000 {
        return Err(ClockError::Nanoseconds(ns));
    }
    Ok(sec as u64 * 1_000_000_000 + ns as u64)
}

/// An odometry sample as a robot would send it (tests, and the docs' example): stamped `t`
/// (s) in `frame_id`, at (x, y) m facing `yaw` rad, zero covariances, the twist given.
pub fn odometry(t: f64, frame_id: &str, x: f64, y: f64, yaw: f64, twist: [f64; 2]) -> Vec<u8> {
    let mut c = Cdr::new();
    super::time(&mut c, t);
    c.string(frame_id).string("base_link");
    super::pose(&mut c, x, y, yaw);
    for _ in 0..36 {
        c.f64(0.0);
    }
    c.f64(twist[0])
        .f64(0.0)
        .f64(0.0)
        .f64(0.0)
        .f64(0.0)
        .f64(twist[1]);
    for _ in 0..36 {
        c.f64(0.0);
    }
    c.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_twist_is_six_doubles_behind_the_header() {
        let b = twist(0.5, -0.25);
        let mut want = CDR_LE.to_vec();
        for v in [0.5f64, 0.0, 0.0, 0.0, 0.0, -0.25] {
            want.extend(v.to_le_bytes());
        }
        assert_eq!(b, want);
    }

    #[test]
    fn odometry_reads_back_what_was_written() {
        let b = odometry(2.5, "map", 3.0, -4.0, 1.0, [0.3, 0.1]);
        // header 8 + "map" 8 + "base_link" 14 -> 30, padded to 32; 7 + 36 + 6 + 36 doubles.
        assert_eq!(b.len(), 4 + 32 + 85 * 8);
        let o = decode_odometry(&b).unwrap();
        assert_eq!(o.stamp_ns, 2_500_000_000);
        assert_eq!(o.frame_id, "map");
        assert_eq!((o.x, o.y), (3.0, -4.0));
        assert!((o.yaw - 1.0).abs() < 1e-12);
        assert_eq!(o.twist, (0.3, 0.1));
    }

    #[test]
    fn a_clock_reads_back_and_bad_ones_are_named() {
        assert_eq!(decode_clock(&crate::ros2::clock(2.5)), Ok(2_500_000_000));
        assert_eq!(decode_clock(&[0; 3]), Err(ClockError::Size(3)));
        let mut b = crate::ros2::clock(1.0);
        b[8..12].copy_from_slice(&2_000_000_000u32.to_le_bytes());
        assert_eq!(
            decode_clock(&b),
            Err(ClockError::Nanoseconds(2_000_000_000))
        );
    }

    #[test]
    fn bad_odometry_is_named() {
        let good = odometry(1.0, "map", 0.0, 0.0, 0.0, [0.0, 0.0]);
        assert_eq!(
            decode_odometry(&good[..good.len() - 1]),
            Err(OdometryError::Truncated(good.len() - 8))
        );
        let mut be = good.clone();
        be[1] = 0;
        assert!(matches!(
            decode_odometry(&be),
            Err(OdometryError::Encapsulation(_))
        ));
        let nan = odometry(1.0, "map", f64::NAN, 0.0, 0.0, [0.0, 0.0]);
        assert_eq!(decode_odometry(&nan), Err(OdometryError::NotFinite));
        assert!(matches!(
            decode_odometry(&vec![0; MAX_ODOMETRY_BYTES + 1]),
            Err(OdometryError::TooLarge(_))
        ));
    }

    proptest! {
        #[test]
        fn any_bytes_give_a_value_or_an_error(bytes in proptest::collection::vec(any::<u8>(), 0..1200)) {
            let _ = decode_odometry(&bytes);
            let _ = decode_clock(&bytes);
        }

        #[test]
        fn any_corruption_of_a_sample_gives_a_value_or_an_error(at in 0usize..724, byte in any::<u8>()) {
            let mut b = odometry(1.0, "map", 1.0, 2.0, 0.5, [0.0, 0.0]);
            let i = at % b.len();
            b[i] = byte;
            let _ = decode_odometry(&b);
        }
    }
}
