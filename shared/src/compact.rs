//! The compact binary form of a [`StageFrame`]: what a binary client receives 30 times a second,
//! about 1.4 kB for six performers where postcard takes 4 kB. JSON keeps full precision for third
//! parties; this form is quantized with bounded error:
//!
//! - positions in whole millimetres (error ≤ 0.5 mm on each axis): each body's root (its spine
//!   base, or its hips when it has no joints) as three 21-bit signed numbers, so ±1 048 m (a
//!   position beyond that is clamped to it); every other joint and the hips as a 12-bit
//!   difference from the root (±2.047 m), or 22 bits when some point of the body is farther;
//! - rotations as "smallest three": which component is largest (2 bits), its sign (1 bit, so a
//!   client sees the same hemisphere the solver chose), the other three as 12-bit signed
//!   multiples of 1/(2047·√2); error under 0.1° (a test bounds it);
//! - tracking states in 2 bits, slot states in 3, visibility and hand shapes in 8 (1/255 steps);
//! - ids and times as LEB128 varints; an empty slot takes 15 bits.
//!
//! It is canonical: a frame this decoder accepts encodes to bytes that decode to the same
//! frame and encode to the same bytes again (the fuzzer checks it). The decoder refuses a frame
//! that is cut short, has bytes or set bits after its end, an unknown state, or a rotation that
//! is not the smallest three of a unit quaternion, with a sentence saying which.
//!
//! The layout belongs to the protocol version ([`crate::protocol::PROTOCOL_VERSION`]): the
//! message header carries it, and a change here bumps it.

mod bits;

use glam::{Quat, Vec3};

use crate::body::{JointId, TrackingState};
use crate::frame::{SLOT_COUNT, SlotFrame, SlotState, StageFrame, StageJoint};
use crate::humanoid::{HandShape, HumanoidBone, HumanoidPose};
use bits::{BitError, BitReader, BitWriter};

/// Bits of a root coordinate, millimetres, signed.
const ROOT_BITS: u32 = 21;
/// The largest root coordinate, millimetres.
const ROOT_MAX_MM: i64 = (1 << (ROOT_BITS - 1)) - 1;
/// Bits of a point's offset from its body's root, millimetres, signed.
const NEAR_BITS: u32 = 12;
/// The same for a body with some point beyond ±2.047 m of its root.
const FAR_BITS: u32 = 22;
/// Bits of each of a rotation's three smallest components.
const ROTATION_BITS: u32 = 12;
/// The largest code of a rotation component: codes run `-ROTATION_STEPS..=ROTATION_STEPS`.
const ROTATION_STEPS: i32 = (1 << (ROTATION_BITS - 1)) - 1;
/// A unit quaternion's components other than its largest are at most this in magnitude.
const SMALL_MAX: f32 = std::f32::consts::FRAC_1_SQRT_2;
/// How much larger than the others the derived component must come out, so that rounding in a
/// client cannot make another one look largest (the form stays canonical).
const LARGEST_MARGIN: f32 = 1e-5;

/// Appends the compact form of `frame` to `bytes`.
pub fn encode_into(frame: &StageFrame, bytes: Vec<u8>) -> Vec<u8> {
    let mut out = BitWriter::new(bytes);
    out.varint(frame.seq);
    out.varint(frame.sensor_time_micros);
    out.varint(frame.bridge_time_micros);
    for index in 0..SLOT_COUNT {
        match frame.slots.get(index) {
            Some(slot) => write_slot(&mut out, slot),
            None => write_slot(&mut out, &SlotFrame::empty(index as u8)),
        }
    }
    out.finish()
}

/// Reads a frame in the compact form; `Err` says what is wrong with the bytes.
pub fn decode(bytes: &[u8]) -> Result<StageFrame, String> {
    let mut input = BitReader::new(bytes);
    let frame = read_frame(&mut input).map_err(|err| match err {
        BitError::Ended => "the frame is cut short".to_owned(),
        BitError::LongVarint => "a number in the frame is longer than 64 bits".to_owned(),
    })??;
    match input.rest() {
        (0, true) => Ok(frame),
        (0, false) => Err("the frame's last byte has bits set after its end".to_owned()),
        (1, _) => Err("1 byte follows the frame".to_owned()),
        (extra, _) => Err(format!("{extra} bytes follow the frame")),
    }
}

