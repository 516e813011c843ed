//! The contingency classifier trained on simulated data of the robot looking at its own arm and
//! away from it, through our perception (Sec. 2.3.3; actors::contingency::{data, train}):
//! regenerating is deterministic, and the held-out recordings (other seeds) are separated.
//! `cargo test -p selfother-actors --test contingency_sim -- --nocapture` prints the numbers;
//! `-- --ignored` also regenerates the shipped weights in full and compares them byte for byte.

use actors::contingency::data::Kind;
use actors::contingency::model::SHIPPED_JSON;
use actors::contingency::train::{train_shipped, TrainingSetup};
use actors::contingency::ContingencyModel;

fn bytes(model: &ContingencyModel) -> Vec<u8> {
    let mut out = Vec::new();
    model.save(&mut out).unwrap();
    out
}

#[test]
fn a_small_setup_regenerates_byte_for_byte_and_separates_the_held_out_kinds() {
    let setup = TrainingSetup {
        own_frames: 90,
        away_frames: 30,
        held_out_fraction: 1.0,
        ..TrainingSetup::default()
    };
    let (model, report) = train_shipped(&setup, &mut |_| {}).unwrap();
    let again = setup.train(&mut |_| {}).unwrap().model;
    assert_eq!(bytes(&model), bytes(&again), "same seed, same weights");

    let h = &report.held_out;
    println!(
        "train {:?} ({} augmented); final BCE {:.4}; held-out accuracy {:.3}, AUC {:.4}",
        report.train_counts, report.augmented, report.loss.final_loss, h.accuracy, h.auc
    );
    for k in &h.per_kind {
        println!("  {k:?}");
    }
    let own = report
        .train_counts
        .iter()
        .find(|c| c.0 == Kind::Own)
        .unwrap()
        .1;
    assert!(own > 40, "{own} contingent training frames");
    assert!(h.auc > 0.85 && h.accuracy > 0.8, "{h:?}");
    for k in &h.per_kind {
        let wanted = match k.kind {
            Kind::Own => k.mean_p > 0.5,
            // The arm still, or nothing seen moving, or noise: a few hundred frames suffice.
            Kind::Still
            | Kind::MovingWithoutMotion
            | Kind::StillWithMotion
            | Kind::NoiseHistogram => k.mean_p < 0.4,
            _ => true,
        };
        assert!(wanted, "{k:?}");
    }
    assert!(report.loss.loss_per_epoch[0] > 2.0 * report.loss.final_loss);
}

/// About half a minute at opt-level 2: the full default setup.
#[test]
#[ignore = "regenerates the shipped weights in full (~30 s)"]
fn the_default_setup_regenerates_the_shipped_file() {
    let model = TrainingSetup::default().train(&mut |_| {}).unwrap().model;
    assert!(
        bytes(&model) == SHIPPED_JSON.as_bytes(),
        "actors/data/contingency.json is stale: run `selfother train-contingency`"
    );
}
