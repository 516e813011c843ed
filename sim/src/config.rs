//! What a simulation run is made of: the scene, its seed and every parameter, each with a
//! default. Ranges are `[lo, hi]` and are drawn from uniformly with the run's seed; a range
//! `[a, a]` fixes the value. Lengths in metres, angles in radians unless the field says `_deg`,
//! times in seconds. (De)serialises as JSON (`selfother sim --print-config`).

use crate::image::Encoding;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The scenes the simulator can build.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum SceneKind {
    /// A body-size planar mirror in front of the robot; the camera sees the arm's reflection.
    #[default]
    #[serde(rename = "mirror")]
    Mirror,
    /// A second TIAGo facing ours, waving left/right with its own random pauses.
    #[serde(rename = "robot")]
    Robot,
    /// A person in front imitating our waving with a reaction delay and minimum-jerk strokes.
    #[serde(rename = "human")]
    Human,
    /// A second TIAGo copying our arm, by default with zero delay (the paper's perfect
    /// synchrony; `other.copy_delay_s` delays it).
    #[serde(rename = "sync")]
    Sync,
    /// A room in which nothing in view moves.
    #[serde(rename = "static")]
    Static,
    /// The static room with stronger sensor noise and light flicker.
    #[serde(rename = "noise")]
    Noise,
    /// The mirror, and a person walking through the view (seen in the mirror).
    #[serde(rename = "mirror+human")]
    MirrorHuman,
}

impl SceneKind {
    pub const ALL: [SceneKind; 7] = [
        SceneKind::Mirror,
        SceneKind::Robot,
        SceneKind::Human,
        SceneKind::Sync,
        SceneKind::Static,
        SceneKind::Noise,
        SceneKind::MirrorHuman,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Mirror => "mirror",
            SceneKind::Robot => "robot",
            SceneKind::Human => "human",
            SceneKind::Sync => "sync",
            SceneKind::Static => "static",
            SceneKind::Noise => "noise",
            SceneKind::MirrorHuman => "mirror+human",
        }
    }

    /// Whether the scene has a mirror.
    pub fn has_mirror(self) -> bool {
        matches!(self, SceneKind::Mirror | SceneKind::MirrorHuman)
    }
}

impl fmt::Display for SceneKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A scene name the simulator does not know.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown scene {0:?} (expected one of mirror, robot, human, sync, static, noise, mirror+human)"
)]
pub struct UnknownScene(pub String);

impl FromStr for SceneKind {
    type Err = UnknownScene;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SceneKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownScene(s.to_string()))
    }
}

/// A parameter that is out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid sim config: {field} {reason}")]
pub struct ConfigError {
    pub field: &'static str,
    pub reason: String,
}

/// A whole run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SceneConfig {
    pub scene: SceneKind,
    pub seed: u64,
    pub rates: Rates,
    pub robot: RobotConfig,
    pub wave: WaveConfig,
    pub camera: CameraConfig,
    pub room: RoomConfig,
    pub mirror: MirrorConfig,
    pub other: OtherRobotConfig,
    pub human: HumanConfig,
    pub passer: PasserConfig,
}

impl Default for SceneConfig {
    fn default() -> Self {
        Self::new(SceneKind::Mirror, 0)
    }
}

/// Simulation rates, Hz. Joint states and camera frames are due on the physics ticks where
/// their own clocks (tick × rate / physics rate) pass an integer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Rates {
    /// Integration of commanded joint velocities.
    pub physics_hz: f64,
    /// `JOINT_STATE` (TIAGo: 50 Hz).
    pub joint_state_hz: f64,
    /// `CAMERA_RGB` (TIAGo's Xtion: 30 Hz).
    pub camera_hz: f64,
}

impl Default for Rates {
    fn default() -> Self {
        Self {
            physics_hz: 150.0,
            joint_state_hz: 50.0,
            camera_hz: 30.0,
        }
    }
}

/// Our robot outside the mirror scenes (which draw torso and head from their own ranges).
/// The head looks 0.15 rad down by default, 0.1 rad up in the `human` scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotConfig {
    /// torso_lift_joint, m.
    pub torso: f64,
    /// head_1_joint (pan), head_2_joint (tilt), rad.
    pub head: [f64; 2],
    /// The arm's initial joints, rad (default: the wave's start keypoint).
    pub arm: [f64; 7],
    /// Standard deviation of the encoder noise on reported positions, rad.
    pub encoder_noise: f64,
    /// Standard deviation of the noise on reported velocities, rad/s.
    pub velocity_noise: f64,
    /// Dead-man timeout: the arm stops when no command arrived for this long, s.
    pub command_timeout: f64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            torso: 0.15,
            // Looking a little down, so a robot or a person ahead is seen whole.
            head: [0.0, -0.15],
            arm: WAVE_START,
            encoder_noise: 0.0005,
            velocity_noise: 0.002,
            command_timeout: 0.5,
        }
    }
}

