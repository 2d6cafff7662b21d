//! The nodes' newest frames made into one frame for the pipeline: each view's bodies moved to
//! one common moment (from its last two frames, on the bridge's clock), levelled by its own
//! floor, put on the stage by its place, associated and fused ([`super::fuse`]), and given
//! fused tracking ids that hold while any of a person's views keeps its own. Pure.
//!
//! The frame comes out as a single sensor's would, from a virtual sensor
//! [`VIRTUAL_HEIGHT_M`] above the reference node's floor looking upstage, so the pipeline and
//! the operator's calibration (turn, shift, mirror) treat it as they treat one Kinect.

use std::collections::{BTreeMap, HashMap};

use glam::{Quat, Vec3, Vec4};
use shared::{Hand, JointId, TrackingState};

use super::fuse::{self, FusedBody, ViewBody, ViewJoint};
use super::walk::StageFromNode;
use crate::calibrate::{Calibration, StageFromSensor};
use crate::source::{MAX_BODIES, RawBody, RawFrame, RawJoint};

/// How far a body is carried forward from its newest frame to the common moment, at most,
/// microseconds (a frame and a half at 30 Hz; a view further behind is not used).
pub const MAX_CARRY_MICROS: i64 = 50_000;
/// A view whose newest frame is this much older than the common moment is left out (a frozen
/// or lost node paints no ghosts), microseconds.
pub const STALE_MICROS: i64 = 120_000;
/// The height of the virtual sensor the fused frame is given from, metres: the same as the
/// calibration's default sensor height, so the frame stands on the floor with or without the
/// floor plane.
pub const VIRTUAL_HEIGHT_M: f32 = 1.0;

