//! The one conversion point between rapier's glam math types and the nalgebra types used by
//! the model and the controllers. Nothing else in the crate touches glam directly.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Rotation, Vector};

/// nalgebra vector → rapier (glam) vector.
#[inline]
pub fn to_rapier_vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// rapier (glam) vector → nalgebra vector.
#[inline]
pub fn from_rapier_vector(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra unit quaternion → rapier (glam) rotation.
#[inline]
pub fn to_rapier_rotation(q: &UnitQuaternion<f64>) -> Rotation {
    let q = q.quaternion();
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

/// rapier (glam) rotation → nalgebra unit quaternion (renormalized).
#[inline]
pub fn from_rapier_rotation(q: &Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z))
}

/// rapier rotation → nalgebra rotation matrix (body to world).
#[inline]
pub fn rotation_matrix(q: &Rotation) -> Matrix3<f64> {
    from_rapier_rotation(q).to_rotation_matrix().into_inner()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_round_trip_and_action() {
        let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
        let r = to_rapier_rotation(&q);
        let back = from_rapier_rotation(&r);
        assert!(q.angle_to(&back) < 1e-14);
        // glam and nalgebra rotate a vector identically.
        let v = Vector3::new(0.3, -1.2, 2.0);
        let rv = from_rapier_vector(r * to_rapier_vector(&v));
        assert!((rv - q * v).norm() < 1e-14);
    }
}
