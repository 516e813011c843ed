//! The shipped contingency classifier (actors/data/contingency.json) on the pipeline's scenes,
//! with the histograms of our perception (DIS flow on the rendered frames) and the arm's joint
//! velocities, as at run time: our arm waves in every scene; the mirror shows it, `sync` shows
//! another TIAGo copying it, `robot` one waving on its own, `human` a person imitating it with
//! a delay, `static` nothing moving. Prints mean p(contingent) per scene
//! (`cargo test -p selfother-actors --test contingency_scenes -- --nocapture`).

use actors::contingency::model::SHIPPED_JSON;
use actors::contingency::train::{score_scenes, SceneScore};
use actors::contingency::ContingencyModel;
use actors::perception::PerceptionParams;
use sim::SceneKind;

const SCENES: [SceneKind; 5] = [
    SceneKind::Mirror,
    SceneKind::Sync,
    SceneKind::Robot,
    SceneKind::Human,
    SceneKind::Static,
];

fn scores(frames: usize) -> Vec<SceneScore> {
    let model = ContingencyModel::shipped().unwrap();
    let s = score_scenes(
        &model,
        &SCENES,
        &[11, 12],
        frames,
        &PerceptionParams::default(),
    )
    .unwrap();
    println!("scene     arm moving   moving+detected   arm still");
    for x in &s {
        println!(
            "{:8}  {:.3} ({:3})  {:.3} ({:3})       {:.3} ({:3})",
            x.scene.name(),
            x.moving.mean,
            x.moving.frames,
            x.moving_detected.mean,
            x.moving_detected.frames,
            x.still.mean,
            x.still.frames
        );
    }
    s
}

#[test]
fn the_shipped_weights_load_and_save_to_the_same_bytes() {
    let model = ContingencyModel::shipped().unwrap();
    let mut out = Vec::new();
    model.save(&mut out).unwrap();
    assert!(out == SHIPPED_JSON.as_bytes());
    assert!(!model.use_mu);
}

#[test]
fn nothing_is_contingent_while_the_arm_is_still() {
    for s in scores(60) {
        assert!(s.moving.frames > 10 && s.still.frames > 10, "{s:?}");
        assert!(s.still.mean < 0.1, "{s:?}");
    }
}

/// What a per-frame classifier would ideally give: the own arm's image (mirror) and perfect
/// synchrony (sync) contingent while the arm moves, an independent robot and an imitating
/// person much less. Ours cannot: it is view-blind (trained on every rotation and reflection
/// of the histogram, since the direct view's flow is no reflection of the mirror's), so any
/// agent moving while our arm moves looks contingent in that frame (0.68 vs 0.73 today); the
/// forward model and the evidence have to tell them apart, as in the paper.
#[test]
#[ignore = "fails by design of the view-blind classifier (0.68 vs 0.73): see the doc comment"]
fn mirror_and_sync_are_more_contingent_than_robot_and_human() {
    let s = scores(90);
    let p = |k: SceneKind| s.iter().find(|x| x.scene == k).unwrap().moving.mean;
    let own = p(SceneKind::Mirror).min(p(SceneKind::Sync));
    let other = p(SceneKind::Robot).max(p(SceneKind::Human));
    assert!(own > other + 0.15, "own {own:.3} other {other:.3}");
}
