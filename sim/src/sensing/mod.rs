//! Sensing: the forward camera (frustum, occlusion, ground coverage) and the seeded, noisy
//! perception model that turns what the camera sees into detections.

pub mod camera;
pub mod perception;