fn write_slot(out: &mut BitWriter, slot: &SlotFrame) {
    out.put(slot_state_code(slot.state), 3);
    out.put(unit_code(slot.visibility), 8);
    out.flag(slot.tracking_id.is_some());
    if let Some(id) = slot.tracking_id {
        out.varint(id);
    }
    out.flag(slot.performer.is_some());
    if let Some(number) = slot.performer {
        out.varint(u64::from(number));
    }
    out.flag(slot.joints.is_some());
    out.flag(slot.pose.is_some());
    let root = match (&slot.joints, &slot.pose) {
        (Some(joints), _) => joints[JointId::SpineBase.index()].position_m,
        (None, Some(pose)) => pose.hips_position_m,
        (None, None) => return,
    };
    let root_mm = root_millimetres(root);
    for axis in root_mm {
        out.signed(axis, ROOT_BITS);
    }
    let offsets_mm = |point: Vec3| -> [i32; 3] {
        let point_mm = root_millimetres(point);
        std::array::from_fn(|axis| point_mm[axis] - root_mm[axis])
    };
    let joint_offsets: Vec<[i32; 3]> = slot
        .joints
        .iter()
        .flat_map(|joints| {
            joints
                .iter()
                .skip(1)
                .map(|joint| offsets_mm(joint.position_m))
        })
        .collect();
    let hips_offset = slot
        .pose
        .as_ref()
        .map(|pose| offsets_mm(pose.hips_position_m));
    let near_limit = 1 << (NEAR_BITS - 1);
    let far = joint_offsets
        .iter()
        .chain(&hips_offset)
        .flatten()
        .any(|&offset| !(-near_limit..near_limit).contains(&offset));
    out.flag(far);
    let offset_bits = if far { FAR_BITS } else { NEAR_BITS };
    if let Some(joints) = &slot.joints {
        for offset in joint_offsets.iter().flatten() {
            out.signed(*offset, offset_bits);
        }
        for joint in joints {
            out.put(joint.state as u32, 2);
        }
    }
    if let (Some(pose), Some(offset)) = (&slot.pose, hips_offset) {
        // With joints the root is the spine base, and the hips are an offset from it; alone,
        // they are the root.
        if slot.joints.is_some() {
            for axis in offset {
                out.signed(axis, offset_bits);
            }
        }
        for rotation in &pose.bone_rotations {
            write_rotation(out, *rotation);
        }
        for hand in &pose.hands {
            out.put(unit_code(hand.grip), 8);
            out.put(unit_code(hand.point), 8);
        }
    }
}

fn read_frame(input: &mut BitReader<'_>) -> Result<Result<StageFrame, String>, BitError> {
    let seq = input.varint()?;
    let sensor_time_micros = input.varint()?;
    let bridge_time_micros = input.varint()?;
    let mut slots = Vec::with_capacity(SLOT_COUNT);
    for index in 0..SLOT_COUNT as u8 {
        match read_slot(input, index)? {
            Ok(slot) => slots.push(slot),
            Err(reason) => return Ok(Err(format!("slot {}: {reason}", index + 1))),
        }
    }
    Ok(Ok(StageFrame {
        seq,
        sensor_time_micros,
        bridge_time_micros,
        slots,
    }))
}

