//! The compact frame on real streams: the demo's six performers and the real recordings in
//! ../shared/data, run through the pipeline, encoded as a binary client receives them, read back
//! within 0.5 mm and 0.1°, six bodies in at most 1 600 bytes.

use std::path::Path;

use bridge::pipeline::Pipeline;
use bridge::source::RawFrame;
use integration_tests::repo_root;
use shared::protocol::Message as _;
use shared::{ServerMsg, StageFrame};

/// Worst errors and sizes over a stream.
#[derive(Debug, Default)]
struct Worst {
    position_m: f32,
    rotation_deg: f32,
    bytes: usize,
    bodies_at_most_bytes: usize,
    postcard_bytes: usize,
    frames: usize,
}

fn check(raw: &[RawFrame]) -> Worst {
    let mut pipeline = Pipeline::new(Default::default(), Default::default(), Default::default());
    let mut worst = Worst::default();
    for (i, frame) in raw.iter().enumerate() {
        let sent = pipeline.process(frame, 1_781_000_000_000_000 + i as u64 * 33_333);
        let message = ServerMsg::Frame(sent.clone());
        let bytes = message.encode();
        let Ok(ServerMsg::Frame(got)) = ServerMsg::decode(&bytes) else {
            panic!("frame {i} does not decode");
        };
        assert_eq!(ServerMsg::Frame(got.clone()).encode(), bytes, "frame {i}");
        compare(&sent, &got, &mut worst);
        worst.bytes = worst.bytes.max(bytes.len());
        let bodies = sent.slots.iter().filter(|s| s.joints.is_some()).count();
        if bodies == 6 {
            worst.bodies_at_most_bytes = worst.bodies_at_most_bytes.max(bytes.len());
            worst.postcard_bytes = worst
                .postcard_bytes
                .max(postcard::to_allocvec(&message).map_or(0, |v| v.len()));
        }
        worst.frames += 1;
    }
    worst
}

fn compare(sent: &StageFrame, got: &StageFrame, worst: &mut Worst) {
    assert_eq!(sent.seq, got.seq);
    for (a, b) in sent.slots.iter().zip(&got.slots) {
        assert_eq!((a.state, a.tracking_id), (b.state, b.tracking_id));
        assert!((a.visibility - b.visibility).abs() <= 0.5 / 255.0 + 1e-6);
        for (ja, jb) in a.joints.iter().flatten().zip(b.joints.iter().flatten()) {
            assert_eq!(ja.state, jb.state);
            let error = (ja.position_m - jb.position_m).abs().max_element();
            worst.position_m = worst.position_m.max(error);
        }
        assert_eq!(a.pose.is_some(), b.pose.is_some());
        if let (Some(pa), Some(pb)) = (&a.pose, &b.pose) {
            let error = (pa.hips_position_m - pb.hips_position_m)
                .abs()
                .max_element();
            worst.position_m = worst.position_m.max(error);
            for (qa, qb) in pa.bone_rotations.iter().zip(&pb.bone_rotations) {
                let error = qa.normalize().angle_between(*qb).to_degrees();
                worst.rotation_deg = worst.rotation_deg.max(error);
                assert!(qa.dot(*qb) > 0.0, "a rotation changed hemisphere");
            }
        }
    }
}

fn assert_within_bounds(name: &str, worst: &Worst) {
    eprintln!("{name}: {worst:?}");
    assert!(worst.frames > 0, "{name}: no frames");
    assert!(
        worst.position_m <= 0.000_5 + 1e-6,
        "{name}: {} mm",
        worst.position_m * 1000.0
    );
    assert!(worst.rotation_deg <= 0.1, "{name}: {}°", worst.rotation_deg);
    assert!(worst.bytes <= 1_600, "{name}: {} bytes", worst.bytes);
}

#[test]
fn the_demo_and_its_six_performers_fit_and_stay_within_bounds() {
    let scene = bridge::source::demo::DemoScene::new(1);
    let raw: Vec<RawFrame> = (0..900).map(|i| scene.frame_at(i)).collect();
    assert_within_bounds("demo", &check(&raw));
    // The demo's crowd: six performers all the time.
    let worst = check(&scene.crowd_frames(900));
    assert_within_bounds("crowd", &worst);
    assert!(
        worst.bodies_at_most_bytes > 0,
        "the crowd never had six bodies"
    );
    assert!(
        worst.bodies_at_most_bytes * 2 < worst.postcard_bytes,
        "{worst:?}"
    );
}

#[test]
fn the_real_recordings_stay_within_bounds() {
    let data = repo_root().join("../shared/data/skeletons");
    let recordings = [
        "kinectron/recorded_skeleton.json",
        "msr-labanotation/Ges01_wavehand.csv",
        "msr-labanotation/Ges02_balancinghands.csv",
        "msr-labanotation/Ges03_drawlines.csv",
    ];
    for name in recordings {
        let path: &Path = &data.join(name);
        if !path.exists() {
            eprintln!("skipping: {} is not here", path.display());
            continue;
        }
        let raw =
            bridge::take::load_any(path).unwrap_or_else(|err| panic!("{}: {err}", path.display()));
        assert_within_bounds(name, &check(&raw));
    }
}
