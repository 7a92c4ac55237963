//! The compact form of a track's positions on the page: whole millimetres, each coordinate as the
//! difference to the same point's previous present sample, zigzag-coded as a varint, then base64.
//! A walking marker moves a few mm per frame, so most coordinates take one byte (1.33 characters
//! of base64) instead of ~7 characters of JSON text: a 30 s, 53-marker capture at 100 Hz is
//! ~0.7 MB instead of ~3.5 MB.
//!
//! Per frame, per point: one varint `0` for a missing point (a gap: the page draws nothing), else
//! three varints `zigzag(Δ) + 1` (x, y, z). The page's `decodePositions` is the inverse;
//! [`decode`] is the reference the tests use.

/// The quantisation step of positions on the page, mm.
pub const STEP_MM: f64 = 1.0;

/// Values beyond this many mm are clamped (far outside any capture volume; keeps varints short
/// and the page's doubles exact).
const LIMIT_MM: f64 = 1e12;

/// Zigzag-varint bytes of `positions` (frames × `points`, `None` = missing; non-finite
/// coordinates count as missing).
pub fn positions(positions_mm: &[Option<[f64; 3]>], points: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(positions_mm.len() * 3 + 16);
    let mut last = vec![[0i64; 3]; points.max(1)];
    for (k, p) in positions_mm.iter().enumerate() {
        let previous = &mut last[k % points.max(1)];
        match p.filter(|p| p.iter().all(|v| v.is_finite())) {
            None => out.push(0),
            Some(p) => {
                for (c, v) in p.iter().enumerate() {
                    let q = (v / STEP_MM).round().clamp(-LIMIT_MM, LIMIT_MM) as i64;
                    push_varint(&mut out, zigzag(q - previous[c]) + 1);
                    previous[c] = q;
                }
            }
        }
    }
    out
}

fn zigzag(d: i64) -> u64 {
    if d >= 0 {
        (d as u64) << 1
    } else {
        ((-(d + 1)) as u64) << 1 | 1
    }
}

fn push_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v & 0x7f) as u8 | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 with padding (what the browser's `atob` reads).
pub fn base64(bytes: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
        let sextet = |k: u32| ALPHABET[(n >> (18 - 6 * k) & 63) as usize];
        out.extend([sextet(0), sextet(1)]);
        out.push(if chunk.len() > 1 { sextet(2) } else { b'=' });
        out.push(if chunk.len() > 2 { sextet(3) } else { b'=' });
    }
    out
}

/// The inverse of [`positions`]: frames × `points` positions in mm (whole mm), `None` where
/// missing; `None` for a truncated stream.
#[cfg(test)]
pub fn decode(bytes: &[u8], points: usize) -> Option<Vec<Option<[f64; 3]>>> {
    let mut at = 0;
    let mut varint = || -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let b = *bytes.get(at)?;
            at += 1;
            v |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Some(v);
            }
        }
        None
    };
    let mut last = vec![[0i64; 3]; points.max(1)];
    let mut out = Vec::new();
    let mut k = 0;
    while let Some(first) = varint() {
        let previous = &mut last[k % points.max(1)];
        k += 1;
        if first == 0 {
            out.push(None);
            continue;
        }
        let mut p = [0.0; 3];
        for c in 0..3 {
            let z = if c == 0 { first } else { varint()? } - 1;
            let d = if z & 1 == 0 {
                (z >> 1) as i64
            } else {
                -((z >> 1) as i64) - 1
            };
            previous[c] += d;
            p[c] = previous[c] as f64 * STEP_MM;
        }
        out.push(Some(p));
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn positions_round_trip_to_whole_millimetres_with_gaps_kept() {
        let input = vec![
            Some([1.4, -2.6, 1000.0]),
            None,
            Some([f64::NAN, 0.0, 0.0]),
            Some([1.0e15, -7.0, 0.49]),
            Some([-40_000.2, 3.0, 2.0]),
            Some([1.0, -3.0, 1000.0]),
        ];
        let bytes = positions(&input, 2);
        let back = decode(&bytes, 2).unwrap();
        assert_eq!(
            back,
            vec![
                Some([1.0, -3.0, 1000.0]),
                None,
                None,
                Some([LIMIT_MM, -7.0, 0.0]),
                Some([-40_000.0, 3.0, 2.0]),
                Some([1.0, -3.0, 1000.0]),
            ]
        );
        // A still point costs one byte per coordinate.
        let still = vec![Some([5.0, 5.0, 5.0]); 100];
        assert!(positions(&still, 1).len() < 3 * 100 + 4);
    }

    #[test]
    fn base64_is_the_standard_alphabet_with_padding() {
        assert_eq!(base64(b""), b"");
        assert_eq!(base64(b"f"), b"Zg==");
        assert_eq!(base64(b"fo"), b"Zm8=");
        assert_eq!(base64(b"foo"), b"Zm9v");
        assert_eq!(base64(&[0xff, 0xfe, 0x00, 0x3f]), b"//4APw==");
    }
}
