//! The change gate (perception::change) on simulator frames: with the arm still, the flow DIS
//! finds on the room's repeating textures is vetoed — nothing is detected — while the moving
//! arm in the mirror still is.

use actors::perception::{Perception, PerceptionParams};
use sim::{SceneConfig, SceneKind, Sim};

/// (detections while the arm moves, detections while it is still) over 150 wave frames.
fn detections(change_threshold: f32) -> (usize, usize) {
    let mut sim = Sim::new(SceneConfig::new(SceneKind::Mirror, 11)).unwrap();
    let mut p = Perception::new(PerceptionParams {
        change_threshold,
        ..Default::default()
    })
    .unwrap();
    let (mut moving, mut still) = (0, 0);
    let mut previous_speed = 0.0;
    for _ in 0..150 {
        let img = sim.next_wave_frame().clone();
        let speed = sim
            .robot()
            .velocity()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let detected = p
            .push(&img.data, img.width, img.height, "rgb8")
            .unwrap()
            .is_some_and(|f| f.detected());
        // Still: no motion between this frame and the one before.
        let is_still = speed < 1e-3 && previous_speed < 1e-3;
        previous_speed = speed;
        if detected && is_still {
            still += 1;
        } else if detected && speed >= 0.05 {
            moving += 1;
        }
    }
    (moving, still)
}

#[test]
fn static_texture_is_vetoed_and_the_moving_arm_is_kept() {
    let (moving, still) = detections(PerceptionParams::default().change_threshold);
    assert_eq!(still, 0, "nothing detected while the arm is still");
    assert!(
        moving >= 30,
        "the mirrored arm is detected while it moves ({moving})"
    );
    let (_, still_ungated) = detections(0.0);
    assert!(
        still_ungated > 0,
        "without the gate DIS reports texture motion: the test sees it"
    );
}
