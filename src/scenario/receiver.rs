//! Scenario section `[noise.receiver]`: the trackside microphone of the pass-by
//! (docs/passby.md).

use super::{ScenarioError, Validation, within};
use serde::{Deserialize, Serialize};

/// What lies between the track and the microphone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GroundKind {
    /// A rigid plane: an incoherent image source of the same strength (+3 dB).
    #[serde(rename = "reflecting")]
    Reflecting,
    /// No ground (free field).
    #[serde(rename = "free")]
    Free,
}

impl GroundKind {
    /// The key's value: `reflecting` or `free`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Reflecting => "reflecting",
            Self::Free => "free",
        }
    }
}

/// The microphone of the pass-by, beside the modelled rail (the near rail).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReceiverConfig {
    /// Horizontal distance of the microphone from the track centre line in m (7.5: the
    /// standard pass-by position of ISO 3095).
    pub distance_m: f64,
    /// Horizontal distance of the modelled rail from the track centre line in m (0.75: half
    /// the standard gauge plus half a rail head); the microphone is `distance_m -
    /// rail_offset_m` from the rail.
    pub rail_offset_m: f64,
    /// Height of the microphone above the rail head in m (1.2 m: ISO 3095).
    pub height_m: f64,
    /// Ground under the track: `"reflecting"` (default) or `"free"`.
    pub ground: GroundKind,
}

impl Default for ReceiverConfig {
    fn default() -> Self {
        Self {
            distance_m: 7.5,
            rail_offset_m: 0.75,
            height_m: 1.2,
            ground: GroundKind::Reflecting,
        }
    }
}

impl ReceiverConfig {
    /// Ranges of every key; the microphone must lie beyond the modelled rail by at least
    /// 0.1 m.
    pub(crate) fn validate(&self) -> Validation {
        within("noise.receiver.distance_m", self.distance_m, 0.5, 1000.0)?;
        within("noise.receiver.rail_offset_m", self.rail_offset_m, 0.0, 5.0)?;
        within("noise.receiver.height_m", self.height_m, 0.0, 100.0)?;
        if self.distance_m - self.rail_offset_m < 0.1 {
            return Err(ScenarioError::invalid(
                "noise.receiver.distance_m",
                self.distance_m,
                format!(
                    "at least 0.1 m more than noise.receiver.rail_offset_m = {} (the microphone \
                     beyond the modelled rail)",
                    self.rail_offset_m
                ),
            ));
        }
        Ok(())
    }

    /// Horizontal distance from the modelled rail to the microphone, m.
    pub fn rail_distance_m(&self) -> f64 {
        self.distance_m - self.rail_offset_m
    }

    /// Horizontal distance from the far rail (the other rail of the track, as far beyond the
    /// centre line as the modelled rail is before it) to the microphone, m.
    pub fn far_rail_distance_m(&self) -> f64 {
        self.distance_m + self.rail_offset_m
    }
}
