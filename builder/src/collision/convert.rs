//! nalgebra ↔ parry (glam) conversions. parry3d-f64 0.31 is built on glam (`DVec3`); the rest of
//! the builder is nalgebra. Every conversion between the two lives here.

use nalgebra::{Point3, Vector3};
use parry3d_f64::math::Vector;

/// nalgebra point → parry vector.
#[inline]
pub fn point_to_parry(p: &Point3<f64>) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

/// nalgebra vector → parry vector.
#[inline]
pub fn vector_to_parry(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// parry vector → nalgebra point.
#[inline]
pub fn point_from_parry(v: Vector) -> Point3<f64> {
    Point3::new(v.x, v.y, v.z)
}

/// parry vector → nalgebra vector.
#[inline]
pub fn vector_from_parry(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let p = Point3::new(1.5, -2.0, 3.25);
        assert_eq!(point_from_parry(point_to_parry(&p)), p);
        let v = Vector3::new(-0.5, 0.0, 7.0);
        assert_eq!(vector_from_parry(vector_to_parry(&v)), v);
    }
}
