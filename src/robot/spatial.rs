//! Spatial algebra (Featherstone, "Rigid Body Dynamics Algorithms", ch. 2) on fixed-size
//! nalgebra types. Spatial vectors are ordered `[linear; angular]`, as in Pinocchio.
//!
//! A motion `m` expressed in frame B is the twist of a body seen at B's origin in B's axes;
//! a force `f` in frame B is the wrench about B's origin in B's axes. [`Se3`] `a_m_b` maps
//! B-coordinates into A-coordinates (Pinocchio's `aMb`).

use nalgebra::{Isometry3, Matrix3, Matrix6, Rotation3, Translation3, UnitQuaternion, Vector3};

/// A rigid transform stored as rotation matrix and translation, the fastest form for the
/// recursive algorithms. `a_m_b.act_*` maps quantities from frame B to frame A.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3 {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

/// A spatial motion vector (twist, spatial acceleration), `[linear; angular]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
}

/// A spatial force vector (wrench, momentum), `[linear; angular]` with the moment about the
/// frame origin.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
}

/// A spatial inertia: mass, centre of mass in the body frame and rotational inertia about the
/// centre of mass in the body axes (Pinocchio's `Inertia`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    pub com: Vector3<f64>,
    pub rotational: Matrix3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    pub fn from_isometry(pose: &Isometry3<f64>) -> Self {
        Self {
            rotation: *pose.rotation.to_rotation_matrix().matrix(),
            translation: pose.translation.vector,
        }
    }

    /// The same transform as an isometry (rotation re-orthonormalized through a quaternion).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let rotation =
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rotation));
        Isometry3::from_parts(Translation3::from(self.translation), rotation)
    }

    /// `self * other`: `a_m_b * b_m_c = a_m_c`.
    #[inline]
    pub fn compose(&self, other: &Se3) -> Se3 {
        Se3 {
            rotation: self.rotation * other.rotation,
            translation: self.translation + self.rotation * other.translation,
        }
    }

    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rotation.transpose();
        Se3 {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// Maps a point from B into A.
    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// Motion from B to A (Featherstone's `X` applied to a motion vector).
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let angular = self.rotation * m.angular;
        Motion {
            linear: self.rotation * m.linear + self.translation.cross(&angular),
            angular,
        }
    }

    /// Motion from A to B.
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        let rt = self.rotation.transpose();
        Motion {
            linear: rt * (m.linear - self.translation.cross(&m.angular)),
            angular: rt * m.angular,
        }
    }

    /// Force from B to A (Featherstone's `X*`).
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let linear = self.rotation * f.linear;
        Force {
            linear,
            angular: self.rotation * f.angular + self.translation.cross(&linear),
        }
    }

    /// Force from A to B.
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        let rt = self.rotation.transpose();
        Force {
            linear: rt * f.linear,
            angular: rt * (f.angular - self.translation.cross(&f.linear)),
        }
    }

    /// Inertia from B to A.
    #[inline]
    pub fn act_inertia(&self, inertia: &Inertia) -> Inertia {
        Inertia {
            mass: inertia.mass,
            com: self.transform_point(&inertia.com),
            rotational: self.rotation * inertia.rotational * self.rotation.transpose(),
        }
    }
}

impl Motion {
    pub fn zero() -> Self {
        Self::default()
    }

    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    /// Spatial cross product for motions, `self ×m`, Featherstone eq. 2.31.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            linear: self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
            angular: self.angular.cross(&m.angular),
        }
    }

    /// Spatial cross product for forces, `self ×* f`, Featherstone eq. 2.32.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            linear: self.angular.cross(&f.linear),
            angular: self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
        }
    }

    /// The power pairing `mᵀ f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.linear.dot(&f.linear) + self.angular.dot(&f.angular)
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion {
            linear: self.linear + o.linear,
            angular: self.angular + o.angular,
        }
    }
}

impl std::ops::Mul<f64> for Motion {
    type Output = Motion;
    #[inline]
    fn mul(self, s: f64) -> Motion {
        Motion {
            linear: self.linear * s,
            angular: self.angular * s,
        }
    }
}

impl Force {
    pub fn zero() -> Self {
        Self::default()
    }

