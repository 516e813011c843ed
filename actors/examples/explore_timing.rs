// Exploration (not committed): per-frame our speed and seen motion, cross-correlation by lag.
use actors::contingency::ContingencyModel;
use actors::pipeline::{run_trial, TrialSpec};
use lcmtypes::selfother::{Contingency, JointState, SelfEvidence, VisualFeatures};
use lcmtypes::Message;
use sim::{SceneConfig, SceneKind};
use std::sync::{Arc, Mutex};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene: SceneKind = match args[1].as_str() {
        "mirror" => SceneKind::Mirror,
        "robot" => SceneKind::Robot,
        "human" => SceneKind::Human,
        "sync" => SceneKind::Sync,
        "static" => SceneKind::Static,
        "mh" => SceneKind::MirrorHuman,
        _ => panic!(),
    };
    let seed: u64 = args[2].parse().unwrap();
    let out = args[3].clone();
    let mut spec = TrialSpec::new(
        SceneConfig::new(scene, seed),
        seed * 1000 + 1,
        ContingencyModel::shipped().unwrap(),
    );
    spec.max_duration_s = 40.0;
    spec.tail_s = 8.0;
    let rows: Arc<Mutex<Vec<String>>> = Arc::default();
    let js: Arc<Mutex<Vec<(i64, f64)>>> = Arc::default();
    let (r2, j2) = (rows.clone(), js.clone());
    let tap: bus::BytesHandler = Box::new(move |ch, data| match &**ch {
        "JOINT_STATE" => {
            let m = JointState::decode(data).unwrap();
            let v: f64 = m.velocity.iter().take(7).map(|x| x * x).sum::<f64>().sqrt();
            j2.lock().unwrap().push((m.header.utime, v));
        }
        "VISUAL_FEATURES" => {
            let m = VisualFeatures::decode(data).unwrap();
            let j = j2.lock().unwrap();
            let u = j
                .iter()
                .rev()
                .find(|x| x.0 < m.header.utime)
                .map_or(0.0, |x| x.1);
            let bs = if m.detected {
                m.largest.mean_flow[0].hypot(m.largest.mean_flow[1])
            } else {
                0.0
            };
            let mf = m.mean_flow[0].hypot(m.mean_flow[1]) * m.moving_fraction;
            r2.lock().unwrap().push(format!(
                "{},{},{},{},{},{}",
                m.header.utime, u, bs, mf, m.moving_fraction, m.detected as u8
            ));
            if std::env::var("BLOBS").is_ok() && m.header.seq % 5 == 0 {
                eprintln!(
                    "f{} u {:.2} blobs {:?}",
                    m.header.seq,
                    u,
                    m.blobs
                        .iter()
                        .map(|b| (
                            (b.centroid[0] * 100.0).round() / 100.0,
                            (b.centroid[1] * 100.0).round() / 100.0,
                            (b.area * 1e4).round(),
                            (b.mean_flow[0].hypot(b.mean_flow[1]) * 10.0).round() / 10.0
                        ))
                        .collect::<Vec<_>>()
                );
            }
        }
        "CONTINGENCY" => {
            let m = Contingency::decode(data).unwrap();
            r2.lock().unwrap().push(format!(
                "C,{},{:.3},{:.3},{:.3},{:.3},{:.3},{}",
                m.header.utime,
                m.p_classifier,
                m.p_timing,
                m.best_lag_s,
                m.r_best,
                m.r_self,
                m.has_timing as u8
            ));
        }
        "SELF_EVIDENCE" => {
            let m = SelfEvidence::decode(data).unwrap();
            if m.verdict != 0 && m.header.seq % 30 == 0 {}
        }
        _ => {}
    });
    let o = run_trial(&spec, Some(tap)).unwrap();
    let ev = o.evidence.clone().unwrap();
    let rows_ = rows.lock().unwrap();
    let c: Vec<Vec<f64>> = rows_
        .iter()
        .filter(|r| r.starts_with("C,"))
        .map(|r| r[2..].split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let n = c.len() as f64;
    let timed: Vec<&Vec<f64>> = c.iter().filter(|r| r[6] > 0.5).collect();
    let frac = |f: &dyn Fn(&Vec<f64>) -> bool| {
        timed.iter().filter(|r| f(r)).count() as f64 / timed.len().max(1) as f64
    };
    let mut pt: Vec<f64> = timed.iter().map(|r| r[2]).collect();
    pt.sort_by(f64::total_cmp);
    let med = if pt.is_empty() { 0.0 } else { pt[pt.len() / 2] };
    let cont = c.iter().filter(|r| r[1] * r[2] > 0.5).count();
    eprintln!("{:?} seed {seed}: {:?} {:?} t={:.1} | frames {n} p_timing>0.5 {:.2} median {:.3} | p_cls*p_t>0.5 frames {} | samples {}", scene, o.verdict(), o.reason(), ev.time_to_decision_s, frac(&|r| r[2] > 0.5), med, cont, ev.samples_collected);
    drop(rows_);
    eprintln!(
        "  self_blob {} blobs {:?}",
        ev.self_blob,
        ev.blobs
            .iter()
            .map(|b| (
                b.id,
                (b.centroid[0] * 100.0).round() / 100.0,
                (b.centroid[1] * 100.0).round() / 100.0,
                b.samples,
                (b.p_self * 100.0).round() / 100.0,
                b.verdict
            ))
            .collect::<Vec<_>>()
    );
    let mut text = "utime,u,blob_speed,flow_energy,moving_fraction,detected\n".to_string();
    for r in rows.lock().unwrap().iter() {
        text.push_str(r);
        text.push('\n');
    }
    std::fs::write(out, text).unwrap();
}
