//! [`Warning`]: what a reader or converter found missing, guessed, clamped or contradicted — data
//! that went on, but not whole. Libraries return them; the `mmm` command prints them and exits 3.
//! Tools and tests match on the [`WarningKind`], never on the message text.

/// What kind of loss or guess a warning reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum WarningKind {
    /// The file holds less than it declares (frames, rows, samples): it may be cut off.
    Truncated,
    /// The data layout was chosen from the data, against what the header says.
    LayoutGuessed,
    /// Scales or units that disagree with each other or with the data.
    ScaleConflict,
    /// Data the output could hold was left out (what and how much in the message).
    DataDropped,
    /// Values moved into a range (joint limits) or filled in (interpolated, held).
    ValueClamped,
    /// Something the file does not say was assumed: a height, a unit, a rate, an axis.
    Guessed,
    /// What was given or declared is contradicted by the data (an up axis, a profile's robot).
    Contradicted,
}

impl WarningKind {
    /// Every kind, in order.
    pub const ALL: [WarningKind; 7] = [
        WarningKind::Truncated,
        WarningKind::LayoutGuessed,
        WarningKind::ScaleConflict,
        WarningKind::DataDropped,
        WarningKind::ValueClamped,
        WarningKind::Guessed,
        WarningKind::Contradicted,
    ];

    /// The name used in JSON outputs and messages (`truncated`, `layout_guessed`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            WarningKind::Truncated => "truncated",
            WarningKind::LayoutGuessed => "layout_guessed",
            WarningKind::ScaleConflict => "scale_conflict",
            WarningKind::DataDropped => "data_dropped",
            WarningKind::ValueClamped => "value_clamped",
            WarningKind::Guessed => "guessed",
            WarningKind::Contradicted => "contradicted",
        }
    }
}

impl std::fmt::Display for WarningKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A warning: its kind, what happened in the user's words, and where (a file, a line, a frame,
/// a parameter), when there is one place.
#[derive(Debug, Clone, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Warning {
    /// What sort of warning it is; [`WarningKind::as_str`] gives the machine-readable name.
    pub kind: WarningKind,
    /// What happened, in the user's words; tools match on [`Warning::kind`], never on this text.
    pub message: String,
    /// Where in the input, e.g. `POINT:FRAMES`, `line 12`, `frame 40`; `None` for the whole input.
    pub place: Option<String>,
}

impl Warning {
    /// A warning of `kind` for the whole input.
    ///
    /// ```
    /// use mmm::{Warning, WarningKind};
    /// let w = Warning::new(WarningKind::Truncated, "holds 107 of the 300 frames its header declares");
    /// assert_eq!(w.to_string(), "holds 107 of the 300 frames its header declares");
    /// assert_eq!(w.at("POINT:FRAMES").to_string(), "POINT:FRAMES: holds 107 of the 300 frames its header declares");
    /// ```
    pub fn new(kind: WarningKind, message: impl Into<String>) -> Warning {
        Warning {
            kind,
            message: message.into(),
            place: None,
        }
    }

    /// The same warning at `place`.
    pub fn at(mut self, place: impl Into<String>) -> Warning {
        self.place = Some(place.into());
        self
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.place {
            Some(place) => write!(f, "{place}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

/// How many warnings of each kind, in kind order, kinds without warnings left out.
pub fn count_by_kind(warnings: &[Warning]) -> Vec<(WarningKind, usize)> {
    WarningKind::ALL
        .iter()
        .map(|&k| (k, warnings.iter().filter(|w| w.kind == k).count()))
        .filter(|&(_, n)| n > 0)
        .collect()
}
