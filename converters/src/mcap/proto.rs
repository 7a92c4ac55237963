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
    pub fn with_capacity(bytes: usize) -> Self {
        Pb {
            buf: Vec::with_capacity(bytes),
        }
    }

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

    /// A nested message written by `body`. The body goes straight into the buffer and its length
    /// prefix is inserted before it afterwards: no allocation per nested message (allocations were
    /// half the MCAP export time).
    pub fn message(&mut self, field: u32, body: impl FnOnce(&mut Pb)) {
        self.tag(field, LEN);
        let start = self.buf.len();
        body(self);
        let mut len = (self.buf.len() - start) as u64;
        let mut prefix = [0u8; 10];
        let mut n = 0;
        while len >= 0x80 {
            prefix[n] = (len as u8) | 0x80;
            len >>= 7;
            n += 1;
        }
        prefix[n] = len as u8;
        self.buf.splice(start..start, prefix[..=n].iter().copied());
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
        self.doubles(field, &v);
    }

    /// A message of doubles in fields 1, 2, …: its length (9 bytes per field, all written) is
    /// known up front, so it skips [`Pb::message`]'s length insertion (the hot path of exports).
    fn doubles(&mut self, field: u32, values: &[f64]) {
        self.tag(field, LEN);
        self.varint(9 * values.len() as u64);
        for (k, x) in values.iter().enumerate() {
            self.double(k as u32 + 1, *x);
        }
    }

    /// `foxglove.Quaternion` {x = 1, y = 2, z = 3, w = 4}, given as `[x, y, z, w]`.
    pub fn quat(&mut self, field: u32, q: [f64; 4]) {
        self.doubles(field, &q);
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
        // A body of 200 bytes needs a two-byte length.
        let mut pb = Pb::default();
        pb.message(1, |m| m.string(2, &"x".repeat(197)));
        assert_eq!(&pb.buf[..5], &[0x0A, 0xC8, 0x01, 0x12, 197]);
        assert_eq!(pb.buf.len(), 3 + 200);
        // Fixed-size messages give the same bytes as the general path.
        let mut fast = Pb::default();
        fast.vec3(4, [1.0, -2.0, 0.5]);
        let mut general = Pb::default();
        general.message(4, |m| {
            m.double(1, 1.0);
            m.double(2, -2.0);
            m.double(3, 0.5);
        });
        assert_eq!(fast.buf, general.buf);
    }
}
