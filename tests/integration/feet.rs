//! Feet on the floor, per model: every model in ../shared/data/avatars and the default
//! mannequin posed on the CPU as the GPU skins it, from the pipeline's frames of the demo (whose
//! floor is known) and the real Kinectron take; while a performer's foot is planted (the sensor's
//! foot joint low and still), the model's foot — the skinned vertices that follow its foot and
//! toes — should touch the floor and stay where it is. Figures: the height of the lowest foot
//! vertex above the floor, how fast the foot's vertices move frame to frame (jitter and slide),
//! and how far they drift over a plant (the skate), for the placement by the hips alone
//! (sessions 1–8), on the floor, and on the floor with the foot lock (the stage's now).

use std::path::Path;

use glam::Vec3;
use integration_tests::{AVATAR_FILES, repo_root};
use shared::avatar::feet::{
    FootLock, PLANTED_BELOW_M, PLANTED_SLOWER_M_S, PlantDetector, sole_height_m,
};
use shared::avatar::mannequin::{SLOT_COLORS, mannequin_glb};
use shared::avatar::model::AvatarModel;
use shared::avatar::retarget::performer_leg_m;
use shared::{JointId, StageFrame};

#[derive(Clone, Copy, Debug, Default)]
struct FeetFigures {
    planted_frames: u32,
    /// Mean and 95th percentile |height| of the planted foot's lowest vertex, metres.
    mean_height_m: f64,
    p95_height_m: f64,
    /// Mean frame-to-frame horizontal speed of the planted foot's vertices (jitter and drift),
    /// m/s.
    mean_speed_m_s: f64,
    /// How far a planted foot's vertices moved from where it was planted to where it lifted,
    /// over all plants of at least half a second, per second planted: the skate, m/s.
    drift_m_s: f64,
}

/// How a model is placed: by its hips alone (sessions 1–8), or with its lowest foot where the
/// performer's soles are (the stage's placement now).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Placement {
    Hips,
    OnFloor,
    /// On the floor, and a planted foot held where it was planted (the stage's now).
    Locked,
}