/// PAL's play_motion `wave` keypoints (TIAGO.md): start, then the right and left ends.
pub use tiago::wave::{LEFT as WAVE_LEFT, RIGHT as WAVE_RIGHT, START as WAVE_START};

/// The built-in waving motion (used when no bus commands the arm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WaveConfig {
    pub start: [f64; 7],
    pub left: [f64; 7],
    pub right: [f64; 7],
    /// Scales both stroke ends about their midpoint (1 = PAL's keypoints).
    pub amplitude: f64,
    /// Duration of one minimum-jerk stroke, s (PAL's keypoints are 1 s apart).
    pub stroke_s: f64,
    /// Pause between strokes, drawn per stroke, s.
    pub pause_s: [f64; 2],
    /// Fastest joint speed of the first move from the initial pose to `start`, rad/s.
    pub approach_speed: f64,
}

impl Default for WaveConfig {
    fn default() -> Self {
        Self {
            start: WAVE_START,
            left: WAVE_LEFT,
            right: WAVE_RIGHT,
            amplitude: 1.0,
            stroke_s: 1.0,
            pause_s: [0.0, 3.0],
            approach_speed: 0.5,
        }
    }
}

/// Camera noise and light.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraConfig {
    pub encoding: Encoding,
    /// Standard deviation of per-pixel, per-channel Gaussian noise, grey levels (0 = none).
    pub noise_sigma: f64,
    /// Light flicker: relative amplitude of the global brightness gain (0 = none).
    pub flicker: f64,
    /// Frequency of the flicker's periodic part, Hz (mains lights alias to a few Hz).
    pub flicker_hz: f64,
    /// Probability that a rendered frame is lost on its way (not published as `CAMERA_RGB`),
    /// drawn per frame from the seed's `camera-drop` stream (0 = none).
    pub drop_probability: f64,
    /// Frames between taking a frame and its delivery: frame n reaches the bus when frame
    /// n + latency_frames is taken (at 30 Hz, 1 is 33 ms, what a USB camera and its driver
    /// take), stamped with the time it was taken; in lock-step the camera then draws the
    /// next frames while the actors work (faster trials). At most [`MAX_LATENCY_FRAMES`].
    /// Default 0: 1 cost held-out accuracy (README, "Speed").
    pub latency_frames: u32,
}

/// The longest `camera.latency_frames` (a second at 30 Hz).
pub const MAX_LATENCY_FRAMES: u32 = 30;

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            encoding: Encoding::Rgb8,
            noise_sigma: 1.5,
            flicker: 0.0,
            flicker_hz: 7.0,
            drop_probability: 0.0,
            latency_frames: 0,
        }
    }
}

/// The room around the robot (an axis-aligned box, robot at the origin facing +x).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoomConfig {
    /// x of the wall behind the robot and of the wall ahead.
    pub back: f64,
    pub front: f64,
    /// Half the room's width (walls at y = ±half_width).
    pub half_width: f64,
    pub height: f64,
    /// Tables, shelves, plants along the walls, placed by seed.
    pub furniture: bool,
}

impl Default for RoomConfig {
    fn default() -> Self {
        Self {
            back: -3.5,
            front: 4.5,
            half_width: 3.0,
            height: 2.7,
            furniture: true,
        }
    }
}

/// The mirror scene's draw: where the mirror stands relative to the robot, and the robot's
/// torso and head. Draws are repeated until the arm is visible in the mirror over the whole wave.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MirrorConfig {
    /// Distance of the mirror's centre ahead of the base, m.
    pub distance: [f64; 2],
    /// Sideways offset of the mirror's centre (+y = robot's left), m.
    pub lateral: [f64; 2],
    /// Turn of the mirror about the vertical, degrees.
    pub yaw_deg: [f64; 2],
    /// The robot's torso lift, m.
    pub torso: [f64; 2],
    /// The robot's head pan and tilt (negative tilt looks down), degrees.
    pub head_pan_deg: [f64; 2],
    pub head_tilt_deg: [f64; 2],
    /// Size of the reflecting glass and the height of its lower edge, m.
    pub width: f64,
    pub height: f64,
    pub bottom: f64,
    /// Margin the hand keeps from the image border in the visibility check, pixels.
    pub margin_px: f64,
    /// Draws before giving up.
    pub max_attempts: u32,
}

