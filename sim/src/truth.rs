//! What the simulator knows and the robot does not, once per camera frame — the fields of
//! `selfother.sim_truth_t` (lcmtypes/sim_truth.lcm). A hand is listed for each way it can be
//! seen (directly; in the mirror, if there is one) when it lies in front of the camera;
//! `visible` says whether its truth point falls inside the image on a pixel where the
//! renderer drew one of that hand's solids (so not occluded, and through the glass for a
//! reflection).

use crate::camera::Intrinsics;
use crate::mirror::Mirror;
use crate::render::{slot_of, Renderer, View};
use crate::scene::{Agent, HandRef};
use nalgebra::{Isometry3, Point3};
use serde::Serialize;

/// One hand as the camera sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HandTruth {
    /// "self", "mirror", "robot", "human" or "sync".
    pub agent: &'static str,
    /// Made by our own arm (directly or in the mirror).
    pub is_self: bool,
    pub visible: bool,
    /// Image position of the truth point (pixel centres at integer coordinates).
    pub pixel: [f64; 2],
    /// Along the optical axis, of the virtual image for a reflection, m.
    pub depth: f64,
}

/// One frame's truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Truth {
    pub scene: &'static str,
    pub seed: u64,
    pub frame: u64,
    /// Sim time of the frame, µs.
    pub utime: i64,
    pub mirror_present: bool,
    /// A point on the mirror plane (its centre), base_footprint, m.
    pub mirror_point: [f64; 3],
    /// Unit normal, towards the robot.
    pub mirror_normal: [f64; 3],
    pub hands: Vec<HandTruth>,
    /// The arm's true joints (before encoder noise).
    pub true_position: [f64; 7],
}

impl Truth {
    /// An empty record for `scene`.
    pub fn new(scene: &'static str, seed: u64, mirror: Option<&Mirror>) -> Self {
        Self {
            scene,
            seed,
            frame: 0,
            utime: 0,
            mirror_present: mirror.is_some(),
            mirror_point: mirror.map_or([0.0; 3], |m| m.centre.coords.into()),
            mirror_normal: mirror.map_or([0.0; 3], |m| m.normal.into_inner().into()),
            hands: Vec::new(),
            true_position: [0.0; 7],
        }
    }

    /// The first hand of `agent` ("self", "mirror", …).
    pub fn hand(&self, agent: &str) -> Option<&HandTruth> {
        self.hands.iter().find(|h| h.agent == agent)
    }

    /// Fills `hands` from this frame's hand references and the rendered id buffer.
    pub fn locate(
        &mut self,
        refs: &[HandRef],
        renderer: &Renderer,
        k: &Intrinsics,
        camera: &Isometry3<f64>,
        mirror: Option<&Mirror>,
    ) {
        self.hands.clear();
        let eye = Point3::from(camera.translation.vector);
        for r in refs {
            let reflected = mirror.map(|m| {
                let v = m.reflect_point(&r.point);
                (
                    View::Mirror,
                    v,
                    m.distance(&r.point) > 0.0 && m.sees(&eye, &v),
                )
            });
            for (view, point, through) in
                std::iter::once((View::Direct, r.point, true)).chain(reflected)
            {
                let Some(p) = k.project(camera, &point) else {
                    continue;
                };
                let (x, y) = (p.pixel.x.round() as i64, p.pixel.y.round() as i64);
                let drawn = slot_of(renderer.id_at(x, y))
                    .is_some_and(|(k, v)| v == view && r.primitives.contains(&k));
                self.hands.push(HandTruth {
                    agent: r.agent.name(view == View::Mirror),
                    is_self: r.agent == Agent::Ours,
                    visible: through && drawn,
                    pixel: [p.pixel.x, p.pixel.y],
                    depth: p.depth,
                });
            }
        }
    }

    /// The `SIM_TRUTH` message.
    pub fn to_lcm(&self, header: lcmtypes::selfother::Header) -> lcmtypes::selfother::SimTruth {
        lcmtypes::selfother::SimTruth {
            header,
            scene: self.scene.to_string(),
            seed: self.seed as i64,
            frame: self.frame as i64,
            mirror_present: self.mirror_present,
            mirror_point: self.mirror_point,
            mirror_normal: self.mirror_normal,
            num_hands: self.hands.len() as i32,
            hands: self
                .hands
                .iter()
                .map(|h| lcmtypes::selfother::HandTruth {
                    agent: h.agent.to_string(),
                    is_self: h.is_self,
                    visible: h.visible,
                    pixel: h.pixel,
                    depth: h.depth,
                })
                .collect(),
            num_joints: 7,
            true_position: self.true_position.to_vec(),
        }
    }
}