fn read_slot(input: &mut BitReader<'_>, index: u8) -> Result<Result<SlotFrame, String>, BitError> {
    let Some(state) = slot_state(input.get(3)?) else {
        return Ok(Err("an unknown slot state".to_owned()));
    };
    let visibility = unit_value(input.get(8)?);
    let tracking_id = if input.flag()? {
        Some(input.varint()?)
    } else {
        None
    };
    let performer = if input.flag()? {
        match u32::try_from(input.varint()?) {
            Ok(number) => Some(number),
            Err(_) => return Ok(Err("a performer number beyond 32 bits".to_owned())),
        }
    } else {
        None
    };
    let has_joints = input.flag()?;
    let has_pose = input.flag()?;
    let mut slot = SlotFrame {
        index,
        state,
        visibility,
        tracking_id,
        performer,
        joints: None,
        pose: None,
    };
    if !has_joints && !has_pose {
        return Ok(Ok(slot));
    }
    let mut root_mm = [0i32; 3];
    for axis in &mut root_mm {
        *axis = input.signed(ROOT_BITS)?;
    }
    let offset_bits = if input.flag()? { FAR_BITS } else { NEAR_BITS };
    // Every point lies within the root's range, as the encoder clamps them.
    let at = |offset: [i32; 3]| -> Option<Vec3> {
        let mut point = Vec3::ZERO;
        for axis in 0..3 {
            let mm = i64::from(root_mm[axis]) + i64::from(offset[axis]);
            if mm.abs() > ROOT_MAX_MM {
                return None;
            }
            point[axis] = millimetres_to_metres(mm);
        }
        Some(point)
    };
    let beyond = || {
        Ok(Err(
            "a point lies beyond 1 048 m of the stage's origin".to_owned()
        ))
    };
    if has_joints {
        let mut joints = [StageJoint::default(); JointId::COUNT];
        for (i, joint) in joints.iter_mut().enumerate() {
            let mut offset = [0i32; 3];
            if i > 0 {
                for axis in &mut offset {
                    *axis = input.signed(offset_bits)?;
                }
            }
            let Some(point) = at(offset) else {
                return beyond();
            };
            joint.position_m = point;
        }
        for joint in &mut joints {
            joint.state = match input.get(2)? {
                0 => TrackingState::NotTracked,
                1 => TrackingState::Inferred,
                2 => TrackingState::Tracked,
                _ => return Ok(Err("a joint has an unknown tracking state".to_owned())),
            };
        }
        slot.joints = Some(joints);
    }
    if has_pose {
        let mut offset = [0i32; 3];
        if has_joints {
            for axis in &mut offset {
                *axis = input.signed(offset_bits)?;
            }
        }
        let Some(hips_position_m) = at(offset) else {
            return beyond();
        };
        let mut bone_rotations = [Quat::IDENTITY; HumanoidBone::COUNT];
        for (bone, rotation) in HumanoidBone::ALL.iter().zip(&mut bone_rotations) {
            match read_rotation(input)? {
                Some(read) => *rotation = read,
                None => {
                    return Ok(Err(format!(
                        "the {} rotation is not the smallest three of a unit quaternion",
                        bone.vrm_name()
                    )));
                }
            }
        }
        let mut hands = [HandShape::OPEN; 2];
        for hand in &mut hands {
            hand.grip = unit_value(input.get(8)?);
            hand.point = unit_value(input.get(8)?);
        }
        slot.pose = Some(HumanoidPose {
            hips_position_m,
            bone_rotations,
            hands,
        });
    }
    Ok(Ok(slot))
}

fn slot_state_code(state: SlotState) -> u32 {
    match state {
        SlotState::Empty => 0,
        SlotState::Entering => 1,
        SlotState::Tracked => 2,
        SlotState::Occluded => 3,
        SlotState::Leaving => 4,
    }
}

fn slot_state(code: u32) -> Option<SlotState> {
    Some(match code {
        0 => SlotState::Empty,
        1 => SlotState::Entering,
        2 => SlotState::Tracked,
        3 => SlotState::Occluded,
        4 => SlotState::Leaving,
        _ => return None,
    })
}

/// A 0..1 number in 1/255 steps (out-of-range and NaN clamp to the ends).
fn unit_code(value: f32) -> u32 {
    (value.clamp(0.0, 1.0) * 255.0).round() as u32
}

fn unit_value(code: u32) -> f32 {
    code as f32 / 255.0
}

fn root_millimetres(point: Vec3) -> [i32; 3] {
    point.to_array().map(|metres| {
        // In f64, so that a code read back as f32 metres rounds to itself.
        let mm = (f64::from(metres) * 1000.0).round() as i64;
        mm.clamp(-ROOT_MAX_MM, ROOT_MAX_MM) as i32
    })
}

fn millimetres_to_metres(mm: i64) -> f32 {
    (mm as f64 / 1000.0) as f32
}

/// The value of a rotation component's code.
fn small_value(code: i32) -> f32 {
    code as f32 * (SMALL_MAX / ROTATION_STEPS as f32)
}

/// The largest component that goes with three smaller ones, if they leave room for one that
/// is clearly the largest.
fn largest_from(smalls: [f32; 3]) -> Option<f32> {
    let sum: f32 = smalls.iter().map(|v| v * v).sum();
    let largest = (1.0 - sum).max(0.0).sqrt();
    let clearly = smalls.iter().all(|v| v.abs() + LARGEST_MARGIN < largest);
    clearly.then_some(largest)
}

