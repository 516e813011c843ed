//! A whole simulation run without any bus or clock: our robot's joint integrator, the scene
//! and its agents ([`World`]), and the camera ([`Imager`]). Time is the physics tick count;
//! [`World::step`] advances one tick and says whether a joint state and a camera frame are
//! due on it. The arm obeys [`World::command`] (bus commands) or follows the built-in wave
//! ([`World::wave_command`]). A frame is taken in two steps, [`World::expose`] then
//! [`Imager::develop`]; [`Sim::render`] does both, and [`Sim::into_parts`] hands out the two
//! halves for a caller that develops frame n while the world moves on.

use crate::camera::Intrinsics;
use crate::config::SceneConfig;
use crate::flow::FlowField;
use crate::image::Image;
use crate::imager::{Exposure, Imager};
use crate::kinematics::{forward, Frames};
use crate::motion::Wave;
use crate::render::Renderer;
use crate::rng::Rng;
use crate::robot::{CommandOutcome, JointReading, Robot, StepReport};
use crate::scene::{Scene, SceneError};
use crate::truth::Truth;

/// What became due on a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tick {
    /// The tick number after the step.
    pub tick: u64,
    pub joint_state: bool,
    pub camera: bool,
    pub robot: StepReport,
}

/// Everything of a run but the camera: our robot, the scene and its agents, the clock.
#[derive(Debug, Clone)]
pub struct World {
    config: SceneConfig,
    intrinsics: Intrinsics,
    scene: Scene,
    robot: Robot,
    wave: Wave,
    frames: Frames,
    tick: u64,
    frame: u64,
    /// Draws whether each frame taken is lost (`camera.drop_probability`).
    drops: Rng,
    dropped: bool,
}

/// One simulation run: the world and its camera. It derefs to the [`World`].
#[derive(Debug, Clone)]
pub struct Sim {
    world: World,
    imager: Imager,
}

/// Whether a clock of `hz` ticks between physics ticks `tick − 1` and `tick`.
fn due(tick: u64, hz: f64, physics_hz: f64) -> bool {
    if tick == 0 {
        return true;
    }
    let at = |n: u64| (n as f64 * hz / physics_hz + 1e-9).floor();
    at(tick) > at(tick - 1)
}

impl Sim {
    /// Builds the scene and draws its background.
    pub fn new(config: SceneConfig) -> Result<Self, SceneError> {
        let intrinsics = Intrinsics::default();
        let scene = Scene::build(&config, &intrinsics)?;
        let dt = 1.0 / config.rates.physics_hz;
        let robot = Robot::new(
            scene.ours,
            &config.robot,
            dt,
            Rng::stream(config.seed, "encoders"),
        );
        let wave = Wave::new(
            &config.wave,
            Rng::stream(config.seed, "wave"),
            robot.configuration().arm,
            0.0,
        );
        let frames = forward(robot.configuration());
        let renderer = Renderer::new(
            &intrinsics,
            frames.camera,
            scene.mirror,
            &scene.room,
            &scene.statics,
            &config.camera,
            config.seed,
        );
        let truth = Truth::new(config.scene.name(), config.seed, scene.mirror.as_ref());
        let imager = Imager::new(renderer, truth, intrinsics, scene.mirror);
        let drops = Rng::stream(config.seed, "camera-drop");
        let world = World {
            config,
            intrinsics,
            scene,
            robot,
            wave,
            frames,
            tick: 0,
            frame: 0,
            drops,
            dropped: false,
        };
        Ok(Self { world, imager })
    }

    /// The world and the camera apart: take frames with [`World::expose`] and develop them
    /// with [`Imager::develop`] (where and when the caller likes; the bytes are the same).
    pub fn into_parts(self) -> (World, Imager) {
        (self.world, self.imager)
    }

    /// Takes the next camera frame at the current time: renders it and fills its truth.
    pub fn render(&mut self) -> &Image {
        let exposure = self.world.expose();
        self.imager.develop(&exposure)
    }

    /// The last frame rendered.
    pub fn image(&self) -> &Image {
        self.imager.image()
    }

    /// The last frame's truth.
    pub fn truth(&self) -> &Truth {
        self.imager.truth()
    }

    /// The last frame's true optical flow (relative to the frame before it).
    pub fn flow(&self, out: &mut FlowField) {
        self.imager.flow(out);
    }

    pub fn renderer(&self) -> &Renderer {
        self.imager.renderer()
    }

