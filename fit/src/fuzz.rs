//! The body of the `marker_set` fuzz target (`fuzz/fuzz_targets/marker_set.rs`), here so that the
//! unit tests run the same code on odd inputs. It panics only when the parser breaks its contract.

/// Marker-set TOML bytes: parse; when they parse, resolve every marker on the reference model
/// (errors allowed, panics not).
pub fn marker_set_target(data: &[u8]) {
    let s = String::from_utf8_lossy(data);
    if let Ok(set) = crate::MarkerSet::from_toml(&s, "fuzz") {
        let model = mmm::model::reference_model();
        for i in 0..set.markers.len() {
            let _ = set.attach(i, &model);
        }
    }
}
