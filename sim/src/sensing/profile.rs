//! Named perception models (detector classes) a comparison can fly instead of a world's own
//! `perception` section, to separate the planner from the perception.

use crate::world::PerceptionSpec;
use serde::{Deserialize, Serialize};

/// A named perception model: the detector the mission flies with, for comparisons that
/// separate the planner from the perception (the paper's COP figure mixes the two).
///
/// The figures are stated assumptions about detector classes, not measurements of a product;
/// `docs/world-format.md` lists them. `World` keeps the world file's own section.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum PerceptionProfile {
    /// The world file's own `perception` section.
    #[default]
    World,
    /// A strong, prompted detector (the paper's own VLM-based perception): few confusions,
    /// almost no false positives.
    Strong,
    /// An open-vocabulary detector (the YOLO v8 World class the paper's lawnmower flew with):
    /// shorter range, frequent class and colour confusions, more false positives.
    OpenVocabulary,
}

impl PerceptionProfile {
    /// Every profile, in table order.
    pub const ALL: [PerceptionProfile; 3] = [PerceptionProfile::World, PerceptionProfile::Strong, PerceptionProfile::OpenVocabulary];
    /// Name on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            PerceptionProfile::World => "world",
            PerceptionProfile::Strong => "strong",
            PerceptionProfile::OpenVocabulary => "open-vocabulary",
        }
    }
    /// Parses a name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == s.to_ascii_lowercase())
    }
    /// The perception section this profile flies with on `world` (its conditions kept).
    pub fn spec(self, world: &PerceptionSpec) -> PerceptionSpec {
        let conditions = world.conditions;
        match self {
            PerceptionProfile::World => world.clone(),
            PerceptionProfile::Strong => PerceptionSpec {
                conditions,
                p_detect_max: 0.95,
                range_half_m: 50.0,
                class_confusion: 0.02,
                colour_confusion: 0.02,
                false_positives_per_frame: 0.002,
                location_sigma_m: 1.0,
            },
            PerceptionProfile::OpenVocabulary => PerceptionSpec {
                conditions,
                p_detect_max: 0.85,
                range_half_m: 30.0,
                class_confusion: 0.2,
                colour_confusion: 0.15,
                false_positives_per_frame: 0.1,
                location_sigma_m: 2.5,
            },
        }
    }
}
