//! Number formats of the three C3D processor types.
//!
//! The data-section decoder is generic over `Num` so that each processor gets its own tight
//! loop instead of a branch per value.

/// The processor type of a C3D file (byte 4 of the parameter section).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Processor {
    /// Little-endian integers, IEEE-754 floats.
    Intel,
    /// Little-endian integers, VAX F_floating floats.
    Dec,
    /// Big-endian integers and IEEE-754 floats (SGI/MIPS).
    Mips,
}

impl Processor {
    /// From the parameter-section byte: 84/85/86, or the raw 1/2/3 that BTK also accepts.
    pub fn from_byte(b: u8) -> Option<Processor> {
        match b {
            84 | 1 => Some(Processor::Intel),
            85 | 2 => Some(Processor::Dec),
            86 | 3 => Some(Processor::Mips),
            _ => None,
        }
    }

    /// The byte written for this processor.
    pub fn byte(self) -> u8 {
        match self {
            Processor::Intel => 84,
            Processor::Dec => 85,
            Processor::Mips => 86,
        }
    }

    /// `intel`, `dec` or `mips`.
    pub fn as_str(self) -> &'static str {
        match self {
            Processor::Intel => "intel",
            Processor::Dec => "dec",
            Processor::Mips => "mips",
        }
    }

    /// An unsigned 16-bit integer in this processor's byte order.
    pub fn u16(self, b: [u8; 2]) -> u16 {
        match self {
            Processor::Mips => u16::from_be_bytes(b),
            _ => u16::from_le_bytes(b),
        }
    }

    /// A signed 16-bit integer in this processor's byte order.
    pub fn i16(self, b: [u8; 2]) -> i16 {
        self.u16(b) as i16
    }

    /// A 32-bit float in this processor's format (IEEE-754 or VAX F_floating).
    pub fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Processor::Intel => Le::f32(b),
            Processor::Dec => Dec::f32(b),
            Processor::Mips => Be::f32(b),
        }
    }
}

/// Decoding of one processor's numbers; implemented by zero-sized types.
pub(crate) trait Num {
    fn i16(b: [u8; 2]) -> i16;
    fn f32(b: [u8; 4]) -> f32;
}

pub(crate) struct Le;
pub(crate) struct Be;
pub(crate) struct Dec;

impl Num for Le {
    #[inline(always)]
    fn i16(b: [u8; 2]) -> i16 {
        i16::from_le_bytes(b)
    }
    #[inline(always)]
    fn f32(b: [u8; 4]) -> f32 {
        f32::from_le_bytes(b)
    }
}

impl Num for Be {
    #[inline(always)]
    fn i16(b: [u8; 2]) -> i16 {
        i16::from_be_bytes(b)
    }
    #[inline(always)]
    fn f32(b: [u8; 4]) -> f32 {
        f32::from_be_bytes(b)
    }
}

impl Num for Dec {
    #[inline(always)]
    fn i16(b: [u8; 2]) -> i16 {
        i16::from_le_bytes(b)
    }

    /// VAX F_floating: the 16-bit halves are swapped relative to IEEE little-endian, the exponent
    /// bias is 2 higher (hence ÷ 4), and a zero exponent means 0 whatever the fraction.
    #[inline(always)]
    fn f32(b: [u8; 4]) -> f32 {
        let ieee = [b[2], b[3], b[0], b[1]];
        if b[1] & 0x7f == 0 && b[0] & 0x80 == 0 {
            return 0.0;
        }
        f32::from_le_bytes(ieee) / 4.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dec_floats_decode_like_intel() {
        // 1.0 in VAX F: exponent 129, fraction 0 → bytes 80 40 00 00.
        assert_eq!(Dec::f32([0x80, 0x40, 0, 0]), 1.0);
        assert_eq!(Dec::f32([0x80, 0xC0, 0, 0]), -1.0);
        assert_eq!(Dec::f32([0, 0, 0, 0]), 0.0);
        assert_eq!(Be::f32(1.5f32.to_be_bytes()), 1.5);
        assert_eq!(Processor::Mips.i16([0xff, 0xfe]), -2);
    }
}
