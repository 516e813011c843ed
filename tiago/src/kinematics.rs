//! TIAGo's kinematic chains — torso lift, 7-DoF arm, pan-tilt head — from the URDF joint
//! origins of PAL's public description (../shared/TIAGO.md). Every revolute axis is the
//! joint frame's z; `rpy` is fixed-axis roll-pitch-yaw, R = Rz(yaw) Ry(pitch) Rx(roll).
//! Frames are in `base_footprint`, metres.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// TIAGo's `safety_controller` soft limits sit this far inside the URDF position limits, rad.
pub const SOFT_LIMIT_MARGIN: f64 = 0.07;

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Fixed,
    /// Rotation about the joint frame's z axis.
    Revolute,
    /// Translation along the joint frame's z axis.
    Prismatic,
}

/// One URDF joint: the origin of its child frame in its parent frame, and its limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    pub name: &'static str,
    pub kind: JointKind,
    /// Origin translation, metres.
    pub xyz: [f64; 3],
    /// Origin rotation, roll-pitch-yaw in degrees.
    pub rpy_deg: [f64; 3],
    /// Position limits (rad, or m for prismatic joints).
    pub lower: f64,
    pub upper: f64,
    /// Velocity limit (rad/s, or m/s).
    pub max_velocity: f64,
}

const fn fixed(name: &'static str, xyz: [f64; 3], rpy_deg: [f64; 3]) -> Joint {
    Joint {
        name,
        kind: JointKind::Fixed,
        xyz,
        rpy_deg,
        lower: 0.0,
        upper: 0.0,
        max_velocity: 0.0,
    }
}

const fn revolute(
    name: &'static str,
    xyz: [f64; 3],
    rpy_deg: [f64; 3],
    limits_deg: [f64; 2],
    max_velocity: f64,
) -> Joint {
    Joint {
        name,
        kind: JointKind::Revolute,
        xyz,
        rpy_deg,
        lower: limits_deg[0] * std::f64::consts::PI / 180.0,
        upper: limits_deg[1] * std::f64::consts::PI / 180.0,
        max_velocity,
    }
}

/// base_footprint -> torso_fixed_link: two fixed joints.
pub const BASE: [Joint; 2] = [
    fixed("base_footprint_joint", [0.0, 0.0, 0.0985], [0.0; 3]),
    fixed("torso_fixed_joint", [-0.062, 0.0, 0.193], [0.0; 3]),
];

/// torso_fixed_link -> torso_lift_link.
pub const TORSO: Joint = Joint {
    name: "torso_lift_joint",
    kind: JointKind::Prismatic,
    xyz: [0.0, 0.0, 0.597],
    rpy_deg: [0.0; 3],
    lower: 0.0,
    upper: 0.35,
    max_velocity: 0.07,
};

/// torso_lift_link -> arm_7_link.
pub const ARM: [Joint; 7] = [
    revolute(
        "arm_1_joint",
        [0.15505, 0.014, -0.151],
        [0.0, 0.0, -90.0],
        [0.0, 157.5],
        1.95,
    ),
    revolute(
        "arm_2_joint",
        [0.125, 0.0195, -0.031],
        [90.0, 0.0, 0.0],
        [-90.0, 62.5],
        1.95,
    ),
    revolute(
        "arm_3_joint",
        [0.0895, 0.0, -0.0015],
        [-90.0, 0.0, 90.0],
        [-202.5, 90.0],
        2.35,
    ),
    revolute(
        "arm_4_joint",
        [-0.02, -0.027, -0.222],
        [-90.0, -90.0, 0.0],
        [-22.5, 135.0],
        2.35,
    ),
    revolute(
        "arm_5_joint",
        [-0.162, 0.02, 0.027],
        [90.0, -90.0, -90.0],
        [-120.0, 120.0],
        1.95,
    ),
    revolute(
        "arm_6_joint",
        [0.0, 0.0, 0.15],
        [0.0, -90.0, -90.0],
        [-90.0, 90.0],
        1.76,
    ),
    revolute(
        "arm_7_joint",
        [0.0, 0.0, 0.0],
        [90.0, 0.0, 90.0],
        [-120.0, 120.0],
        1.76,
    ),
];

/// arm_7_link -> arm_tool_link.
pub const TOOL: Joint = fixed("arm_tool_joint", [0.0, 0.0, 0.046], [90.0, -90.0, 180.0]);

/// torso_lift_link -> head_2_link.
pub const HEAD: [Joint; 2] = [
    revolute(
        "head_1_joint",
        [0.182, 0.0, 0.0],
        [0.0; 3],
        [-75.0, 75.0],
        3.0,
    ),
    revolute(
        "head_2_joint",
        [0.005, 0.0, 0.098],
        [90.0, 0.0, 0.0],
        [-60.0, 45.0],
        3.0,
    ),
];

/// head_2_link -> xtion_rgb_optical_frame.
pub const CAMERA: [Joint; 3] = [
    fixed("xtion_joint", [0.0908, 0.08, 0.0], [-90.0, 0.0, 0.0]),
    fixed("xtion_rgb_joint", [0.0, 0.022, 0.0], [0.0; 3]),
    fixed("xtion_rgb_optical_joint", [0.0; 3], [-90.0, 0.0, -90.0]),
];

