//! The MMM XML reader on arbitrary bytes: it must return a motion file or problems, never panic,
//! read the same when the root's children are cut into pieces read on several threads, and
//! whatever it reads must survive a write and a second read unchanged.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (file, problems) = mmm::xml::validate_bytes(data, None);
    // Small inputs are read serially unless forced into pieces (Debug: NaN samples compare equal).
    let serial = format!("{:?}", (&file, &problems));
    for pieces in [2, 3, 7] {
        let in_pieces = mmm::xml::validate_bytes_in_pieces(data, None, pieces);
        assert!(serial == format!("{in_pieces:?}"), "{pieces} pieces read differently");
    }
    if !problems.is_empty() {
        return;
    }
    // An `Events` sensor reads back as the events it holds.
    for motion in &file.motions {
        if let Some(events) = motion.events() {
            let again = mmm::events::EventSensor::from_sensor(&events.to_sensor());
            assert_eq!(again.as_ref(), Some(&events), "Events sensor round trip");
        }
    }
    for format in [mmm::Format::V2, mmm::Format::Legacy] {
        let file = match format {
            mmm::Format::V2 => mmm::convert::to_v2(&file),
            mmm::Format::Legacy => match mmm::convert::to_legacy(&file) {
                // Gaps between unaligned sensors are written as NaN, which is not valid MMM.
                c if c.warnings.iter().any(|w| w.kind == mmm::WarningKind::ValueClamped) => continue,
                c => c.file,
            },
        };
        let mut out = Vec::new();
        mmm::xml::write(&file, &mut out, format).expect("writing to memory cannot fail");
        let again = mmm::xml::from_bytes(&out).expect("what we write must read back");
        let mut out2 = Vec::new();
        mmm::xml::write(&again, &mut out2, format).expect("writing to memory cannot fail");
        assert!(out == out2, "write → read → write is not stable");
    }
});