fn measure(model: &AvatarModel, frames: &[StageFrame], placement: Placement) -> FeetFigures {
    let (mut heights, mut slides) = (Vec::new(), Vec::new());
    let (mut drift_m, mut planted_s) = (0.0f64, 0.0f64);
    // Per slot and foot: the last frame's planted foot (tracking id, time, vertex centroid),
    // and where and when this plant began.
    let mut last: Vec<[Option<(u64, u64, Vec3)>; 2]> = vec![[None; 2]; shared::SLOT_COUNT];
    let mut began: Vec<[Option<(u64, Vec3)>; 2]> = vec![[None; 2]; shared::SLOT_COUNT];
    let mut end_plant = |began: &mut Option<(u64, Vec3)>, last: Option<(u64, u64, Vec3)>| {
        if let (Some((t0, p0)), Some((_, t1, p1))) = (began.take(), last) {
            let seconds = (t1.saturating_sub(t0)) as f64 * 1e-6;
            if seconds >= 0.5 {
                drift_m += f64::from(p0.with_y(0.0).distance(p1.with_y(0.0)));
                planted_s += seconds;
            }
        }
    };
    let mut previous_joint: Vec<[Option<(u64, u64, Vec3)>; 2]> =
        vec![[None; 2]; shared::SLOT_COUNT];
    // The stage's per-slot state: its plant detector and foot lock, for one performer.
    let mut locks: Vec<(Option<u64>, PlantDetector, FootLock)> =
        vec![(None, PlantDetector::default(), FootLock::default()); shared::SLOT_COUNT];
    for frame in frames {
        for (s, slot) in frame.slots.iter().enumerate() {
            let (Some(pose), Some(joints), Some(id)) = (slot.pose, slot.joints, slot.tracking_id)
            else {
                for k in 0..2 {
                    end_plant(&mut began[s][k], last[s][k]);
                }
                last[s] = [None; 2];
                previous_joint[s] = [None; 2];
                continue;
            };
            let t = frame.sensor_time_micros;
            let lock = &mut locks[s];
            if lock.0 != Some(id) {
                *lock = (Some(id), PlantDetector::default(), FootLock::default());
            }
            let planted_now = lock.1.update(t, &joints);
            let leg_m = performer_leg_m(&joints);
            let sole_m = sole_height_m(&joints);
            let palettes = match placement {
                Placement::Hips => model.palettes(&pose, leg_m),
                Placement::OnFloor => model.palettes_on_floor(&pose, leg_m, sole_m),
                Placement::Locked => {
                    model.palettes_placed(&pose, leg_m, sole_m, Some((&mut lock.2, t, planted_now)))
                }
            };
            for (k, joint) in [JointId::FootLeft, JointId::FootRight]
                .into_iter()
                .enumerate()
            {
                let at = joints[joint.index()].position_m;
                let speed = previous_joint[s][k]
                    .filter(|(pid, pt, _)| *pid == id && t > *pt)
                    .map(|(_, pt, p)| {
                        p.with_y(0.0).distance(at.with_y(0.0)) / ((t - pt) as f32 * 1e-6)
                    });
                previous_joint[s][k] = Some((id, t, at));
                let planted =
                    at.y < PLANTED_BELOW_M && speed.is_some_and(|v| v < PLANTED_SLOWER_M_S);
                if !planted {
                    end_plant(&mut began[s][k], last[s][k]);
                    last[s][k] = None;
                    continue;
                }
                let points = model.feet.posed(k, &model.meshes, &palettes);
                let lowest = points.iter().map(|p| p.y).fold(f32::MAX, f32::min);
                let centroid = points.iter().copied().sum::<Vec3>() / points.len() as f32;
                heights.push(f64::from(lowest.abs()));
                match last[s][k] {
                    Some((pid, pt, p)) if pid == id => {
                        let dt = (t - pt) as f32 * 1e-6;
                        slides.push(f64::from(p.with_y(0.0).distance(centroid.with_y(0.0)) / dt));
                    }
                    _ => {
                        end_plant(&mut began[s][k], last[s][k]);
                        began[s][k] = Some((t, centroid));
                    }
                }
                last[s][k] = Some((id, t, centroid));
            }
        }
    }
    for s in 0..shared::SLOT_COUNT {
        for k in 0..2 {
            end_plant(&mut began[s][k], last[s][k]);
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let mut sorted = heights.clone();
    sorted.sort_by(f64::total_cmp);
    FeetFigures {
        planted_frames: heights.len() as u32,
        mean_height_m: mean(&heights),
        p95_height_m: sorted.get(sorted.len() * 95 / 100).copied().unwrap_or(0.0),
        mean_speed_m_s: mean(&slides),
        drift_m_s: drift_m / planted_s.max(1e-6),
    }
}

fn models() -> anyhow::Result<Vec<(String, AvatarModel)>> {
    let mut out = vec![(
        "default mannequin".to_owned(),
        AvatarModel::load(&mannequin_glb(SLOT_COLORS[0]), &|_| None)?,
    )];
    let data = repo_root().join("../shared/data/avatars");
    for name in AVATAR_FILES {
        let path: &Path = &data.join(name);
        let Ok(bytes) = std::fs::read(path) else {
            eprintln!("skipping {}: not here", path.display());
            continue;
        };
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let model = AvatarModel::load(&bytes, &|uri: &str| std::fs::read(dir.join(uri)).ok())
            .map_err(|err| anyhow::anyhow!("{name}: {err}"))?;
        out.push((name.to_owned(), model));
    }
    Ok(out)
}

#[test]
fn planted_feet_of_every_model_touch_the_floor_and_stay() -> anyhow::Result<()> {
    let scene = bridge::source::demo::DemoScene::new(1);
    let mut pipeline = bridge::pipeline::Pipeline::default();
    // One loop, every third frame skinned for speed (the planted test needs consecutive frames,
    // so whole stretches are kept: frames 0–599).
    let demo: Vec<StageFrame> = (0..600)
        .map(|i| pipeline.process(&scene.frame_at(i), 0))
        .collect();
    let kinectron = repo_root().join("../shared/data/skeletons/kinectron/recorded_skeleton.json");
    let real: Option<Vec<StageFrame>> = kinectron.exists().then(|| {
        let raw = bridge::take::load_any(&kinectron).expect("the Kinectron take reads");
        let mut pipeline = bridge::pipeline::Pipeline::default();
        raw.iter().map(|f| pipeline.process(f, 0)).collect()
    });
    for (name, model) in models()? {
        if !model.feet.found() {
            eprintln!("{name}: no foot bones, stands by its hips");
            continue;
        }
        for (recording, frames) in [("demo", Some(&demo)), ("Kinectron", real.as_ref())] {
            let Some(frames) = frames else {
                continue;
            };
            let before = measure(&model, frames, Placement::Hips);
            let floor = measure(&model, frames, Placement::OnFloor);
            let after = measure(&model, frames, Placement::Locked);
            eprintln!(
                "  on the floor without the lock: {:.1} cm, drift {:.1} cm/s",
                floor.mean_height_m * 100.0,
                floor.drift_m_s * 100.0
            );
            eprintln!(
                "{name} | {recording} | {} | {:.1} / {:.1} cm | {:.1} / {:.1} cm | {:.1} / {:.1} cm/s | {:.2} / {:.2} cm/s",
                after.planted_frames,
                before.mean_height_m * 100.0,
                after.mean_height_m * 100.0,
                before.p95_height_m * 100.0,
                after.p95_height_m * 100.0,
                before.mean_speed_m_s * 100.0,
                after.mean_speed_m_s * 100.0,
                before.drift_m_s * 100.0,
                after.drift_m_s * 100.0,
            );
            assert!(after.planted_frames > 50, "{name} {recording}: {after:?}");
            assert!(
                after.mean_height_m < 0.02,
                "{name} {recording}: a planted foot {:.1} cm off the floor on average",
                after.mean_height_m * 100.0
            );
            // The lock holds the foot planted first, the pipeline the performer's planted
            // joints; the other of two planted feet can still slip a little where the model's
            // legs are not the performer's (RobotExpressive: 0.99 cm/s).
            assert!(
                after.drift_m_s < 0.010,
                "{name} {recording}: planted feet skate {:.1} cm/s",
                after.drift_m_s * 100.0
            );
            assert!(after.drift_m_s < before.drift_m_s, "{name} {recording}");
        }
    }
    Ok(())
}