    /// The same wrench with its moment taken about `point` instead of the frame origin.
    #[inline]
    pub fn moment_about(&self, point: &Vector3<f64>) -> Force {
        Force {
            linear: self.linear,
            angular: self.angular - point.cross(&self.linear),
        }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            linear: self.linear + o.linear,
            angular: self.angular + o.angular,
        }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.linear += o.linear;
        self.angular += o.angular;
    }
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    /// `I v`: the momentum of a body with this inertia moving with twist `v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        // Velocity of the centre of mass, then h = (m v_c, I_c ω + c × m v_c).
        let linear = (v.linear - self.com.cross(&v.angular)) * self.mass;
        Force {
            linear,
            angular: self.rotational * v.angular + self.com.cross(&linear),
        }
    }

    /// Sum of two inertias expressed in the same frame (parallel-axis theorem).
    #[inline]
    pub fn add(&self, other: &Inertia) -> Inertia {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Inertia {
                mass,
                com: Vector3::zeros(),
                rotational: self.rotational + other.rotational,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let d1 = self.com - com;
        let d2 = other.com - com;
        Inertia {
            mass,
            com,
            rotational: self.rotational
                + other.rotational
                + parallel_axis(self.mass, &d1)
                + parallel_axis(other.mass, &d2),
        }
    }

    /// The 6×6 matrix of this inertia, `[[m 1, −m [c]×], [m [c]×, I_c − m [c]×²]]`.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let cx = self.com.cross_matrix() * self.mass;
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.mass));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cx));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&cx);
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(self.rotational + parallel_axis(self.mass, &self.com)));
        out
    }
}

/// `−m [d]×²`, the inertia of a point mass `m` at `d` about the origin.
#[inline]
pub fn parallel_axis(mass: f64, d: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass
}

/// Rotation about the unit `axis` by `angle` (Rodrigues' formula).
#[inline]
pub fn axis_angle_rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let k = axis.cross_matrix();
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// Rotation matrix from URDF roll-pitch-yaw (fixed axes X, then Y, then Z: `Rz Ry Rx`).
pub fn rpy_rotation(rpy: [f64; 3]) -> Matrix3<f64> {
    *Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).matrix()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Se3, Motion, Force, Inertia) {
        let m = Se3::new(
            rpy_rotation([0.3, -0.7, 1.9]),
            Vector3::new(0.4, -1.2, 0.25),
        );
        let v = Motion::new(Vector3::new(1.0, -2.0, 0.5), Vector3::new(-0.3, 0.8, 1.1));
        let f = Force {
            linear: Vector3::new(3.0, 0.2, -1.0),
            angular: Vector3::new(0.1, -0.4, 2.0),
        };
        let inertia = Inertia {
            mass: 2.5,
            com: Vector3::new(0.1, 0.05, -0.2),
            rotational: Matrix3::new(0.3, 0.01, 0.0, 0.01, 0.2, 0.02, 0.0, 0.02, 0.25),
        };
        (m, v, f, inertia)
    }

    #[test]
    fn act_inverse_undoes_act() {
        let (m, v, f, _) = sample();
        let back = m.act_inv_motion(&m.act_motion(&v));
        assert!((back.linear - v.linear).norm() + (back.angular - v.angular).norm() < 1e-14);
        let back = m.act_inv_force(&m.act_force(&f));
        assert!((back.linear - f.linear).norm() + (back.angular - f.angular).norm() < 1e-14);
    }

    #[test]
    fn power_is_frame_independent() {
        let (m, v, f, _) = sample();
        let power = v.dot(&f);
        assert!((m.act_motion(&v).dot(&m.act_force(&f)) - power).abs() < 1e-13);
    }

    #[test]
    fn inertia_matrix_agrees_with_inertia_times_motion() {
        let (m, v, _, inertia) = sample();
        let as_vector = |f: &Force| {
            nalgebra::Vector6::new(
                f.linear.x,
                f.linear.y,
                f.linear.z,
                f.angular.x,
                f.angular.y,
                f.angular.z,
            )
        };
        let v6 = nalgebra::Vector6::new(
            v.linear.x,
            v.linear.y,
            v.linear.z,
            v.angular.x,
            v.angular.y,
            v.angular.z,
        );
        assert!((inertia.to_matrix() * v6 - as_vector(&inertia.mul_motion(&v))).amax() < 1e-14);
        // Moving the inertia and the motion together moves the momentum as a force.
        let moved = m.act_inertia(&inertia).mul_motion(&m.act_motion(&v));
        let expected = m.act_force(&inertia.mul_motion(&v));
        assert!((as_vector(&moved) - as_vector(&expected)).amax() < 1e-13);
    }

    #[test]
    fn added_inertias_give_summed_momentum() {
        let (m, v, _, a) = sample();
        let b = m.act_inertia(&a);
        let sum = a.add(&b).mul_motion(&v);
        let parts = a.mul_motion(&v) + b.mul_motion(&v);
        assert!((sum.linear - parts.linear).norm() + (sum.angular - parts.angular).norm() < 1e-13);
    }

    #[test]
    fn rodrigues_equals_nalgebra_axis_angle() {
        for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
            let r = axis_angle_rotation(&axis, 0.7);
            let expected =
                *Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), 0.7).matrix();
            assert!((r - expected).amax() < 1e-15);
        }
    }
}
