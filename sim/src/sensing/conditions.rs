//! How a world's perception section becomes the parameters the perception model flies with:
//! the documented factors each [`Conditions`] value (fog, night, rain) applies to the
//! clear-weather figures, and the effective [`PerceptionParams`] they give.
//!
//! The schema keeps [`Conditions`] and [`PerceptionSpec`] as the world file writes them; what
//! they mean for the detector is decided here, next to the model that uses it.

use crate::world::{Conditions, PerceptionSpec};
use serde::{Deserialize, Serialize};

/// Multipliers a [`Conditions`] value applies to the clear-weather perception parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConditionFactors {
    /// Multiplies `p_detect_max` (result capped at 1).
    pub p_detect: f64,
    /// Multiplies `range_half_m`.
    pub range: f64,
    /// Multiplies `class_confusion` (result capped at 0.5).
    pub class_confusion: f64,
    /// Multiplies `colour_confusion` (result capped at 0.5).
    pub colour_confusion: f64,
    /// Multiplies `false_positives_per_frame`.
    pub false_positives: f64,
    /// Multiplies `location_sigma_m`.
    pub location_sigma: f64,
}

impl Conditions {
    /// The documented factors of each condition.
    pub const fn factors(self) -> ConditionFactors {
        match self {
            Conditions::Clear => ConditionFactors {
                p_detect: 1.0,
                range: 1.0,
                class_confusion: 1.0,
                colour_confusion: 1.0,
                false_positives: 1.0,
                location_sigma: 1.0,
            },
            Conditions::Fog => ConditionFactors {
                p_detect: 0.9,
                range: 0.5,
                class_confusion: 2.0,
                colour_confusion: 2.0,
                false_positives: 2.0,
                location_sigma: 1.5,
            },
            Conditions::Night => ConditionFactors {
                p_detect: 0.85,
                range: 0.6,
                class_confusion: 1.5,
                colour_confusion: 3.0,
                false_positives: 1.5,
                location_sigma: 1.3,
            },
            Conditions::Rain => ConditionFactors {
                p_detect: 0.95,
                range: 0.8,
                class_confusion: 1.5,
                colour_confusion: 1.5,
                false_positives: 1.5,
                location_sigma: 1.2,
            },
        }
    }
}

/// Perception parameters after the conditions' factors are applied.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerceptionParams {
    /// Detection probability at zero range, in [0, 1].
    pub p_detect_max: f64,
    /// Range at which the detection probability halves, metres.
    pub range_half_m: f64,
    /// Probability of a wrong class, in [0, 0.5].
    pub class_confusion: f64,
    /// Probability of a wrong colour, in [0, 0.5].
    pub colour_confusion: f64,
    /// Expected false detections per frame.
    pub false_positives_per_frame: f64,
    /// Position noise, metres.
    pub location_sigma_m: f64,
}

impl PerceptionParams {
    /// Detection probability at range `r_m`: p_max / (1 + (r / r_half)²), so it halves at r_half.
    pub fn p_detect_at(&self, r_m: f64) -> f64 {
        let q = r_m / self.range_half_m;
        (self.p_detect_max / (1.0 + q * q)).clamp(0.0, 1.0)
    }
}

impl PerceptionSpec {
    /// The effective parameters under this scenario's conditions.
    pub fn effective(&self) -> PerceptionParams {
        let f = self.conditions.factors();
        PerceptionParams {
            p_detect_max: (self.p_detect_max * f.p_detect).clamp(0.0, 1.0),
            range_half_m: self.range_half_m * f.range,
            class_confusion: (self.class_confusion * f.class_confusion).clamp(0.0, 0.5),
            colour_confusion: (self.colour_confusion * f.colour_confusion).clamp(0.0, 0.5),
            false_positives_per_frame: self.false_positives_per_frame * f.false_positives,
            location_sigma_m: self.location_sigma_m * f.location_sigma,
        }
    }
}
