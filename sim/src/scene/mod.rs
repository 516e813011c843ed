//! Scenes: the room, the mirror if any, our robot's pose, and the other agents, all drawn from
//! the run's seed. A scene says what is static (drawn once into the background) and, each
//! frame, what moves — in a fixed order, so optical flow can pair solids between frames —
//! and where every hand is.

pub mod human;
pub mod mirror;
pub mod passer;
pub mod robot;
pub mod room;

use crate::camera::Intrinsics;
use crate::config::{SceneConfig, SceneKind};
use crate::kinematics::{Configuration, Frames};
use crate::mirror::Mirror;
use crate::model::tiago;
use crate::motion::Wave;
use crate::rng::Rng;
use crate::shape::Primitive;
use nalgebra::{Isometry3, Point3};
use std::ops::Range;

/// A scene that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    #[error(
        "no mirror placement in {attempts} draws keeps the arm visible; widen the mirror ranges"
    )]
    NoVisiblePlacement { attempts: u32 },
}

/// Who a hand belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Agent {
    /// Our robot.
    Ours,
    /// The other TIAGo, waving on its own.
    Robot,
    /// The other TIAGo copying our arm.
    Sync,
    /// A person (imitating, or walking by).
    Human,
}

impl Agent {
    /// The `hand_truth_t.agent` string of this agent's hand seen directly or in the mirror.
    pub fn name(self, in_mirror: bool) -> &'static str {
        match (self, in_mirror) {
            (Agent::Ours, false) => "self",
            (Agent::Ours, true) => "mirror",
            (Agent::Robot, _) => "robot",
            (Agent::Sync, _) => "sync",
            (Agent::Human, _) => "human",
        }
    }
}

/// A hand of this frame: whose, its truth point (world) and its solids' indices among the
/// frame's moving solids.
#[derive(Debug, Clone, PartialEq)]
pub struct HandRef {
    pub agent: Agent,
    pub point: Point3<f64>,
    pub primitives: Range<usize>,
}

#[derive(Debug, Clone)]
enum Other {
    Robot(robot::OtherRobot),
    Human(Box<human::Imitator>),
    Passer(passer::Passer),
}

/// A built scene.
#[derive(Debug, Clone)]
pub struct Scene {
    pub kind: SceneKind,
    pub seed: u64,
    pub mirror: Option<Mirror>,
    pub room: room::Room,
    /// Everything that never moves (our body, furniture, the mirror's frame, others' bodies).
    pub statics: Vec<Primitive>,
    /// Our robot's initial joints (torso and head stay there: only the arm is commanded).
    pub ours: Configuration,
    /// Draws the mirror placement took (0 without a mirror).
    pub attempts: u32,
    others: Vec<Other>,
}

impl Scene {
    /// Builds the scene of `cfg` for a camera with intrinsics `k`.
    pub fn build(cfg: &SceneConfig, k: &Intrinsics) -> Result<Self, SceneError> {
        cfg.validate()?;
        let mut rng = Rng::stream(cfg.seed, cfg.scene.name());
        let room = room::Room::new(&cfg.room, &mut Rng::stream(cfg.seed, "room"));
        let mut statics = Vec::new();
        if cfg.room.furniture {
            let ahead = matches!(cfg.scene, SceneKind::Static | SceneKind::Noise);
            room::furnish(
                &room,
                ahead,
                &mut Rng::stream(cfg.seed, "furniture"),
                &mut statics,
            );
        }
        let mut ours = Configuration {
            torso: cfg.robot.torso,
            arm: cfg.robot.arm,
            head: cfg.robot.head,
        };
        let mut mirror = None;
        let mut attempts = 0;
        if cfg.scene.has_mirror() {
            let wave = Wave::new(&cfg.wave, Rng::new(0), cfg.robot.arm, 0.0);
            let (left, right) = wave.ends();
            let poses = [cfg.robot.arm, wave.start(), left, right];
            let p = mirror::draw(&cfg.mirror, &poses, k, &mut rng).ok_or(
                SceneError::NoVisiblePlacement {
                    attempts: cfg.mirror.max_attempts,
                },
            )?;
            ours.torso = p.torso;
            ours.head = p.head;
            attempts = p.attempts;
            mirror::frame(&p.mirror, &mut statics);
            mirror = Some(p.mirror);
        }
        let dt = 1.0 / cfg.rates.physics_hz;
        let mut others = Vec::new();
        match cfg.scene {
            SceneKind::Robot | SceneKind::Sync => {
                let copy = cfg.scene == SceneKind::Sync;
                let r = robot::OtherRobot::new(&cfg.other, &cfg.wave, copy, dt, ours.arm, &mut rng);
                r.body(&mut statics);
                others.push(Other::Robot(r));
            }
            SceneKind::Human => {
                let h = human::Imitator::new(&cfg.human, &mut rng);
                h.body(&mut statics);
                others.push(Other::Human(Box::new(h)));
            }
            SceneKind::MirrorHuman => {
                others.push(Other::Passer(passer::Passer::new(&cfg.passer, &mut rng)));
            }
            SceneKind::Mirror | SceneKind::Static | SceneKind::Noise => {}
        }
        tiago::body(
            &crate::kinematics::forward(&ours),
            &Isometry3::identity(),
            true,
            &mut statics,
        );
        Ok(Self {
            kind: cfg.scene,
            seed: cfg.seed,
            mirror,
            room,
            statics,
            ours,
            attempts,
            others,
        })
    }

    /// Advances the other agents by one tick of `dt` that started at `t`; `ours` and
    /// `frames` are our robot after the tick.
    pub fn step(&mut self, t: f64, dt: f64, ours: &Configuration, frames: &Frames) {
        let hand = tiago::hand_point(frames, &Isometry3::identity());
        for other in &mut self.others {
            match other {
                Other::Robot(r) => r.step(t, &ours.arm),
                Other::Human(h) => h.step(t + dt, dt, &hand),
                Other::Passer(p) => p.step(t + dt, dt),
            }
        }
    }

    /// The moving solids of this frame (ours first) and the hands among them.
    pub fn dynamics(&self, ours: &Frames, out: &mut Vec<Primitive>, hands: &mut Vec<HandRef>) {
        out.clear();
        hands.clear();
        let place = Isometry3::identity();
        let primitives = tiago::arm(ours, &place, out);
        hands.push(HandRef {
            agent: Agent::Ours,
            point: tiago::hand_point(ours, &place),
            primitives,
        });
        for other in &self.others {
            match other {
                Other::Robot(r) => {
                    let (primitives, point) = r.arm(out);
                    let agent = match r.drive {
                        robot::Drive::Copy { .. } => Agent::Sync,
                        robot::Drive::Wave { .. } => Agent::Robot,
                    };
                    hands.push(HandRef {
                        agent,
                        point,
                        primitives,
                    });
                }
                Other::Human(h) => {
                    let (primitives, point) = h.waving_arm(out);
                    hands.push(HandRef {
                        agent: Agent::Human,
                        point,
                        primitives,
                    });
                }
                Other::Passer(p) => {
                    for (primitives, point) in p.solids(out) {
                        hands.push(HandRef {
                            agent: Agent::Human,
                            point,
                            primitives,
                        });
                    }
                }
            }
        }
    }
}
