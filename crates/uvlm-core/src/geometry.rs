//! Small geometry vocabulary of the aerodynamic core: vectors, rotations and the rigid motion of a surface.
//!
//! Frames: G is the inertial ground frame (x forward, y left, z up; docs/FRAMES.md). Every surface mesh is given in
//! its own local frame (for a wing, the wing frame w); a [`RigidMotion`] gives, at one instant, the pose of that
//! local frame in G and its velocity. Units: metres, seconds, radians.

use crate::error::{Result, UvlmError};

/// A 3-vector (components in the frame named by the variable).
pub type Vec3 = nalgebra::Vector3<f64>;
/// A 3×3 matrix, used for rotations `R_G_local` (columns are the local axes written in G).
pub type Mat3 = nalgebra::Matrix3<f64>;

/// Tolerance on orthonormality and determinant of a rotation matrix.
pub const ROTATION_TOL: f64 = 1e-9;

/// Pose and velocity of a surface's local frame in G at one instant.
///
/// A point with local coordinates `p` sits at `origin_g + r_g_local * p` in G and moves with velocity
/// `v_origin_g + omega_g × (r_g_local * p)` (rigid body).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidMotion {
    /// Position of the local frame's origin in G (m).
    pub origin_g: Vec3,
    /// Rotation taking local components to G components (columns: local axes in G); proper orthogonal.
    pub r_g_local: Mat3,
    /// Velocity of the local origin in G (m/s).
    pub v_origin_g: Vec3,
    /// Angular velocity of the local frame, components in G (rad/s).
    pub omega_g: Vec3,
}

impl Default for RigidMotion {
    fn default() -> Self {
        Self::identity()
    }
}

impl RigidMotion {
    /// The local frame coincides with G and is at rest.
    pub fn identity() -> Self {
        Self {
            origin_g: Vec3::zeros(),
            r_g_local: Mat3::identity(),
            v_origin_g: Vec3::zeros(),
            omega_g: Vec3::zeros(),
        }
    }

    /// A frame at `origin_g`, rotated by `r_g_local`, translating at `v_origin_g`, not rotating.
    pub fn translating(origin_g: Vec3, r_g_local: Mat3, v_origin_g: Vec3) -> Self {
        Self {
            origin_g,
            r_g_local,
            v_origin_g,
            omega_g: Vec3::zeros(),
        }
    }

    /// Check that every entry is finite and that `r_g_local` is a rotation (orthonormal, det +1, within
    /// [`ROTATION_TOL`]). `name` prefixes the field in the error, e.g. `motions[1]`.
    pub fn validate(&self, name: &str) -> Result<()> {
        let fields: [(&str, &[f64]); 4] = [
            ("origin_g", self.origin_g.as_slice()),
            ("r_g_local", self.r_g_local.as_slice()),
            ("v_origin_g", self.v_origin_g.as_slice()),
            ("omega_g", self.omega_g.as_slice()),
        ];
        for (field, values) in fields {
            if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
                return Err(UvlmError::input(format!("{name}.{field}"), bad, "finite components"));
            }
        }
        let r = &self.r_g_local;
        let err = (r.transpose() * r - Mat3::identity()).abs().max();
        if err > ROTATION_TOL {
            return Err(UvlmError::input(
                format!("{name}.r_g_local"),
                format!("matrix with |RᵀR − I|max = {err:.3e}"),
                format!("an orthonormal rotation matrix (tolerance {ROTATION_TOL:e})"),
            ));
        }
        let det = r.determinant();
        if (det - 1.0).abs() > ROTATION_TOL {
            return Err(UvlmError::input(
                format!("{name}.r_g_local"),
                format!("matrix with determinant {det}"),
                "a proper rotation (determinant +1; a mirrored wing uses a right-handed frame, see docs/FRAMES.md)",
            ));
        }
        Ok(())
    }

    /// Position in G of a point given in local coordinates.
    #[inline]
    pub fn point_to_g(&self, p_local: &Vec3) -> Vec3 {
        self.origin_g + self.r_g_local * p_local
    }

    /// Local coordinates of a point given in G.
    #[inline]
    pub fn point_to_local(&self, p_g: &Vec3) -> Vec3 {
        self.r_g_local.transpose() * (p_g - self.origin_g)
    }

    /// G components of a vector given in local components.
    #[inline]
    pub fn vector_to_g(&self, v_local: &Vec3) -> Vec3 {
        self.r_g_local * v_local
    }

    /// Velocity in G of the material point of the rigid frame that is at `p_g` (m/s).
    #[inline]
    pub fn velocity_at(&self, p_g: &Vec3) -> Vec3 {
        self.v_origin_g + self.omega_g.cross(&(p_g - self.origin_g))
    }
}

/// Check that all components of a vector are finite.
pub fn check_finite_vec(field: &str, v: &Vec3) -> Result<()> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(bad) => Err(UvlmError::input(field, bad, "finite components")),
        None => Ok(()),
    }
}

/// Rotation about the x axis by `angle` (rad), right-handed.
pub fn rot_x(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about the y axis by `angle` (rad), right-handed.
pub fn rot_y(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about the z axis by `angle` (rad), right-handed.
pub fn rot_z(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_rejects_nan_and_non_rotations() {
        let mut m = RigidMotion::identity();
        assert!(m.validate("m").is_ok());
        m.v_origin_g.x = f64::NAN;
        let e = m.validate("m").unwrap_err();
        assert!(e.to_string().contains("m.v_origin_g"), "{e}");
        let mut m = RigidMotion::identity();
        m.r_g_local[(0, 0)] = -1.0; // a reflection
        let e = m.validate("m").unwrap_err();
        assert!(e.to_string().contains("determinant"), "{e}");
        m.r_g_local[(0, 0)] = 1.1;
        assert!(m.validate("m").is_err());
        let m = RigidMotion {
            r_g_local: rot_z(0.3) * rot_x(-1.1) * rot_y(2.0),
            ..RigidMotion::identity()
        };
        assert!(m.validate("m").is_ok());
    }

    #[test]
    fn rigid_velocity() {
        let m = RigidMotion {
            origin_g: Vec3::new(1.0, 0.0, 0.0),
            r_g_local: rot_z(0.5),
            v_origin_g: Vec3::new(0.0, 0.0, 1.0),
            omega_g: Vec3::new(0.0, 0.0, 2.0),
        };
        let p = m.point_to_g(&Vec3::new(1.0, 0.0, 0.0));
        assert!((m.point_to_local(&p) - Vec3::new(1.0, 0.0, 0.0)).norm() < 1e-15);
        let v = m.velocity_at(&p);
        let expected = Vec3::new(0.0, 0.0, 1.0) + Vec3::new(0.0, 0.0, 2.0).cross(&(p - m.origin_g));
        assert!((v - expected).norm() < 1e-15);
    }
}
