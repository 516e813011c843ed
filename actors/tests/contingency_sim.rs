//! The contingency classifier trained on simulated data of the robot looking at its own arm
//! (Sec. 2.3.3; actors::contingency::data): trained on one seed, tested on another. Prints the
//! loss curve, held-out accuracy and AUC
//! (`cargo test -p selfother-actors --test contingency_sim -- --nocapture`).

use actors::contingency::data::{dataset, label, labelled, record, Kind};
use actors::contingency::metrics::{accuracy, auc};
use actors::contingency::{ContingencyConfig, ContingencyModel};

#[test]
fn separates_own_motion_from_the_negatives_on_a_held_out_run() {
    let train = dataset(1, 900).unwrap();
    let frames = record(2, 600).unwrap();
    let kinds = label(&frames, 2);
    let test = labelled(&kinds);
    let positives = test.iter().filter(|d| d.1).count();
    assert!(
        positives > 100,
        "the held-out run has {positives} contingent frames"
    );
    for use_mu in [false, true] {
        let cfg = ContingencyConfig {
            use_mu,
            ..ContingencyConfig::default()
        };
        let (model, report) = ContingencyModel::train(&train, &cfg).unwrap();
        let curve: Vec<String> = report
            .loss_per_epoch
            .iter()
            .step_by(10)
            .map(|l| format!("{l:.3}"))
            .collect();
        let scored: Vec<(f64, bool)> = test
            .iter()
            .map(|(f, y)| (model.probability(f), *y))
            .collect();
        let (acc, area) = (accuracy(&scored), auc(&scored));
        println!(
            "use_mu {use_mu}: train {} samples, held-out {} ({positives} contingent); BCE every 10 epochs {}; final {:.4}; held-out accuracy {acc:.3}, AUC {area:.4}",
            train.len(),
            test.len(),
            curve.join(" "),
            report.final_loss
        );
        for kind in Kind::ALL {
            let of_kind: Vec<(f64, bool)> = kinds
                .iter()
                .zip(&scored)
                .filter(|((_, k), _)| *k == kind)
                .map(|(_, s)| *s)
                .collect();
            let acc_k = accuracy(&of_kind);
            let mean_p = of_kind.iter().map(|s| s.0).sum::<f64>() / of_kind.len() as f64;
            println!(
                "  {kind:?}: {} samples, accuracy {acc_k:.3}, mean p(contingent) {mean_p:.3}",
                of_kind.len()
            );
            assert!(of_kind.len() >= 10 && acc_k > 0.8, "{kind:?}: {acc_k}");
        }
        assert!(acc > 0.9 && area > 0.95, "accuracy {acc} AUC {area}");
    }
}
