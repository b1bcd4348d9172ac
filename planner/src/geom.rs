//! The geometry vocabulary of sarbox: nalgebra's f64 points, vectors and isometries (metres;
//! x east, y north, z up), shared by the planner and the simulators.
//!
//! A position is a [`Point3`] (or a [`Point2`] on the ground), a displacement, velocity or
//! direction a [`Vector3`]: `point - point` is a vector, `point + vector` a point, so the
//! types say which is which. The physics engine (parry3d) works in f32 glam types; the sim
//! converts at that boundary only. Two small traits add what nalgebra leaves out:
//! [`Finite`] (every coordinate finite) and [`AtHeight`] (lift a ground point to a height).
//!
//! Serialisation: nalgebra writes points and vectors as `[x, y, z]` arrays (result files).
//! World files keep the hand-written `(x: 1, y: 2)` form through [`serde_xy`].

pub use nalgebra::{distance, distance_squared};

/// A point on the ground plane, metres.
pub type Point2 = nalgebra::Point2<f64>;
/// A point in space, metres (z = height above ground).
pub type Point3 = nalgebra::Point3<f64>;
/// A horizontal displacement or extent, metres.
pub type Vector2 = nalgebra::Vector2<f64>;
/// A displacement, velocity or direction in space.
pub type Vector3 = nalgebra::Vector3<f64>;
/// A rigid pose (rotation + translation) in space.
pub type Isometry3 = nalgebra::Isometry3<f64>;

/// True when every coordinate is finite (no NaN, no infinity).
pub trait Finite {
    /// True when every coordinate is finite.
    fn is_finite(&self) -> bool;
}

impl<const D: usize> Finite for nalgebra::SVector<f64, D> {
    fn is_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

impl<const D: usize> Finite for nalgebra::Point<f64, D> {
    fn is_finite(&self) -> bool {
        self.coords.is_finite()
    }
}

/// Lifts a ground point to a height.
pub trait AtHeight {
    /// The point at height `z` metres above it.
    fn at_height(self, z: f64) -> Point3;
}

impl AtHeight for Point2 {
    fn at_height(self, z: f64) -> Point3 {
        Point3::new(self.x, self.y, z)
    }
}

/// Serde adapters that write 2D points and vectors as `(x: .., y: ..)` structs, the form world
/// files and specs are written in by hand (`#[serde(with = "serde_xy")]`, and
/// `serde_xy::vec` for lists).
pub mod serde_xy {
    use super::{Point2, Vector2};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    struct Xy {
        x: f64,
        y: f64,
    }

    /// A 2D value with an x and a y.
    pub trait XyValue: Sized {
        /// The coordinates.
        fn xy(&self) -> (f64, f64);
        /// Builds the value from its coordinates.
        fn from_xy(x: f64, y: f64) -> Self;
    }

    impl XyValue for Point2 {
        fn xy(&self) -> (f64, f64) {
            (self.x, self.y)
        }
        fn from_xy(x: f64, y: f64) -> Self {
            Point2::new(x, y)
        }
    }

    impl XyValue for Vector2 {
        fn xy(&self) -> (f64, f64) {
            (self.x, self.y)
        }
        fn from_xy(x: f64, y: f64) -> Self {
            Vector2::new(x, y)
        }
    }

    /// Writes `(x: .., y: ..)`.
    pub fn serialize<T: XyValue, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
        let (x, y) = v.xy();
        Xy { x, y }.serialize(s)
    }

    /// Reads `(x: .., y: ..)`.
    pub fn deserialize<'de, T: XyValue, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
        let Xy { x, y } = Xy::deserialize(d)?;
        Ok(T::from_xy(x, y))
    }

    /// The same for a list: `[(x: .., y: ..), ...]`.
    pub mod vec {
        use super::{Xy, XyValue};
        use serde::{Deserialize, Deserializer, Serialize, Serializer};

        /// Writes a list of `(x: .., y: ..)`.
        pub fn serialize<T: XyValue, S: Serializer>(v: &[T], s: S) -> Result<S::Ok, S::Error> {
            let xs: Vec<Xy> = v.iter().map(|p| p.xy()).map(|(x, y)| Xy { x, y }).collect();
            xs.serialize(s)
        }

        /// Reads a list of `(x: .., y: ..)`.
        pub fn deserialize<'de, T: XyValue, D: Deserializer<'de>>(d: D) -> Result<Vec<T>, D::Error> {
            Ok(Vec::<Xy>::deserialize(d)?.into_iter().map(|p| T::from_xy(p.x, p.y)).collect())
        }
    }
}