impl Default for MirrorConfig {
    fn default() -> Self {
        Self {
            distance: [0.9, 1.4],
            lateral: [-0.2, 0.2],
            yaw_deg: [-20.0, 20.0],
            torso: [0.10, 0.25],
            head_pan_deg: [-10.0, 10.0],
            head_tilt_deg: [-12.0, 3.0],
            width: 0.9,
            height: 1.7,
            bottom: 0.15,
            margin_px: 20.0,
            max_attempts: 500,
        }
    }
}

/// The other TIAGo (scenes `robot` and `sync`), facing ours.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OtherRobotConfig {
    /// Distance of its base ahead of ours, m.
    pub distance: [f64; 2],
    /// Sideways offset, m.
    pub lateral: [f64; 2],
    /// Deviation from facing ours exactly, degrees.
    pub yaw_deg: [f64; 2],
    pub torso: [f64; 2],
    /// Scene `sync`: the other arm is ours as it was this long ago, s (rounded to whole
    /// physics ticks; until that much time has passed it holds our initial arm). 0 copies
    /// our arm on the same tick.
    pub copy_delay_s: f64,
}

impl Default for OtherRobotConfig {
    fn default() -> Self {
        Self {
            distance: [2.1, 2.6],
            lateral: [-0.2, 0.2],
            yaw_deg: [-10.0, 10.0],
            torso: [0.10, 0.25],
            copy_delay_s: 0.0,
        }
    }
}

/// The longest `other.copy_delay_s` (the history it needs is kept per physics tick).
pub const MAX_COPY_DELAY_S: f64 = 10.0;

/// The person imitating our waving (scene `human`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HumanConfig {
    /// Distance ahead of our base, m.
    pub distance: [f64; 2],
    pub lateral: [f64; 2],
    /// Body height, m.
    pub height: [f64; 2],
    /// Reaction delay after our hand starts a stroke, drawn per stroke, s.
    pub reaction_s: [f64; 2],
    /// Duration of the person's minimum-jerk stroke, drawn per stroke, s.
    pub stroke_s: [f64; 2],
    /// Half the sideways travel of the person's hand, m.
    pub amplitude: f64,
    /// Per-stroke random offset of the stroke's end, m (each axis).
    pub jitter: f64,
    /// Our hand's sideways speed that counts as a stroke starting, m/s.
    pub onset_speed: f64,
}

impl Default for HumanConfig {
    fn default() -> Self {
        Self {
            distance: [1.8, 2.2],
            lateral: [-0.1, 0.1],
            height: [1.60, 1.85],
            reaction_s: [0.15, 0.40],
            stroke_s: [0.7, 1.2],
            amplitude: 0.12,
            jitter: 0.02,
            onset_speed: 0.03,
        }
    }
}

/// The person walking through the view (scene `mirror+human`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PasserConfig {
    /// x of the straight path (negative: behind the robot, seen in the mirror), m.
    pub path_x: f64,
    /// The path runs from y = −half_length to +half_length and back, m.
    pub half_length: f64,
    /// Walking speed, drawn per crossing, m/s.
    pub speed: [f64; 2],
    /// Wait out of view between crossings, s.
    pub pause_s: [f64; 2],
    pub height: [f64; 2],
}

impl Default for PasserConfig {
    fn default() -> Self {
        Self {
            path_x: -0.8,
            half_length: 2.4,
            speed: [1.0, 1.4],
            pause_s: [0.5, 3.0],
            height: [1.60, 1.90],
        }
    }
}

