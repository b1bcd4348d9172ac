//! Sensing: the forward camera (frustum, occlusion, ground coverage) and the seeded, noisy
//! perception model that turns what the camera sees into detections, with the parameters it
//! flies with: a world's `perception` section under its conditions ([`conditions`]) or a
//! named detector class ([`profile`]).

pub mod camera;
pub mod conditions;
pub mod perception;
pub mod profile;
