//! A minimal protobuf encoder for the few Foxglove messages the exporter writes. Hand-written
//! because the messages are fixed and small: `prost`/`foxglove` would add a code generator or
//! ~60 crates (minutes on 2 cores) for a few dozen lines. Field numbers follow the embedded
//! descriptors (`schemas/*.bin`); `tools/check_mcap.py` decodes every message against them.

/// Protobuf wire types.
const VARINT: u8 = 0;
const FIXED64: u8 = 1;
const LEN: u8 = 2;

/// An output buffer with protobuf field writers. Every field is written, defaults included, so
/// the bytes depend only on the values.
#[derive(Default)]
pub(crate) struct Pb {
    pub buf: Vec<u8>,
}

impl Pb {
    fn varint(&mut self, mut v: u64) {
        while v >= 0x80 {
            self.buf.push((v as u8) | 0x80);
            v >>= 7;
        }
        self.buf.push(v as u8);
    }

    fn tag(&mut self, field: u32, wire: u8) {
        self.varint(u64::from(field) << 3 | u64::from(wire));
    }

    pub fn double(&mut self, field: u32, v: f64) {
        self.tag(field, FIXED64);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// int32/int64/enum/bool (negative values as 10-byte two's complement, as protobuf does).
    pub fn int(&mut self, field: u32, v: i64) {
        self.tag(field, VARINT);
        self.varint(v as u64);
    }

    pub fn string(&mut self, field: u32, s: &str) {
        self.tag(field, LEN);
        self.varint(s.len() as u64);
        self.buf.extend_from_slice(s.as_bytes());
    }

    /// A nested message written by `body`.
    pub fn message(&mut self, field: u32, body: impl FnOnce(&mut Pb)) {
        let mut inner = Pb::default();
        body(&mut inner);
        self.tag(field, LEN);
        self.varint(inner.buf.len() as u64);
        self.buf.extend_from_slice(&inner.buf);
    }

    /// `google.protobuf.Timestamp` / `Duration` {seconds = 1, nanos = 2}.
    pub fn time(&mut self, field: u32, nanos: u64) {
        self.message(field, |m| {
            m.int(1, (nanos / 1_000_000_000) as i64);
            m.int(2, (nanos % 1_000_000_000) as i64);
        });
    }

    /// `foxglove.Vector3` / `Point3` {x = 1, y = 2, z = 3}.
    pub fn vec3(&mut self, field: u32, v: [f64; 3]) {
        self.message(field, |m| {
            for (k, x) in v.iter().enumerate() {
                m.double(k as u32 + 1, *x);
            }
        });
    }

    /// `foxglove.Quaternion` {x = 1, y = 2, z = 3, w = 4}, given as `[x, y, z, w]`.
    pub fn quat(&mut self, field: u32, q: [f64; 4]) {
        self.message(field, |m| {
            for (k, x) in q.iter().enumerate() {
                m.double(k as u32 + 1, *x);
            }
        });
    }

    /// `foxglove.Color` {r, g, b, a}.
    pub fn color(&mut self, field: u32, rgba: [f64; 4]) {
        self.quat(field, rgba);
    }

    /// `foxglove.Pose` {position = 1, orientation = 2}.
    pub fn pose(&mut self, field: u32, position: [f64; 3], orientation: [f64; 4]) {
        self.message(field, |m| {
            m.vec3(1, position);
            m.quat(2, orientation);
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_and_negative_ints_match_protobuf() {
        let mut pb = Pb::default();
        pb.int(1, 300);
        assert_eq!(pb.buf, [0x08, 0xAC, 0x02]);
        let mut pb = Pb::default();
        pb.int(2, -1);
        assert_eq!(pb.buf.len(), 11); // tag + 10 bytes
        let mut pb = Pb::default();
        pb.message(3, |m| m.string(1, "ab"));
        assert_eq!(pb.buf, [0x1A, 4, 0x0A, 2, b'a', b'b']);
    }
}
