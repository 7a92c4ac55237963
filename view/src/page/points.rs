//! Which points of a capture are markers and which are model outputs. The C3D reader knows the
//! outputs a file lists in `POINT:ANGLES`, `POINT:MODELED_MARKERS`, … ([`mmm_converters::PointKind`]);
//! Plug-in Gait also writes its segment axes and centre of mass as ordinary points, so those are
//! recognised by name here: the page hides them unless asked.

/// The Plug-in Gait segments whose axes are written as points `<segment><O|A|L|P>` (origin,
/// anterior, lateral, proximal), e.g. `LFEO`, `PELA`, `HEDL`.
const PIG_SEGMENTS: [&str; 19] = [
    "HED", "TRX", "PEL", "LCL", "RCL", "LFE", "RFE", "LTI", "RTI", "LFO", "RFO", "LTO", "RTO",
    "LHU", "RHU", "LRA", "RRA", "LHN", "RHN",
];

/// True for a Plug-in Gait model output among the points (`Subject:` prefix ignored): a segment
/// axis point (`LFEO`, `PELA`, …) or the centre of mass (`CentreOfMass`, `CentreOfMassFloor`).
pub fn is_model_output(label: &str) -> bool {
    let bare = label.rsplit_once(':').map_or(label, |(_, l)| l);
    if bare.starts_with("CentreOfMass") || bare.starts_with("CenterOfMass") {
        return true;
    }
    let Some((segment, axis)) = bare.split_at_checked(bare.len().saturating_sub(1)) else {
        return false;
    };
    matches!(axis, "O" | "A" | "L" | "P") && PIG_SEGMENTS.contains(&segment)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plug_in_gait_outputs_are_told_from_markers() {
        for output in [
            "LFEO",
            "PELA",
            "Sub:HEDL",
            "TRXP",
            "CentreOfMass",
            "CentreOfMassFloor",
        ] {
            assert!(is_model_output(output), "{output}");
        }
        for marker in [
            "LFHD", "RASI", "LTOE", "C7", "T10", "CLAV", "LHEE", "", "O", "PELX",
        ] {
            assert!(!is_model_output(marker), "{marker}");
        }
    }
}
