use super::file::HEADER_LEN;
use super::*;
use crate::error::Error;
use crate::synthetic;

fn small_db() -> Database {
    let clips = synthetic::clips(5, 50, 3);
    build(&clips, "passer", "receiver", &BuildParams::default()).expect("build")
}

#[test]
fn crc_of_check_string() {
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
}

#[test]
fn round_trip_is_identical() {
    let db = small_db();
    let bytes = db.to_bytes();
    let back = Database::from_bytes(&bytes).expect("load");
    assert_eq!(back, db);
}

#[test]
fn corruption_gives_typed_errors() {
    let bytes = small_db().to_bytes();
    for cut in [0, 10, 23, 24, 100, bytes.len() - 1] {
        assert!(matches!(
            Database::from_bytes(&bytes[..cut]),
            Err(Error::Corrupt { .. })
        ));
    }
    let mut flipped = bytes.clone();
    flipped[200] ^= 0x40;
    match Database::from_bytes(&flipped) {
        Err(Error::Corrupt { offset, .. }) => assert_eq!(offset, 20),
        other => panic!("expected checksum error, got {other:?}"),
    }
}

#[test]
fn corrupted_payload_with_valid_checksum_never_panics() {
    let bytes = small_db().to_bytes();
    let mut rng = 0x1234_5678_u64;
    for _ in 0..300 {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        let mut b = bytes.clone();
        let at = HEADER_LEN + (rng as usize % (b.len() - HEADER_LEN));
        b[at] = (rng >> 40) as u8;
        let crc = crc32(&b[HEADER_LEN..]);
        b[20..24].copy_from_slice(&crc.to_le_bytes());
        let _ = Database::from_bytes(&b);
    }
}

#[test]
fn describe_lists_layers() {
    let db = small_db();
    let j = db.describe();
    assert_eq!(j["clips"], 5);
    let frames: u64 = db.clips.iter().map(|c| c.frames).sum();
    assert_eq!(j["frames"], frames);
    assert_eq!(
        j["nodes_per_layer"].as_array().map(Vec::len),
        Some(db.tree.layers.len())
    );
}