impl SceneConfig {
    /// The defaults of scene `scene`, seeded with `seed`.
    pub fn new(scene: SceneKind, seed: u64) -> Self {
        let mut camera = CameraConfig::default();
        if scene == SceneKind::Noise {
            camera.noise_sigma = 4.0;
            camera.flicker = 0.08;
        }
        let mut robot = RobotConfig::default();
        if scene == SceneKind::Human {
            // Looking a little up at the person's face and raised hand.
            robot.head = [0.0, 0.1];
        }
        Self {
            scene,
            seed,
            rates: Rates::default(),
            robot,
            wave: WaveConfig::default(),
            camera,
            room: RoomConfig::default(),
            mirror: MirrorConfig::default(),
            other: OtherRobotConfig::default(),
            human: HumanConfig::default(),
            passer: PasserConfig::default(),
        }
    }

    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let r = &self.rates;
        positive("rates.physics_hz", r.physics_hz)?;
        positive("rates.joint_state_hz", r.joint_state_hz)?;
        positive("rates.camera_hz", r.camera_hz)?;
        if r.joint_state_hz > r.physics_hz || r.camera_hz > r.physics_hz {
            return Err(err(
                "rates",
                "joint_state_hz and camera_hz must not exceed physics_hz",
            ));
        }
        let rb = &self.robot;
        finite("robot.torso", rb.torso)?;
        for q in rb.head.iter().chain(&rb.arm) {
            finite("robot.arm/head", *q)?;
        }
        non_negative("robot.encoder_noise", rb.encoder_noise)?;
        non_negative("robot.velocity_noise", rb.velocity_noise)?;
        positive("robot.command_timeout", rb.command_timeout)?;
        let w = &self.wave;
        for q in w.start.iter().chain(&w.left).chain(&w.right) {
            finite("wave keypoints", *q)?;
        }
        non_negative("wave.amplitude", w.amplitude)?;
        positive("wave.stroke_s", w.stroke_s)?;
        range("wave.pause_s", w.pause_s, 0.0)?;
        positive("wave.approach_speed", w.approach_speed)?;
        let c = &self.camera;
        non_negative("camera.noise_sigma", c.noise_sigma)?;
        if c.noise_sigma > 64.0 {
            return Err(err("camera.noise_sigma", "must be at most 64"));
        }
        non_negative("camera.flicker", c.flicker)?;
        if c.flicker > 0.5 {
            return Err(err("camera.flicker", "must be at most 0.5"));
        }
        non_negative("camera.flicker_hz", c.flicker_hz)?;
        non_negative("camera.drop_probability", c.drop_probability)?;
        if c.drop_probability > 1.0 {
            return Err(err("camera.drop_probability", "must be at most 1"));
        }
        if c.latency_frames > MAX_LATENCY_FRAMES {
            return Err(err(
                "camera.latency_frames",
                &format!("must be at most {MAX_LATENCY_FRAMES}"),
            ));
        }
        let rm = &self.room;
        for v in [rm.back, rm.front, rm.half_width, rm.height] {
            finite("room", v)?;
        }
        if rm.back > -0.6 || rm.front < 1.0 || rm.half_width < 0.6 || rm.height < 2.0 {
            return Err(err(
                "room",
                "must hold the robot: back <= -0.6, front >= 1, half_width >= 0.6, height >= 2",
            ));
        }
        let m = &self.mirror;
        range("mirror.distance", m.distance, 0.5)?;
        if m.distance[1] > rm.front - 0.1 {
            return Err(err(
                "mirror.distance",
                "must leave the mirror inside the room",
            ));
        }
        range("mirror.lateral", m.lateral, f64::NEG_INFINITY)?;
        range("mirror.yaw_deg", m.yaw_deg, -60.0)?;
        if m.yaw_deg[1] > 60.0 {
            return Err(err("mirror.yaw_deg", "must lie within ±60°"));
        }
        range("mirror.torso", m.torso, 0.0)?;
        if m.torso[1] > 0.35 {
            return Err(err("mirror.torso", "must lie within the lift's 0–0.35 m"));
        }
        range("mirror.head_pan_deg", m.head_pan_deg, -75.0)?;
        range("mirror.head_tilt_deg", m.head_tilt_deg, -60.0)?;
        if m.head_pan_deg[1] > 75.0 || m.head_tilt_deg[1] > 45.0 {
            return Err(err("mirror.head", "must lie within the head's limits"));
        }
        positive("mirror.width", m.width)?;
        positive("mirror.height", m.height)?;
        non_negative("mirror.bottom", m.bottom)?;
        non_negative("mirror.margin_px", m.margin_px)?;
        if m.max_attempts == 0 {
            return Err(err("mirror.max_attempts", "must be at least 1"));
        }
        let o = &self.other;
        range("other.distance", o.distance, 0.8)?;
        range("other.lateral", o.lateral, f64::NEG_INFINITY)?;
        range("other.yaw_deg", o.yaw_deg, -90.0)?;
        range("other.torso", o.torso, 0.0)?;
        if o.torso[1] > 0.35 {
            return Err(err("other.torso", "must lie within the lift's 0–0.35 m"));
        }
        non_negative("other.copy_delay_s", o.copy_delay_s)?;
        if o.copy_delay_s > MAX_COPY_DELAY_S {
            return Err(ConfigError {
                field: "other.copy_delay_s",
                reason: format!("must be at most {MAX_COPY_DELAY_S} s"),
            });
        }
        let h = &self.human;
        range("human.distance", h.distance, 0.6)?;
        range("human.lateral", h.lateral, f64::NEG_INFINITY)?;
        range("human.height", h.height, 1.0)?;
        if h.height[1] > 2.3 {
            return Err(err("human.height", "must be at most 2.3 m"));
        }
        range("human.reaction_s", h.reaction_s, 0.0)?;
        range("human.stroke_s", h.stroke_s, 0.05)?;
        non_negative("human.amplitude", h.amplitude)?;
        non_negative("human.jitter", h.jitter)?;
        positive("human.onset_speed", h.onset_speed)?;
        let p = &self.passer;
        finite("passer.path_x", p.path_x)?;
        positive("passer.half_length", p.half_length)?;
        range("passer.speed", p.speed, 0.1)?;
        range("passer.pause_s", p.pause_s, 0.0)?;
        range("passer.height", p.height, 1.0)?;
        if p.height[1] > 2.3 {
            return Err(err("passer.height", "must be at most 2.3 m"));
        }
        for (name, d) in [
            ("other.distance", o.distance[1]),
            ("human.distance", h.distance[1]),
        ] {
            if d > rm.front - 0.5 {
                return Err(err(name, "must leave the agent inside the room"));
            }
        }
        if p.path_x < rm.back + 0.4 || p.path_x > rm.front - 0.4 {
            return Err(err("passer.path_x", "must keep the path inside the room"));
        }
        Ok(())
    }
}

