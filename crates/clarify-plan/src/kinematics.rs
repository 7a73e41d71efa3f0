//! Franka Emika Panda forward kinematics and positional Jacobians from the maker's modified-DH
//! (Craig) table, with the Franka Hand TCP (`shared/reference/robots.md` §1.1).
//!
//! Each link transform is `T_{i-1,i} = RotX(α_{i-1}) · TransX(a_{i-1}) · RotZ(θ_i) · TransZ(d_i)`,
//! so frame i's z-axis is joint i's rotation axis and its origin lies on that axis; the
//! positional Jacobian of any point p carried by link k is then `∂p/∂θ_i = z_i × (p − o_i)` for
//! i ≤ k and 0 beyond, which is what [`PandaKinematics::point_jacobian`] computes.
//!
//! Frames: the arm's base sits at [`PandaKinematics::base`] in the world (DESIGN §4: (0, 0, 0.6),
//! axes aligned with the world), so "ready" puts the flange at (0.307, 0, 0.590) m in the base
//! frame and the TCP 0.1034 m further along the flange z-axis.

/// Number of arm joints.
pub const DOF: usize = 7;

/// Modified-DH rows (a_{i-1}, d_i, α_{i-1}) for joints 1–7, then the flange (θ = 0).
const DH: [(f64, f64, f64); 8] = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.316, std::f64::consts::FRAC_PI_2),
    (0.0825, 0.0, std::f64::consts::FRAC_PI_2),
    (-0.0825, 0.384, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.0, std::f64::consts::FRAC_PI_2),
    (0.088, 0.0, std::f64::consts::FRAC_PI_2),
    (0.0, 0.107, 0.0),
];

/// Franka Hand TCP offset along the flange z-axis (m); the hand's −π/4 yaw does not move it.
pub const TCP_OFFSET: f64 = 0.1034;

/// Joint position lower limits (rad), Panda datasheet.
pub const Q_MIN: [f64; DOF] = [
    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
];
/// Joint position upper limits (rad), Panda datasheet.
pub const Q_MAX: [f64; DOF] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
/// Joint velocity limits (rad/s), Panda datasheet.
pub const QD_MAX: [f64; DOF] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
/// The libfranka "ready" pose (rad): flange straight down in front of the base.
pub const READY: [f64; DOF] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];

/// A rigid transform: rotation (row-major) and translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Rotation matrix, `r[row][col]`; column k is the frame's k-th axis in the parent frame.
    pub r: [[f64; 3]; 3],
    /// Origin in the parent frame (m).
    pub p: [f64; 3],
}

impl Pose {
    /// The identity transform translated to `p`.
    pub fn at(p: [f64; 3]) -> Self {
        Pose {
            r: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            p,
        }
    }

    /// The frame's z-axis in the parent frame.
    pub fn z_axis(&self) -> [f64; 3] {
        [self.r[0][2], self.r[1][2], self.r[2][2]]
    }

    /// `self · other`.
    pub fn compose(&self, other: &Pose) -> Pose {
        let mut r = [[0.0; 3]; 3];
        let mut p = self.p;
        for (i, row) in r.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell = (0..3).map(|k| self.r[i][k] * other.r[k][j]).sum();
            }
            p[i] += (0..3).map(|k| self.r[i][k] * other.p[k]).sum::<f64>();
        }
        Pose { r, p }
    }

    /// A point given in this frame, expressed in the parent frame.
    pub fn apply(&self, v: [f64; 3]) -> [f64; 3] {
        let mut out = self.p;
        for (i, o) in out.iter_mut().enumerate() {
            *o += (0..3).map(|k| self.r[i][k] * v[k]).sum::<f64>();
        }
        out
    }
}

/// One modified-DH link transform `RotX(α) · TransX(a) · RotZ(θ) · TransZ(d)`.
fn dh_link(a: f64, d: f64, alpha: f64, theta: f64) -> Pose {
    let (sa, ca) = alpha.sin_cos();
    let (st, ct) = theta.sin_cos();
    Pose {
        r: [
            [ct, -st, 0.0],
            [st * ca, ct * ca, -sa],
            [st * sa, ct * sa, ca],
        ],
        p: [a, -sa * d, ca * d],
    }
}

/// All frames of one configuration, world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PandaFrames {
    /// Frames 1–7 (joint i rotates about `joints[i-1]`'s z-axis through its origin).
    pub joints: [Pose; DOF],
    /// The flange frame.
    pub flange: Pose,
    /// The hand TCP position.
    pub tcp: [f64; 3],
}

impl PandaFrames {
    /// Positional Jacobian (3 × 7, column j = ∂p/∂θ_j) of a world point `p` rigidly carried by
    /// link `link` (1–7; 7 also covers the flange, hand and TCP).
    pub fn point_jacobian(&self, p: [f64; 3], link: usize) -> [[f64; DOF]; 3] {
        let mut jac = [[0.0; DOF]; 3];
        for (j, frame) in self.joints.iter().enumerate().take(link.min(DOF)) {
            let z = frame.z_axis();
            let v = [p[0] - frame.p[0], p[1] - frame.p[1], p[2] - frame.p[2]];
            let col = [
                z[1] * v[2] - z[2] * v[1],
                z[2] * v[0] - z[0] * v[2],
                z[0] * v[1] - z[1] * v[0],
            ];
            for (row, c) in jac.iter_mut().zip(col) {
                row[j] = c;
            }
        }
        jac
    }

