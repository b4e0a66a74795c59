//! Forward kinematics (Eq. 5): the DH chain from the ground frame to the flange.

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};

use crate::model::robot::{DhRow, JointVector, N_JOINTS, Robot};

/// `Rz(theta) Tz(d) Tx(a) Rx(alpha)` for one standard-DH row at DH angle `theta_rad`.
#[inline]
pub fn dh_transform(row: &DhRow, theta_rad: f64) -> IsometryMatrix3<f64> {
    let (st, ct) = theta_rad.sin_cos();
    dh_transform_from_sin_cos(row, st, ct)
}

/// [`dh_transform`] for a DH angle given by its sine and cosine.
#[inline]
pub fn dh_transform_from_sin_cos(row: &DhRow, st: f64, ct: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::new(row.a_m * ct, row.a_m * st, row.d_m),
        dh_rotation(row, st, ct),
    )
}

/// The rotation of a DH row for a DH angle given by its sine and cosine.
#[inline]
pub fn dh_rotation(row: &DhRow, sin_theta: f64, cos_theta: f64) -> Rotation3<f64> {
    let (st, ct) = (sin_theta, cos_theta);
    let (sa, ca) = row.sin_cos_alpha();
    Rotation3::from_matrix_unchecked(Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca))
}

/// The DH frames 0..=6 in the ground frame: `frames[0]` is the base, `frames[6]` the flange.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frames {
    /// Frame i in the ground frame.
    pub frames: [IsometryMatrix3<f64>; N_JOINTS + 1],
}

impl Frames {
    /// Axis z_i of frame i (the axis of joint i+1) in the ground frame.
    #[inline]
    pub fn z(&self, i: usize) -> Vector3<f64> {
        self.frames[i].rotation.matrix().column(2).into_owned()
    }

    /// Origin o_i of frame i in the ground frame.
    #[inline]
    pub fn origin(&self, i: usize) -> Vector3<f64> {
        self.frames[i].translation.vector
    }

    /// The flange pose.
    #[inline]
    pub fn flange(&self) -> IsometryMatrix3<f64> {
        self.frames[N_JOINTS]
    }
}

impl Robot {
    /// The DH angle theta_i of joint i for joint coordinate q_i.
    #[inline]
    pub fn theta(&self, i: usize, q_i: f64) -> f64 {
        q_i + self.dh[i].theta_offset_rad
    }

    /// Every DH frame at joint position `q` (rad), in the ground frame.
    pub fn fk_frames(&self, q: &JointVector) -> Frames {
        self.fk_frames_from_sin_cos(&self.dh_sin_cos(q))
    }

    /// [`Robot::fk_frames`] from the sines and cosines of the DH angles
    /// ([`Robot::dh_sin_cos`]): the same bits, for a caller that needs them again.
    pub fn fk_frames_from_sin_cos(&self, sc: &[(f64, f64); N_JOINTS]) -> Frames {
        let mut frames = [self.base; N_JOINTS + 1];
        for i in 0..N_JOINTS {
            let (st, ct) = sc[i];
            frames[i + 1] = frames[i] * dh_transform_from_sin_cos(&self.dh[i], st, ct);
        }
        Frames { frames }
    }

    /// Sine and cosine of every DH angle θ_i = q_i + offset_i at `q`, each computed once:
    /// what [`Robot::fk_from_sin_cos`] and the Newton–Euler recursion
    /// ([`crate::model::dynamics::Dynamics::inverse_dynamics_from_sin_cos`]) take.
    #[inline]
    pub fn dh_sin_cos(&self, q: &JointVector) -> [(f64, f64); N_JOINTS] {
        std::array::from_fn(|i| self.theta(i, q[i]).sin_cos())
    }

    /// [`Robot::dh_sin_cos`] by the `libm` crate's `sincos` (musl's algorithm, one range
    /// reduction for both): within an ulp of the platform's, not bit-equal, and cheaper
    /// than glibc's (which saves and restores the rounding mode on every call). For values
    /// that only decide (the edge checks' tolerances), never for values written out.
    #[inline]
    pub fn dh_sin_cos_fast(&self, q: &JointVector) -> [(f64, f64); N_JOINTS] {
        std::array::from_fn(|i| libm::sincos(self.theta(i, q[i])))
    }

    /// The flange position and rotation in the ground frame (Eq. 5) from the sines and
    /// cosines of the DH angles ([`Robot::dh_sin_cos`]), in closed form: the chain
    /// `T_base · Π Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)` multiplied out column by column.
    /// Right-multiplying the rotation by Rz(θ) mixes its first two columns, by Rx(α) its
    /// last two, and row i moves the origin by d_i along the old z and a_i along the new x,
    /// so no matrix is built or multiplied: about a third of [`Robot::fk`]'s arithmetic
    /// (the graph's edge checks call it tens of thousands of times per plan). Equal to
    /// `fk` up to rounding (the products are summed in another order).
    pub fn fk_from_sin_cos(&self, sc: &[(f64, f64); N_JOINTS]) -> (Vector3<f64>, Matrix3<f64>) {
        let r = self.base.rotation.matrix();
        let (mut x, mut y, mut z) =
            (r.column(0).into_owned(), r.column(1).into_owned(), r.column(2).into_owned());
        let mut p = self.base.translation.vector;
        for (row, &(st, ct)) in self.dh.iter().zip(sc) {
            let (sa, ca) = row.sin_cos_alpha();
            // R·Rz(θ): x' = x cos θ + y sin θ, y' = y cos θ − x sin θ; z stays.
            let xt = x * ct + y * st;
            let yt = y * ct - x * st;
            // Tz(d) Tx(a): d along z (which Rz left alone), then a along the new x.
            p += z * row.d_m + xt * row.a_m;
            // ·Rx(α): y'' = y' cos α + z sin α, z'' = z cos α − y' sin α.
            y = yt * ca + z * sa;
            z = z * ca - yt * sa;
            x = xt;
        }
        (p, Matrix3::from_columns(&[x, y, z]))
    }

    /// The flange pose in the ground frame at joint position `q` (rad).
    pub fn fk(&self, q: &JointVector) -> IsometryMatrix3<f64> {
        let mut t = self.base;
        for i in 0..N_JOINTS {
            t *= dh_transform(&self.dh[i], self.theta(i, q[i]));
        }
        t
    }
}