fn err(field: &'static str, reason: &str) -> ConfigError {
    ConfigError {
        field,
        reason: reason.to_string(),
    }
}

fn finite(field: &'static str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(err(field, "must be finite"))
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(field, "must be finite and positive"))
    }
}

fn non_negative(field: &'static str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(err(field, "must be finite and not negative"))
    }
}

/// A `[lo, hi]` range, finite, ordered, with `lo >= min`.
fn range(field: &'static str, [lo, hi]: [f64; 2], min: f64) -> Result<(), ConfigError> {
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(err(field, "must be finite"));
    }
    if lo > hi {
        return Err(err(field, "must be [lo, hi] with lo <= hi"));
    }
    if lo < min {
        return Err(ConfigError {
            field,
            reason: format!("must not go below {min}"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scene_default_is_valid_and_round_trips_as_json() {
        for kind in SceneKind::ALL {
            let c = SceneConfig::new(kind, 3);
            c.validate().unwrap();
            let json = serde_json::to_string(&c).unwrap();
            let back: SceneConfig = serde_json::from_str(&json).unwrap();
            assert_eq!(back, c);
            assert_eq!(kind.name().parse::<SceneKind>(), Ok(kind));
        }
        assert!(json_scene("\"mirror+human\"").is_ok());
        assert!("mirrors".parse::<SceneKind>().is_err());
    }

    fn json_scene(s: &str) -> Result<SceneKind, serde_json::Error> {
        serde_json::from_str(s)
    }

    #[test]
    fn partial_json_takes_defaults_and_unknown_fields_fail() {
        let c: SceneConfig =
            serde_json::from_str(r#"{"scene":"robot","seed":9,"camera":{"noise_sigma":0}}"#)
                .unwrap();
        assert_eq!(c.scene, SceneKind::Robot);
        assert_eq!(c.camera.noise_sigma, 0.0);
        assert_eq!(c.camera.encoding, Encoding::Rgb8);
        assert_eq!(c.wave, WaveConfig::default());
        assert!(serde_json::from_str::<SceneConfig>(r#"{"sceen":"robot"}"#).is_err());
    }

    #[test]
    fn bad_values_are_named() {
        let mut c = SceneConfig::default();
        c.mirror.distance = [1.4, 0.9];
        assert_eq!(c.validate().unwrap_err().field, "mirror.distance");
        let mut c = SceneConfig::default();
        c.rates.camera_hz = f64::NAN;
        assert_eq!(c.validate().unwrap_err().field, "rates.camera_hz");
        let mut c = SceneConfig::default();
        c.camera.noise_sigma = -1.0;
        assert_eq!(c.validate().unwrap_err().field, "camera.noise_sigma");
        let mut c = SceneConfig::default();
        c.passer.path_x = -10.0;
        assert_eq!(c.validate().unwrap_err().field, "passer.path_x");
    }
}
