//! The camera's side of a run, apart from the world: an [`Exposure`] is what the world is at
//! the instant a frame is taken (the moving solids, where the hands are, the true arm
//! joints); the [`Imager`] turns it into the picture and its truth. The two meet only through
//! the exposure, so the imager can develop frame n on another thread while the world moves on
//! towards frame n+1 — and frame n is the same bytes either way: it depends on the exposure
//! and the frame number only.

use nalgebra::Isometry3;

use crate::camera::Intrinsics;
use crate::flow::FlowField;
use crate::image::Image;
use crate::mirror::Mirror;
use crate::render::Renderer;
use crate::scene::HandRef;
use crate::shape::Primitive;
use crate::truth::Truth;

/// The world at the instant frame `frame` is taken.
#[derive(Debug, Clone, Default)]
pub struct Exposure {
    /// The frame number (0, 1, …): its noise and flicker stream.
    pub frame: u64,
    /// Sim time, s.
    pub t: f64,
    /// Sim time, µs (its messages' `header.utime`).
    pub utime: i64,
    /// Lost on its way (`camera.drop_probability`): developed, but not to be published.
    pub dropped: bool,
    /// The moving solids, in the same order every frame (flow pairs solid k with solid k).
    pub dynamics: Vec<Primitive>,
    /// Where each agent's hand is, and which of `dynamics` draw it.
    pub hands: Vec<HandRef>,
    /// The arm's true joints (before encoder noise).
    pub true_position: [f64; 7],
    /// The camera's optical frame in the world.
    pub camera: Isometry3<f64>,
}

/// Renders exposures and fills their truth.
#[derive(Debug, Clone)]
pub struct Imager {
    renderer: Renderer,
    truth: Truth,
    intrinsics: Intrinsics,
    mirror: Option<Mirror>,
}

impl Imager {
    pub fn new(
        renderer: Renderer,
        truth: Truth,
        intrinsics: Intrinsics,
        mirror: Option<Mirror>,
    ) -> Self {
        Self {
            renderer,
            truth,
            intrinsics,
            mirror,
        }
    }

    /// Renders `e` and fills its truth; the frame is then [`Imager::image`].
    pub fn develop(&mut self, e: &Exposure) -> &Image {
        self.renderer.render(&e.dynamics, e.frame, e.t);
        self.truth.frame = e.frame;
        self.truth.utime = e.utime;
        self.truth.true_position = e.true_position;
        self.truth.locate(
            &e.hands,
            &self.renderer,
            &self.intrinsics,
            &e.camera,
            self.mirror.as_ref(),
        );
        self.renderer.image()
    }

    /// The last frame developed.
    pub fn image(&self) -> &Image {
        self.renderer.image()
    }

    /// The last frame developed, to be moved out and back (see [`Image::encode_lcm`]); the
    /// next [`Imager::develop`] overwrites it whatever it holds.
    pub fn image_mut(&mut self) -> &mut Image {
        self.renderer.image_mut()
    }

    /// The last frame's truth.
    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    /// The last frame's true optical flow (relative to the frame before it).
    pub fn flow(&self, out: &mut FlowField) {
        self.renderer.flow(out);
    }

    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }
}