fn write_rotation(out: &mut BitWriter, rotation: Quat) {
    let normalized = rotation.normalize();
    let components = if normalized.is_finite() {
        normalized.to_array()
    } else {
        Quat::IDENTITY.to_array()
    };
    let mut largest = 0;
    for (i, value) in components.iter().enumerate() {
        if value.abs() > components[largest].abs() {
            largest = i;
        }
    }
    let negative = components[largest] < 0.0;
    let sign = if negative { -1.0 } else { 1.0 };
    let mut codes = [0i32; 3];
    for (code, value) in codes.iter_mut().zip(
        components
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != largest)
            .map(|(_, value)| value * sign),
    ) {
        let scaled = (value / SMALL_MAX * ROTATION_STEPS as f32).round() as i32;
        *code = scaled.clamp(-ROTATION_STEPS, ROTATION_STEPS);
    }
    // Near a tie (two components both about 0.707) rounding can leave the derived one no
    // larger than another: move the largest small one a step toward zero until it is.
    while largest_from(codes.map(small_value)).is_none() {
        let mut biggest = 0;
        for i in 1..3 {
            if codes[i].abs() > codes[biggest].abs() {
                biggest = i;
            }
        }
        codes[biggest] -= codes[biggest].signum();
    }
    out.put(largest as u32, 2);
    out.flag(negative);
    for code in codes {
        out.signed(code, ROTATION_BITS);
    }
}

