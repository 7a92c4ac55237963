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
fn summary_lists_layers() {
    let db = small_db();
    let s = db.summary();
    assert_eq!(s.clips, 5);
    let frames: u64 = db.clips.iter().map(|c| c.frames).sum();
    assert_eq!(s.frames as u64, frames);
    assert_eq!(s.nodes_per_layer.len(), db.tree.layers.len());
}

/// `mmm info DB --json` prints the serialised summary, so its keys and their order are output.
#[test]
fn summary_serialises_to_the_info_document() {
    let db = small_db();
    let text = serde_json::to_string(&db.summary()).expect("serialise");
    let keys = [
        "format",
        "format_version",
        "passer",
        "receiver",
        "passer_markers",
        "receiver_markers",
        "receiver_joints",
        "clips",
        "frames",
        "fps",
        "layers",
        "nodes",
        "distinct_clusters",
        "nodes_per_layer",
        "edges_per_layer",
        "normalisation",
        "params",
        "choices",
    ];
    // The first occurrence of each key is the top-level one: nested keys come only in `params`
    // and `choices`, after every top-level key of the same name.
    let at: Vec<usize> = keys
        .iter()
        .map(|k| text.find(&format!("\"{k}\":")).expect(k))
        .collect();
    assert!(at.windows(2).all(|w| w[0] < w[1]), "{text}");
    assert!(text.starts_with(r#"{"format":"mmm-handover-db","format_version":2,"#));
    let j: serde_json::Value = serde_json::from_str(&text).expect("parse");
    assert_eq!(j.as_object().map(|o| o.len()), Some(keys.len()));
    assert_eq!(j["normalisation"], format!("{:?}", db.meta.normalisation));
    let choices = j["choices"].as_object().expect("choices is a map");
    assert_eq!(choices.len(), db.meta.choices.len());
    assert!(choices
        .keys()
        .zip(choices.keys().skip(1))
        .all(|(a, b)| a < b));
}
