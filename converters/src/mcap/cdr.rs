//! ROS 2 CDR (XCDR1, little endian) for `std_msgs/msg/String` and `sensor_msgs/msg/JointState`:
//! what Foxglove's URDF layer (a `/robot_description` String topic) and joint-state plots read.
//! Alignment is relative to the payload after the 4-byte encapsulation header.

pub(crate) const STRING_SCHEMA: &str = "string data\n";

pub(crate) const JOINT_STATE_SCHEMA: &str = "std_msgs/Header header\n\
string[] name\n\
float64[] position\n\
float64[] velocity\n\
float64[] effort\n\
================================================================================\n\
MSG: std_msgs/Header\n\
builtin_interfaces/Time stamp\n\
string frame_id\n\
================================================================================\n\
MSG: builtin_interfaces/Time\n\
int32 sec\n\
uint32 nanosec\n";

struct Cdr(Vec<u8>);

impl Cdr {
    fn new() -> Self {
        Cdr(vec![0x00, 0x01, 0x00, 0x00])
    }

    fn align(&mut self, n: usize) {
        while (self.0.len() - 4) % n != 0 {
            self.0.push(0);
        }
    }

    fn u32(&mut self, v: u32) {
        self.align(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.0.extend_from_slice(s.as_bytes());
        self.0.push(0);
    }

    fn f64s(&mut self, v: &[f64]) {
        self.u32(v.len() as u32);
        if !v.is_empty() {
            self.align(8);
        }
        for x in v {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
    }
}

/// A `std_msgs/msg/String`.
pub(crate) fn string_message(s: &str) -> Vec<u8> {
    let mut c = Cdr::new();
    c.string(s);
    c.0
}

/// A `sensor_msgs/msg/JointState` with positions only (velocity and effort empty).
pub(crate) fn joint_state(nanos: u64, names: &[String], positions: &[f64]) -> Vec<u8> {
    let mut c = Cdr::new();
    c.u32((nanos / 1_000_000_000) as u32); // int32 sec: non-negative here
    c.u32((nanos % 1_000_000_000) as u32);
    c.string("");
    c.u32(names.len() as u32);
    for n in names {
        c.string(n);
    }
    c.f64s(positions);
    c.f64s(&[]);
    c.f64s(&[]);
    c.0
}