/// One node's view at this moment.
#[derive(Clone, Debug)]
pub struct NodeView<'a> {
    /// The node's name.
    pub name: &'a str,
    /// Where it stands: its levelled view on the stage (the reference: no turn, no shift).
    pub stage_from_node: StageFromNode,
    /// Its newest frame and when it was taken, on the bridge's clock.
    pub newest: (&'a RawFrame, i64),
    /// The frame before, for carrying bodies forward.
    pub previous: Option<(&'a RawFrame, i64)>,
}

/// The fusion's memory from moment to moment: fused ids, and how far each node's bodies lie
/// from the others'.
#[derive(Clone, Debug, Default)]
pub struct Fuser {
    /// (node, its tracking id) → the fused id it had last moment.
    ids: HashMap<(String, u64), u64>,
    next_id: u64,
    /// Per node: how far its tracked joints lie from the fused ones, smoothed, metres.
    disagreement_m: BTreeMap<String, f32>,
}

/// How fast the disagreement follows, per moment where the node shares a person (about 3 s
/// at 30 Hz).
const DISAGREEMENT_FOLLOW: f32 = 0.01;

/// A fused id, distinct from any sensor's (a Kinect's are large 64-bit numbers).
const FUSED_ID_BASE: u64 = 1 << 48;

impl Fuser {
    /// A new fusion.
    pub fn new() -> Self {
        Self::default()
    }

    /// Per node: how far its tracked joints lie from where the views agree, over the last
    /// seconds, metres; only nodes that shared a person lately.
    pub fn disagreement_m(&self) -> &BTreeMap<String, f32> {
        &self.disagreement_m
    }

    /// Forgets a node's disagreement (it was placed anew: the old one says nothing of it).
    pub fn forget(&mut self, node: &str) {
        self.disagreement_m.remove(node);
    }

    /// The views at `at_micros` (bridge clock) fused into one frame; `None` when no view is
    /// recent enough.
    pub fn fuse(&mut self, at_micros: i64, views: &[NodeView<'_>]) -> Option<RawFrame> {
        let mut bodies: Vec<ViewBody> = Vec::new();
        // For each view body: (view, its raw body carried forward, its levelling).
        let mut origins: Vec<(usize, RawBody, StageFromSensor)> = Vec::new();
        let mut views_used = 0;
        for (v, view) in views.iter().enumerate() {
            let (newest, newest_at) = view.newest;
            if at_micros - newest_at > STALE_MICROS {
                continue;
            }
            views_used += 1;
            let levelled = StageFromSensor::new(newest.floor_plane, &Calibration::default());
            let carry_micros = (at_micros - newest_at).clamp(0, MAX_CARRY_MICROS);
            let sensor_m = view
                .stage_from_node
                .transform_point(levelled.transform_point(Vec3::ZERO));
            for body in &newest.bodies {
                let carried = carry_forward(body, view.previous, newest_at, carry_micros);
                let joints = JointId::ALL.map(|joint| {
                    let raw = carried.joints[joint.index()];
                    ViewJoint {
                        position_m: view
                            .stage_from_node
                            .transform_point(levelled.transform_point(raw.position_m)),
                        state: raw.state,
                        distance_m: raw.position_m.length(),
                    }
                });
                bodies.push(ViewBody {
                    view: v,
                    sensor_m,
                    joints,
                });
                origins.push((v, carried, levelled));
            }
        }
        let people = fuse::associate(&bodies);
        let mut fused: Vec<(FusedBody, u64)> = Vec::new();
        let mut ids = HashMap::new();
        let mut claimed = Vec::new();
        for members in &people {
            let body = fuse::fuse(&bodies, members);
            // The id: the lowest one a member's view had for this person last moment, that no
            // other person took this moment.
            let keys: Vec<(String, u64)> = members
                .iter()
                .map(|&i| {
                    let (v, raw, _) = &origins[i];
                    (views[*v].name.to_owned(), raw.tracking_id)
                })
                .collect();
            let id = keys
                .iter()
                .filter_map(|key| self.ids.get(key).copied())
                .filter(|id| !claimed.contains(id))
                .min()
                .unwrap_or_else(|| {
                    self.next_id += 1;
                    FUSED_ID_BASE + self.next_id
                });
            claimed.push(id);
            for key in keys {
                ids.insert(key, id);
            }
            if members.len() > 1 {
                self.note_disagreement(&bodies, &body, members, views);
            }
            fused.push((body, id));
        }
        self.ids = ids;
        // The nearest people first, as a sensor gives at most six.
        fused.sort_by(|a, b| {
            let z = |f: &FusedBody| f.joints[JointId::SpineBase.index()].0.z;
            z(&b.0).total_cmp(&z(&a.0))
        });
        fused.truncate(MAX_BODIES);
        let bodies_out = fused
            .iter()
            .map(|(body, id)| raw_body(body, *id, &bodies, &origins, views))
            .collect();
        (views_used > 0).then(|| RawFrame {
            sensor_time_micros: u64::try_from(at_micros).unwrap_or(0),
            bodies: bodies_out,
            floor_plane: Some(VIRTUAL_FLOOR_PLANE),
        })
    }

    fn note_disagreement(
        &mut self,
        bodies: &[ViewBody],
        body: &FusedBody,
        members: &[usize],
        views: &[NodeView<'_>],
    ) {
        for &i in members {
            let mirrored = body.mirrored.contains(&i);
            let mut sum = 0.0;
            let mut count = 0;
            for joint in JointId::ALL {
                let mine = &bodies[i].joints[joint.index()];
                let fused_at = if mirrored { joint.mirrored() } else { joint };
                let (at, state) = body.joints[fused_at.index()];
                if mine.state == TrackingState::Tracked && state == TrackingState::Tracked {
                    sum += mine.position_m.distance(at);
                    count += 1;
                }
            }
            if count < 8 {
                continue;
            }
            let sample = sum / count as f32;
            let name = views[bodies[i].view].name;
            let smoothed = self.disagreement_m.entry(name.to_owned()).or_insert(sample);
            *smoothed += (sample - *smoothed) * DISAGREEMENT_FOLLOW;
        }
    }
}

/// `body` carried `carry_micros` forward from its frame at `newest_at`, at the speed it had
/// since the previous frame (when that frame has it, a few milliseconds to a tenth of a
/// second before).
fn carry_forward(
    body: &RawBody,
    previous: Option<(&RawFrame, i64)>,
    newest_at: i64,
    carry_micros: i64,
) -> RawBody {
    let mut carried = body.clone();
    let Some((before, before_at)) = previous else {
        return carried;
    };
    let apart = newest_at - before_at;
    if carry_micros == 0 || !(5_000..=100_000).contains(&apart) {
        return carried;
    }
    let Some(old) = before
        .bodies
        .iter()
        .find(|b| b.tracking_id == body.tracking_id)
    else {
        return carried;
    };
    let ratio = carry_micros as f32 / apart as f32;
    for (joint, old_joint) in carried.joints.iter_mut().zip(&old.joints) {
        joint.position_m += (joint.position_m - old_joint.position_m) * ratio;
    }
    carried
}

/// The virtual sensor's floor plane, as the fused frame gives it.
pub const VIRTUAL_FLOOR_PLANE: Vec4 = Vec4::new(0.0, 1.0, 0.0, VIRTUAL_HEIGHT_M);

/// A point of the fused space (the reference node's levelled view) as the virtual sensor
/// reports it.
fn virtual_sensor_from_fused(at: Vec3) -> Vec3 {
    virtual_sensor_turn() * (at - Vec3::Y * VIRTUAL_HEIGHT_M)
}

/// The turn from the fused space to the virtual sensor's.
fn virtual_sensor_turn() -> Quat {
    StageFromSensor::new(Some(VIRTUAL_FLOOR_PLANE), &Calibration::default())
        .rotation()
        .inverse()
}

/// Where a node's sensor stands on the stage and which way it looks along the floor: the
/// sensor's own origin and a point ahead of it taken the whole way its bodies go (levelled by
/// `floor_plane`, placed by `stage_from_node`, given by the virtual sensor, and put on the stage
/// by the operator's `calibration`, as the pipeline does).
pub fn node_on_stage(
    stage_from_node: &StageFromNode,
    floor_plane: Option<Vec4>,
    calibration: &Calibration,
) -> shared::nodes::NodeOnStage {
    let levelled = StageFromSensor::new(floor_plane, &Calibration::default());
    let stage = StageFromSensor::new(Some(VIRTUAL_FLOOR_PLANE), calibration);
    let on_stage = |sensor_m: Vec3| {
        let fused = stage_from_node.transform_point(levelled.transform_point(sensor_m));
        let at = stage.transform_point(virtual_sensor_from_fused(fused));
        glam::Vec2::new(at.x, at.z)
    };
    let position = on_stage(Vec3::ZERO);
    let facing = (on_stage(Vec3::Z) - position)
        .try_normalize()
        .unwrap_or(glam::Vec2::new(0.0, -1.0));
    shared::nodes::NodeOnStage {
        position_m: position.to_array(),
        facing: facing.to_array(),
    }
}

/// A fused person as a sensor would report them from the virtual sensor: joints, the hands and
/// face of the view that sees them best.
fn raw_body(
    body: &FusedBody,
    id: u64,
    bodies: &[ViewBody],
    origins: &[(usize, RawBody, StageFromSensor)],
    views: &[NodeView<'_>],
) -> RawBody {
    let joints = body.joints.map(|(at, state)| RawJoint {
        position_m: virtual_sensor_from_fused(at),
        orientation: None,
        state,
    });
    // The member nearest its own sensor, seen from the front, gives hands and face.
    let best = body
        .members
        .iter()
        .copied()
        .filter(|i| !body.mirrored.contains(i))
        .min_by(|&a, &b| {
            let d = |i: usize| bodies[i].joints[JointId::Head.index()].distance_m;
            d(a).total_cmp(&d(b))
        });
    let (hands, face) = match best {
        Some(i) => {
            let (v, raw, levelled) = &origins[i];
            let turn = Quat::from_rotation_y(views[*v].stage_from_node.yaw_rad);
            let face = raw
                .face
                .map(|f| (virtual_sensor_turn() * turn * levelled.rotation() * f).normalize());
            (raw.hands, face)
        }
        None => ([Hand::default(); 2], None),
    };
    RawBody {
        tracking_id: id,
        joints,
        hands,
        face,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::demo::DemoScene;

    fn reference() -> StageFromNode {
        StageFromNode {
            yaw_rad: 0.0,
            translation_m: Vec3::ZERO,
        }
    }

    #[test]
    fn one_view_comes_out_on_the_stage_as_the_pipeline_would_put_it() {
        let frame = DemoScene::new(3).frame_at(600);
        assert!(!frame.bodies.is_empty());
        let mut fuser = Fuser::new();
        let views = [NodeView {
            name: "centre",
            stage_from_node: reference(),
            newest: (&frame, 1_000_000),
            previous: None,
        }];
        let out = fuser.fuse(1_000_000, &views).expect("a frame");
        assert_eq!(out.bodies.len(), frame.bodies.len());
        let direct = StageFromSensor::new(frame.floor_plane, &Calibration::default());
        let through = StageFromSensor::new(out.floor_plane, &Calibration::default());
        // Each body where the pipeline would put it (the middle joints: a body seen from
        // behind has its sides swapped back by the fusion).
        for a in &frame.bodies {
            let near = |b: &RawBody, joint: JointId| {
                let want = direct.transform_point(a.joints[joint.index()].position_m);
                let got = through.transform_point(b.joints[joint.index()].position_m);
                want.distance(got)
            };
            let b = out
                .bodies
                .iter()
                .min_by(|x, y| near(x, JointId::SpineBase).total_cmp(&near(y, JointId::SpineBase)))
                .expect("a body");
            for joint in [
                JointId::SpineBase,
                JointId::SpineMid,
                JointId::Neck,
                JointId::Head,
            ] {
                assert!(near(b, joint) < 1e-4, "{joint:?}: {}", near(b, joint));
            }
        }
        // The same person next moment keeps the fused id; a stale view gives nothing.
        let again = fuser.fuse(1_033_000, &views).expect("a frame");
        assert_eq!(
            again
                .bodies
                .iter()
                .map(|b| b.tracking_id)
                .collect::<Vec<_>>(),
            out.bodies.iter().map(|b| b.tracking_id).collect::<Vec<_>>()
        );
        assert_eq!(fuser.fuse(1_000_000 + STALE_MICROS + 1, &views), None);
    }

    #[test]
    fn a_body_is_carried_to_the_common_moment_at_its_speed() {
        let mut before = DemoScene::new(3).frame_at(600);
        before.bodies.truncate(1);
        let mut newest = before.clone();
        for joint in &mut newest.bodies[0].joints {
            joint.position_m.x += 0.05; // 5 cm in 33 ms: 1.5 m/s.
        }
        let carried = carry_forward(&newest.bodies[0], Some((&before, 0)), 33_000, 16_500);
        let moved = carried.joints[0].position_m.x - newest.bodies[0].joints[0].position_m.x;
        assert!((moved - 0.025).abs() < 1e-4, "{moved}");
        // Never further than a frame and a half.
        let far = carry_forward(
            &newest.bodies[0],
            Some((&before, 0)),
            33_000,
            MAX_CARRY_MICROS,
        );
        let moved = far.joints[0].position_m.x - newest.bodies[0].joints[0].position_m.x;
        assert!(moved < 0.08, "{moved}");
    }
}