/// `None` when the three components are out of range or leave no clearly largest fourth.
fn read_rotation(input: &mut BitReader<'_>) -> Result<Option<Quat>, BitError> {
    let largest = input.get(2)? as usize;
    let negative = input.flag()?;
    let mut codes = [0i32; 3];
    for code in &mut codes {
        *code = input.signed(ROTATION_BITS)?;
    }
    if codes.iter().any(|code| code.abs() > ROTATION_STEPS) {
        return Ok(None);
    }
    let smalls = codes.map(small_value);
    let Some(big) = largest_from(smalls) else {
        return Ok(None);
    };
    let mut components = [0.0f32; 4];
    let mut rest = smalls.iter();
    for (i, component) in components.iter_mut().enumerate() {
        *component = if i == largest {
            big
        } else {
            rest.next().copied().unwrap_or_default()
        };
    }
    let sign = if negative { -1.0 } else { 1.0 };
    Ok(Some(Quat::from_array(components.map(|c| c * sign))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::{Message as _, ServerMsg};

    /// A deterministic generator, so failures repeat.
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }

        fn between(&mut self, low: f32, high: f32) -> f32 {
            low + (high - low) * self.next()
        }

        fn rotation(&mut self) -> Quat {
            let axis = Vec3::new(
                self.between(-1.0, 1.0),
                self.between(-1.0, 1.0),
                self.between(-1.0, 1.0),
            )
            .try_normalize()
            .unwrap_or(Vec3::Y);
            let q = Quat::from_axis_angle(axis, self.between(-6.3, 6.3));
            if self.next() < 0.5 { -q } else { q }
        }
    }

    fn body(rng: &mut Lcg, index: u8) -> SlotFrame {
        let root = Vec3::new(
            rng.between(-4.0, 4.0),
            rng.between(0.8, 1.1),
            rng.between(-6.0, 0.0),
        );
        let mut joints = [StageJoint::default(); JointId::COUNT];
        for (i, joint) in joints.iter_mut().enumerate() {
            let offset = Vec3::new(
                rng.between(-1.0, 1.0),
                rng.between(-1.0, 1.0),
                rng.between(-0.5, 0.5),
            );
            joint.position_m = if i == 0 { root } else { root + offset };
            joint.state = [
                TrackingState::Tracked,
                TrackingState::Inferred,
                TrackingState::NotTracked,
            ][i % 3];
        }
        SlotFrame {
            index,
            state: SlotState::Tracked,
            visibility: rng.next(),
            tracking_id: Some(72_057_594_037_928_000 + u64::from(index)),
            performer: Some(u32::from(index) * 7 + 1),
            joints: Some(joints),
            pose: Some(HumanoidPose {
                hips_position_m: root + Vec3::new(0.0, 0.01, 0.0),
                bone_rotations: std::array::from_fn(|_| rng.rotation()),
                hands: [
                    HandShape {
                        grip: rng.next(),
                        point: rng.next(),
                    },
                    HandShape::FIST,
                ],
            }),
        }
    }

    fn six_bodies(seed: u64) -> StageFrame {
        let mut rng = Lcg(seed);
        let mut frame = StageFrame::empty(1_234_567);
        frame.sensor_time_micros = 98_765_432_100;
        frame.bridge_time_micros = 1_781_000_000_000_000;
        for index in 0..SLOT_COUNT as u8 {
            frame.slots[usize::from(index)] = body(&mut rng, index);
        }
        frame
    }

    /// The worst position error (metres, any axis) and rotation error (degrees) between two
    /// frames, and whether everything else is equal.
    fn errors(sent: &StageFrame, got: &StageFrame) -> (f32, f32) {
        assert_eq!(
            (sent.seq, sent.sensor_time_micros, sent.bridge_time_micros),
            (got.seq, got.sensor_time_micros, got.bridge_time_micros)
        );
        let mut position = 0.0f32;
        let mut rotation = 0.0f32;
        for (a, b) in sent.slots.iter().zip(&got.slots) {
            assert_eq!(
                (a.index, a.state, a.tracking_id, a.performer),
                (b.index, b.state, b.tracking_id, b.performer)
            );
            assert!((a.visibility - b.visibility).abs() <= 0.5 / 255.0 + 1e-6);
            assert_eq!(a.joints.is_some(), b.joints.is_some());
            assert_eq!(a.pose.is_some(), b.pose.is_some());
            for (ja, jb) in a.joints.iter().flatten().zip(b.joints.iter().flatten()) {
                assert_eq!(ja.state, jb.state);
                position = position.max((ja.position_m - jb.position_m).abs().max_element());
            }
            if let (Some(pa), Some(pb)) = (&a.pose, &b.pose) {
                position = position.max(
                    (pa.hips_position_m - pb.hips_position_m)
                        .abs()
                        .max_element(),
                );
                for (qa, qb) in pa.bone_rotations.iter().zip(&pb.bone_rotations) {
                    rotation = rotation.max(qa.normalize().angle_between(*qb).to_degrees());
                    assert!(qa.dot(*qb) > 0.0, "hemisphere changed: {qa} became {qb}");
                }
                for (ha, hb) in pa.hands.iter().zip(&pb.hands) {
                    assert!((ha.grip - hb.grip).abs() <= 0.5 / 255.0 + 1e-6);
                    assert!((ha.point - hb.point).abs() <= 0.5 / 255.0 + 1e-6);
                }
            }
        }
        (position, rotation)
    }

    #[test]
    fn six_bodies_fit_in_1600_bytes_within_half_a_millimetre_and_a_tenth_of_a_degree() {
        let mut worst = (0usize, 0.0f32, 0.0f32);
        for seed in 0..200 {
            let frame = six_bodies(seed);
            let bytes = encode_into(&frame, Vec::new());
            assert!(bytes.len() <= 1_600, "{} bytes", bytes.len());
            let got = decode(&bytes).unwrap_or_else(|err| panic!("seed {seed}: {err}"));
            let (position_m, rotation_deg) = errors(&frame, &got);
            assert!(position_m <= 0.000_5 + 1e-6, "{position_m} m");
            assert!(rotation_deg <= 0.1, "{rotation_deg}°");
            assert_eq!(encode_into(&got, Vec::new()), bytes, "not canonical");
            worst = (
                worst.0.max(bytes.len()),
                worst.1.max(position_m),
                worst.2.max(rotation_deg),
            );
        }
        eprintln!(
            "six bodies: at most {} bytes, {:.3} mm, {:.4}°",
            worst.0,
            worst.1 * 1000.0,
            worst.2
        );
    }

    #[test]
    fn the_whole_message_is_smaller_than_postcard_and_decodes_as_a_frame() {
        let frame = six_bodies(7);
        let message = ServerMsg::Frame(frame.clone());
        let compact = message.encode();
        let Ok(ServerMsg::Frame(got)) = ServerMsg::decode(&compact) else {
            panic!("not a frame");
        };
        errors(&frame, &got);
        let postcard_len = postcard::to_allocvec(&message)
            .map(|v| v.len())
            .unwrap_or(0);
        assert!(
            compact.len() * 2 < postcard_len,
            "{} vs {postcard_len}",
            compact.len()
        );
    }

    #[test]
    fn rotations_near_a_tie_stay_canonical_and_close() {
        let half = std::f32::consts::FRAC_1_SQRT_2;
        let mut cases = vec![
            Quat::IDENTITY,
            -Quat::IDENTITY,
            Quat::from_xyzw(half, 0.0, 0.0, half),
            Quat::from_xyzw(0.0, -half, half, 0.0),
            Quat::from_xyzw(0.5, 0.5, 0.5, 0.5),
            Quat::from_xyzw(-0.5, 0.5, -0.5, 0.5),
        ];
        let mut rng = Lcg(99);
        for _ in 0..2_000 {
            let a = rng.between(-1.0, 1.0);
            let b = a + rng.between(-1e-3, 1e-3);
            cases.push(Quat::from_xyzw(a, b, rng.between(-0.1, 0.1), 0.0).normalize());
            cases.push(rng.rotation());
        }
        for q in cases {
            let mut out = BitWriter::new(Vec::new());
            write_rotation(&mut out, q);
            let bytes = out.finish();
            let read = read_rotation(&mut BitReader::new(&bytes));
            let Ok(Some(got)) = read else {
                panic!("{q} did not read back: {read:?}");
            };
            assert!(q.angle_between(got).to_degrees() <= 0.1, "{q} became {got}");
            assert!(q.dot(got) > 0.0, "{q} became {got}");
            let mut again = BitWriter::new(Vec::new());
            write_rotation(&mut again, got);
            assert_eq!(again.finish(), bytes, "{q} is not canonical");
        }
    }

    #[test]
    fn far_points_and_far_stages_keep_their_millimetres() {
        let mut frame = six_bodies(3);
        if let Some(joints) = &mut frame.slots[0].joints {
            joints[JointId::HandLeft.index()].position_m += Vec3::new(0.0, 30.0, 0.0);
        }
        if let Some(pose) = &mut frame.slots[1].pose {
            pose.hips_position_m = Vec3::new(900.0, 0.5, -900.0);
        }
        frame.slots[2].joints = None;
        frame.slots[3].pose = None;
        frame.slots[4] = SlotFrame::empty(4);
        let bytes = encode_into(&frame, Vec::new());
        let Ok(got) = decode(&bytes) else {
            panic!("did not decode");
        };
        let (position_m, _) = errors(&frame, &got);
        assert!(position_m <= 0.000_5 + 1e-4, "{position_m} m");
        assert_eq!(encode_into(&got, Vec::new()), bytes);
    }

    #[test]
    fn malformed_frames_are_refused_with_a_reason() {
        let bytes = encode_into(&six_bodies(5), Vec::new());
        assert_eq!(
            decode(&bytes[..bytes.len() - 1]),
            Err("the frame is cut short".to_owned())
        );
        let mut longer = bytes.clone();
        longer.extend_from_slice(&[0, 0]);
        assert_eq!(decode(&longer), Err("2 bytes follow the frame".to_owned()));

        // Slot 1's state is the three bits right after the three varints.
        let header = {
            let mut out = BitWriter::new(Vec::new());
            out.varint(1);
            out.varint(2);
            out.varint(3);
            out.finish()
        };
        let mut bad_state = header.clone();
        bad_state.push(0b111);
        bad_state.extend_from_slice(&[0; 16]);
        assert_eq!(
            decode(&bad_state),
            Err("slot 1: an unknown slot state".to_owned())
        );

        // Six empty slots end in a padded byte: a bit set in the padding is refused.
        let empty = encode_into(&StageFrame::empty(1), Vec::new());
        let mut padded = empty.clone();
        if let Some(last) = padded.last_mut() {
            *last |= 0x80;
        }
        assert_eq!(
            decode(&padded),
            Err("the frame's last byte has bits set after its end".to_owned())
        );
        assert_eq!(decode(&empty), Ok(StageFrame::empty(1)));
    }

    #[test]
    fn a_rotation_that_is_not_a_unit_quaternion_is_refused() {
        let mut out = BitWriter::new(Vec::new());
        out.put(3, 2);
        out.flag(false);
        for _ in 0..3 {
            out.signed(ROTATION_STEPS, ROTATION_BITS); // 0.707 three times: no room for a fourth.
        }
        let bytes = out.finish();
        assert_eq!(read_rotation(&mut BitReader::new(&bytes)), Ok(None));
    }
}