    /// Positional Jacobian of the TCP.
    pub fn tcp_jacobian(&self) -> [[f64; DOF]; 3] {
        self.point_jacobian(self.tcp, DOF)
    }
}

/// Panda kinematics placed in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PandaKinematics {
    /// The arm base frame in the world.
    pub base: Pose,
}

impl Default for PandaKinematics {
    /// The DESIGN §4 tabletop placement: base at (0, 0, 0.6), world-aligned.
    fn default() -> Self {
        PandaKinematics {
            base: Pose::at([0.0, 0.0, 0.6]),
        }
    }
}

impl PandaKinematics {
    /// Forward kinematics of joint angles `q` (rad).
    pub fn frames(&self, q: &[f64; DOF]) -> PandaFrames {
        let mut current = self.base;
        let mut joints = [current; DOF];
        for (i, joint) in joints.iter_mut().enumerate() {
            let (a, d, alpha) = DH[i];
            current = current.compose(&dh_link(a, d, alpha, q[i]));
            *joint = current;
        }
        let (a, d, alpha) = DH[DOF];
        let flange = current.compose(&dh_link(a, d, alpha, 0.0));
        let tcp = flange.apply([0.0, 0.0, TCP_OFFSET]);
        PandaFrames {
            joints,
            flange,
            tcp,
        }
    }

    /// The TCP position (world frame) of `q`.
    pub fn tcp(&self, q: &[f64; DOF]) -> [f64; 3] {
        self.frames(q).tcp
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        (0..3).all(|k| (a[k] - b[k]).abs() < tol)
    }

    #[test]
    fn ready_pose_puts_the_flange_at_the_known_point_pointing_down() {
        let kin = PandaKinematics {
            base: Pose::at([0.0; 3]),
        };
        let f = kin.frames(&READY);
        assert!(
            close(f.flange.p, [0.3069, 0.0, 0.5903], 5e-4),
            "{:?}",
            f.flange.p
        );
        assert!(close(f.flange.z_axis(), [0.0, 0.0, -1.0], 1e-9));
        assert!(
            close(f.tcp, [0.3069, 0.0, 0.5903 - TCP_OFFSET], 5e-4),
            "{:?}",
            f.tcp
        );
    }

    #[test]
    fn zero_pose_puts_the_flange_above_the_base_pointing_down() {
        let kin = PandaKinematics {
            base: Pose::at([0.0; 3]),
        };
        let f = kin.frames(&[0.0; DOF]);
        assert!(
            close(f.flange.p, [0.088, 0.0, 0.926], 1e-9),
            "{:?}",
            f.flange.p
        );
        assert!(close(f.flange.z_axis(), [0.0, 0.0, -1.0], 1e-9));
    }

    #[test]
    fn world_placement_shifts_the_tcp_by_the_base_offset() {
        let world = PandaKinematics::default().tcp(&READY);
        let local = PandaKinematics {
            base: Pose::at([0.0; 3]),
        }
        .tcp(&READY);
        assert!(close(world, [local[0], local[1], local[2] + 0.6], 1e-12));
    }

    #[test]
    fn analytic_jacobians_match_finite_differences() {
        let kin = PandaKinematics::default();
        let q = [0.3, -0.5, 0.2, -2.0, 0.4, 1.8, 0.6];
        let frames = kin.frames(&q);
        let h = 1e-6;
        for link in 1..=DOF {
            let point = |f: &PandaFrames| f.joints[link - 1].apply([0.02, -0.03, 0.05]);
            let jac = frames.point_jacobian(point(&frames), link);
            for j in 0..DOF {
                let (mut qp, mut qm) = (q, q);
                qp[j] += h;
                qm[j] -= h;
                let (pp, pm) = (point(&kin.frames(&qp)), point(&kin.frames(&qm)));
                for r in 0..3 {
                    let fd = (pp[r] - pm[r]) / (2.0 * h);
                    assert!(
                        (fd - jac[r][j]).abs() < 1e-7,
                        "link {link} joint {j} row {r}: analytic {} vs fd {fd}",
                        jac[r][j]
                    );
                }
            }
        }
        let tcp_jac = frames.tcp_jacobian();
        for j in 0..DOF {
            let (mut qp, mut qm) = (q, q);
            qp[j] += h;
            qm[j] -= h;
            let (pp, pm) = (kin.tcp(&qp), kin.tcp(&qm));
            for r in 0..3 {
                assert!(((pp[r] - pm[r]) / (2.0 * h) - tcp_jac[r][j]).abs() < 1e-7);
            }
        }
    }
}
