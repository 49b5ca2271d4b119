//! Unit tests of the recorder.

use super::*;
use crate::model::state::body_to_world;
use nalgebra::UnitQuaternion;

#[test]
fn quaternion_matches_body_to_world() {
    let (phi, theta, psi) = (0.3, -0.2, 1.1);
    let q = UnitQuaternion::from_euler_angles(phi, theta, psi);
    let r = body_to_world(phi, theta, psi);
    assert!((q.to_rotation_matrix().matrix() - r).abs().max() < 1e-12);
}

#[test]
fn records_episodes_to_a_file() {
    use crate::model::{QuadParams, State, Thrust};
    use nalgebra::Vector3;
    let dir = std::env::temp_dir().join(format!("rotorgym-rerun-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("unit.rrd");
    let params = QuadParams::default();
    let reference: Vec<Vector3<f64>> = (0..50)
        .map(|k| Vector3::new(0.01 * k as f64, 0.0, -1.0))
        .collect();
    let mut rec = RerunRecorder::to_file(&path).unwrap();
    for episode in 0..2u64 {
        rec.begin(&EpisodeMeta {
            scenario: "unit",
            controller: "none",
            seed: episode,
            params: &params,
            reference_path: &reference,
        });
        let state = State::zeros();
        let thrust = Thrust::from_element(params.hover_thrust());
        for k in 0..45u64 {
            rec.record(&Frame {
                step: k,
                t: k as f64 * params.dt,
                state: &state,
                reference: &reference[k as usize],
                thrust: &thrust,
                reward: 1.0,
                solve_time: (episode == 0).then_some(1e-4),
            });
        }
        rec.finish().unwrap();
    }
    assert_eq!(rec.episodes(), 2);
    drop(rec);
    let size = std::fs::metadata(&path).unwrap().len();
    assert!(size > 1000, "{size} bytes");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unwritable_path_is_an_error() {
    let err = RerunRecorder::to_file("/nonexistent-dir/x/y.rrd")
        .err()
        .unwrap();
    assert!(matches!(err, Error::Recording(_)), "{err}");
}

#[test]
fn viewer_urls() {
    assert_eq!(
        viewer_url("127.0.0.1:9876"),
        "rerun+http://127.0.0.1:9876/proxy"
    );
    assert_eq!(
        viewer_url("rerun+http://host:1/proxy"),
        "rerun+http://host:1/proxy"
    );
    assert!(RerunRecorder::connect("not a url at all").is_err());
}