impl Joint {
    /// The joint's fixed origin.
    pub fn origin(&self) -> Isometry3<f64> {
        let [r, p, y] = self.rpy_deg.map(f64::to_radians);
        Isometry3::from_parts(
            Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]),
            UnitQuaternion::from_euler_angles(r, p, y),
        )
    }

    /// The child frame in the parent frame at joint position `q`.
    pub fn transform(&self, q: f64) -> Isometry3<f64> {
        let motion = match self.kind {
            JointKind::Fixed => Isometry3::identity(),
            JointKind::Revolute => Isometry3::rotation(Vector3::z() * q),
            JointKind::Prismatic => Isometry3::translation(0.0, 0.0, q),
        };
        self.origin() * motion
    }

    /// `q` clamped to the position limits (fixed joints: 0).
    pub fn clamp(&self, q: f64) -> f64 {
        q.clamp(self.lower, self.upper)
    }

    /// The `safety_controller`'s soft limits: [`SOFT_LIMIT_MARGIN`] inside the URDF's.
    pub fn soft_limits(&self) -> (f64, f64) {
        (
            self.lower + SOFT_LIMIT_MARGIN,
            self.upper - SOFT_LIMIT_MARGIN,
        )
    }
}

/// A configuration of the joints the simulation moves.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Configuration {
    /// torso_lift_joint, m.
    pub torso: f64,
    /// arm_1_joint … arm_7_joint, rad.
    pub arm: [f64; 7],
    /// head_1_joint (pan), head_2_joint (tilt), rad.
    pub head: [f64; 2],
}

/// The frames of every link, in base_footprint.
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    pub torso_lift: Isometry3<f64>,
    /// arm_1_link … arm_7_link.
    pub arm: [Isometry3<f64>; 7],
    pub tool: Isometry3<f64>,
    /// head_1_link, head_2_link.
    pub head: [Isometry3<f64>; 2],
    /// xtion_rgb_optical_frame: z forward, x right, y down.
    pub camera: Isometry3<f64>,
}

/// Forward kinematics of every link.
pub fn forward(c: &Configuration) -> Frames {
    let torso_fixed = BASE
        .iter()
        .fold(Isometry3::identity(), |t, j| t * j.origin());
    let torso_lift = torso_fixed * TORSO.transform(c.torso);
    let mut arm = [Isometry3::identity(); 7];
    let mut t = torso_lift;
    for (i, (j, q)) in ARM.iter().zip(c.arm).enumerate() {
        t *= j.transform(q);
        arm[i] = t;
    }
    let tool = t * TOOL.origin();
    let head_1 = torso_lift * HEAD[0].transform(c.head[0]);
    let head_2 = head_1 * HEAD[1].transform(c.head[1]);
    let camera = CAMERA.iter().fold(head_2, |t, j| t * j.origin());
    Frames {
        torso_lift,
        arm,
        tool,
        head: [head_1, head_2],
        camera,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(p: Vector3<f64>, expected: [f64; 3], tol: f64) {
        let e = Vector3::from(expected);
        assert!((p - e).norm() < tol, "{p:?} is not within {tol} of {e:?}");
    }

    // Check values from TIAGO.md, within 5 mm.
    #[test]
    fn arm_straight_points_right() {
        let f = forward(&Configuration::default());
        close(f.tool.translation.vector, [0.114, -0.781, 0.707], 0.005);
    }

    #[test]
    fn home_pose() {
        let c = Configuration {
            arm: [0.20, -1.34, -0.20, 1.94, -1.57, 1.37, 0.0],
            ..Default::default()
        };
        close(
            forward(&c).tool.translation.vector,
            [0.148, 0.160, 0.469],
            0.005,
        );
    }

    #[test]
    fn camera_looks_forward() {
        let f = forward(&Configuration::default());
        close(f.camera.translation.vector, [0.216, 0.022, 1.067], 0.005);
        close(f.camera.rotation * Vector3::z(), [1.0, 0.0, 0.0], 1e-9);
        // Optical frame: x to the image's right (-y of the robot), y down.
        close(f.camera.rotation * Vector3::x(), [0.0, -1.0, 0.0], 1e-9);
        close(f.camera.rotation * Vector3::y(), [0.0, 0.0, -1.0], 1e-9);
    }

    #[test]
    fn torso_lifts_everything_above_it() {
        let low = forward(&Configuration::default());
        let high = forward(&Configuration {
            torso: 0.3,
            ..Default::default()
        });
        let d = high.tool.translation.vector - low.tool.translation.vector;
        close(d, [0.0, 0.0, 0.3], 1e-12);
        let d = high.camera.translation.vector - low.camera.translation.vector;
        close(d, [0.0, 0.0, 0.3], 1e-12);
    }

    #[test]
    fn head_pan_turns_the_camera_left() {
        let c = Configuration {
            head: [0.5, 0.0],
            ..Default::default()
        };
        let z = forward(&c).camera.rotation * Vector3::z();
        close(z, [0.5f64.cos(), 0.5f64.sin(), 0.0], 1e-9);
    }

    #[test]
    fn limits_clamp() {
        assert_eq!(ARM[0].clamp(-1.0), 0.0);
        assert!((ARM[0].clamp(10.0) - 157.5f64.to_radians()).abs() < 1e-12);
        assert_eq!(TORSO.clamp(0.5), 0.35);
    }
}