    /// Runs the built-in wave until the next camera frame is due and renders it.
    pub fn next_wave_frame(&mut self) -> &Image {
        if self.frame > 0 {
            loop {
                self.wave_command();
                if self.step().camera {
                    break;
                }
            }
        }
        self.render()
    }
}

impl std::ops::Deref for Sim {
    type Target = World;

    fn deref(&self) -> &World {
        &self.world
    }
}

impl std::ops::DerefMut for Sim {
    fn deref_mut(&mut self) -> &mut World {
        &mut self.world
    }
}

impl World {
    pub fn config(&self) -> &SceneConfig {
        &self.config
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    /// Our robot's link frames now.
    pub fn frames(&self) -> &Frames {
        &self.frames
    }

    /// Physics ticks so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Sim time, s.
    pub fn time(&self) -> f64 {
        self.tick as f64 / self.config.rates.physics_hz
    }

    /// Sim time, µs (for message headers).
    pub fn utime(&self) -> i64 {
        (self.tick as f64 * 1e6 / self.config.rates.physics_hz).round() as i64
    }

    /// Commands the arm's joint velocities (rad/s, arm_1 … arm_7), e.g. from `ARM_VELOCITY_CMD`.
    pub fn command(&mut self, velocity: &[f64]) -> CommandOutcome {
        self.robot.command(velocity)
    }

    /// Commands the built-in wave's velocities for the coming tick.
    pub fn wave_command(&mut self) -> CommandOutcome {
        let v = self.wave.velocity(
            self.time(),
            self.robot.dt(),
            &self.robot.configuration().arm,
        );
        self.robot.command(&v)
    }

    /// The wave generator (its phase, its keypoints).
    pub fn wave(&self) -> &Wave {
        &self.wave
    }

    /// Advances one physics tick: our arm, then the other agents.
    pub fn step(&mut self) -> Tick {
        let t = self.time();
        let dt = self.robot.dt();
        let report = self.robot.step();
        self.frames = forward(self.robot.configuration());
        self.scene
            .step(t, dt, self.robot.configuration(), &self.frames);
        self.tick += 1;
        let r = &self.config.rates;
        Tick {
            tick: self.tick,
            joint_state: due(self.tick, r.joint_state_hz, r.physics_hz),
            camera: due(self.tick, r.camera_hz, r.physics_hz),
            robot: report,
        }
    }

    /// Whether tick 0 (the initial state) is a joint-state and a camera tick: always.
    pub fn initial_tick(&self) -> Tick {
        Tick {
            tick: self.tick,
            joint_state: true,
            camera: true,
            robot: StepReport::default(),
        }
    }

    /// What the encoders report now.
    pub fn read_joints(&mut self) -> JointReading {
        self.robot.read()
    }

    /// Takes the next camera frame at the current time: what the [`Imager`] needs to draw it.
    /// Whether the frame is lost on its way is drawn here, per frame from the seed.
    pub fn expose(&mut self) -> Exposure {
        let mut e = Exposure {
            frame: self.frame,
            t: self.time(),
            utime: self.utime(),
            true_position: self.robot.configuration().arm,
            camera: self.frames.camera,
            ..Exposure::default()
        };
        self.scene
            .dynamics(&self.frames, &mut e.dynamics, &mut e.hands);
        self.frame += 1;
        let p = self.config.camera.drop_probability;
        self.dropped = p > 0.0 && self.drops.chance(p);
        e.dropped = self.dropped;
        e
    }

    /// Whether the last frame taken is lost on its way (`camera.drop_probability`, drawn
    /// per frame from the seed): the camera took it — its truth is filled, the next frame's
    /// noise and flow are what they would be without the loss — but it is not to be
    /// published.
    pub fn frame_dropped(&self) -> bool {
        self.dropped
    }

    /// Frames taken so far.
    pub fn frames_rendered(&self) -> u64 {
        self.frame
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_divide_the_physics_ticks() {
        let joint: Vec<u64> = (1..=15).filter(|&t| due(t, 50.0, 150.0)).collect();
        assert_eq!(joint, [3, 6, 9, 12, 15]);
        let camera: Vec<u64> = (1..=15).filter(|&t| due(t, 30.0, 150.0)).collect();
        assert_eq!(camera, [5, 10, 15]);
        let odd: usize = (1..=1000).filter(|&t| due(t, 30.0, 100.0)).count();
        assert_eq!(odd, 300);
    }
}
