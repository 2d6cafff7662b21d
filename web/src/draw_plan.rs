//! What a stage page draws of each slot this refresh, decided from the show, the output's look
//! at this moment and the frame: whether its avatar, its skeleton and its label are drawn, how
//! faded, and how placed. Pure, so that native tests reach every rule; `web::wasm::stage` only
//! carries it out.

use glam::{Mat4, Vec3};
use shared::show::ShowState;
use shared::{SLOT_COUNT, SlotFrame, StageFrame};

use crate::stage_look::{Look, SlotShown};

/// What the page's address asks for (`?view=avatars|skeleton|both`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PageView {
    /// Avatars drawn.
    pub avatars: bool,
    /// Every slot's skeleton drawn, and every drawn slot labelled (an operator's view).
    pub skeleton: bool,
}

impl Default for PageView {
    fn default() -> Self {
        Self {
            avatars: true,
            skeleton: false,
        }
    }
}

/// One slot's drawing this refresh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlotDraw {
    /// Which slot.
    pub index: usize,
    /// Its avatar is drawn.
    pub avatar: bool,
    /// Its skeleton is drawn.
    pub skeleton: bool,
    /// Its number is shown over its head.
    pub label: bool,
    /// 0..1: the performer's own fade (entering, lost) times the output's (a cue showing or
    /// hiding the slot).
    pub visibility: f32,
    /// Scale, offset, tint at this moment.
    pub look: SlotShown,
}

/// A soft dark disc on the floor under an avatar, so that it stands instead of floating.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactShadow {
    /// Its centre on the floor, stage metres (y is ignored: the floor).
    pub centre_m: Vec3,
    /// Its radius, metres.
    pub radius_m: f32,
    /// How dark at its centre, 0..1.
    pub strength: f32,
}

/// A grown-up's shadow: its radius on the floor, metres, and its darkness at the centre.
const SHADOW_RADIUS_M: f32 = 0.38;
const SHADOW_STRENGTH: f32 = 0.7;

impl SlotDraw {
    /// An avatar drawn with `look` at `visibility` (for a film, which has no frames to plan).
    pub fn avatar(index: usize, look: SlotShown, visibility: f32) -> Self {
        Self {
            index,
            avatar: true,
            skeleton: false,
            label: look.label,
            visibility: visibility.clamp(0.0, 1.0) * look.weight,
            look,
        }
    }

    /// A model colour under the slot's tint.
    pub fn tinted(&self, color: [f32; 3]) -> [f32; 3] {
        std::array::from_fn(|i| color[i] * self.look.tint[i])
    }

    /// The avatar's shadow under the performer at `hips_m` (scaled and moved with it), at
    /// `shadows` (the output's 0..1), or none.
    pub fn shadow(&self, hips_m: Vec3, shadows: f32) -> Option<ContactShadow> {
        let strength = SHADOW_STRENGTH * shadows * self.visibility;
        (self.avatar && strength > 0.0).then(|| ContactShadow {
            centre_m: self.stage_from_performer(hips_m).transform_point3(hips_m)
                * Vec3::new(1.0, 0.0, 1.0),
            radius_m: SHADOW_RADIUS_M * self.look.scale,
            strength,
        })
    }

    /// Where the avatar goes against where the performer is: scaled about the point of the floor
    /// under `hips_m`, then moved by the look's offset.
    pub fn stage_from_performer(&self, hips_m: Vec3) -> Mat4 {
        let pivot = Vec3::new(hips_m.x, 0.0, hips_m.z);
        Mat4::from_translation(pivot + self.look.offset_m)
            * Mat4::from_scale(Vec3::splat(self.look.scale))
            * Mat4::from_translation(-pivot)
    }
}

/// Every slot of `frame` that draws something on this output now.
pub fn plan(show: &ShowState, look: &Look, frame: &StageFrame, view: PageView) -> Vec<SlotDraw> {
    frame
        .slots
        .iter()
        .filter_map(|slot| slot_draw(show, look, slot, view))
        .collect()
}

fn slot_draw(show: &ShowState, look: &Look, slot: &SlotFrame, view: PageView) -> Option<SlotDraw> {
    let index = usize::from(slot.index);
    if index >= SLOT_COUNT || slot.visibility <= 0.0 || slot.joints.is_none() {
        return None;
    }
    let settings = &show.slots[index];
    let shown = look.slots[index];
    // The output's own slots bound everything; the operator's hide fades the avatar only; a
    // blackout darkens every page the audience sees (an operator's skeleton page keeps showing
    // where the performers are).
    let avatar = view.avatars && shown.weight > 0.0 && slot.pose.is_some();
    let dark = look.blackout && view.avatars;
    let skeleton = shown.on_output && !dark && (view.skeleton || settings.skeleton);
    if !avatar && !skeleton {
        return None;
    }
    Some(SlotDraw {
        index,
        avatar,
        skeleton,
        label: shown.label || view.skeleton,
        visibility: slot.visibility.clamp(0.0, 1.0) * if avatar { shown.weight } else { 1.0 },
        look: shown,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stage_look::TargetLook;
    use shared::humanoid::HumanoidPose;

    /// A frame with a performer in every slot.
    fn full_frame() -> StageFrame {
        let mut frame = StageFrame::empty(1);
        for slot in &mut frame.slots {
            slot.visibility = 1.0;
            slot.joints = Some(Default::default());
            slot.pose = Some(HumanoidPose::rest(Vec3::new(0.0, 0.9, -2.0)));
        }
        frame
    }

    fn look_of(show: &ShowState, output: &str) -> Look {
        let (output, _) = show.stage_outputs.for_page(output);
        Look::reached(&TargetLook::of(show, &output))
    }

    #[test]
    fn hidden_slots_and_slots_off_the_output_draw_nothing_and_labels_are_asked_for() {
        let mut show = ShowState::default();
        show.slots[1].visible = false;
        show.slots[2].skeleton = true;
        show.slots[3].look.label = true;
        let mut side = shared::look::StageOutput::named("side");
        side.slots = [true, true, false, true, true, true];
        assert_eq!(show.stage_outputs.set(side), Ok(()));
        let frame = full_frame();

        let main = plan(&show, &look_of(&show, "main"), &frame, PageView::default());
        let drawn: Vec<usize> = main.iter().map(|d| d.index).collect();
        assert_eq!(drawn, [0, 2, 3, 4, 5], "slot 2 is hidden");
        assert!(main.iter().all(|d| d.avatar));
        assert_eq!(main.iter().filter(|d| d.skeleton).count(), 1);
        let labelled: Vec<usize> = main.iter().filter(|d| d.label).map(|d| d.index).collect();
        assert_eq!(labelled, [3]);

        // The side output leaves slot 3 out entirely, skeleton view included.
        let side = plan(&show, &look_of(&show, "side"), &frame, PageView::default());
        let drawn: Vec<usize> = side.iter().map(|d| d.index).collect();
        assert_eq!(drawn, [0, 3, 4, 5]);

        // An operator's skeleton page labels and draws every slot on the output, hidden too.
        let operator = PageView {
            avatars: false,
            skeleton: true,
        };
        let skeletons = plan(&show, &look_of(&show, "main"), &frame, operator);
        assert_eq!(skeletons.len(), 6);
        assert!(skeletons.iter().all(|d| d.skeleton && d.label && !d.avatar));
    }

    #[test]
    fn a_blackout_draws_no_performer_for_the_audience_but_the_operator_s_skeletons_stay() {
        let mut show = ShowState::default();
        show.slots[2].skeleton = true;
        show.blackout = true;
        let frame = full_frame();
        let look = look_of(&show, "main");
        let both = PageView {
            avatars: true,
            skeleton: true,
        };
        assert_eq!(plan(&show, &look, &frame, PageView::default()), []);
        assert_eq!(plan(&show, &look, &frame, both), []);
        let operator = PageView {
            avatars: false,
            skeleton: true,
        };
        assert_eq!(plan(&show, &look, &frame, operator).len(), 6);
    }

    #[test]
    fn a_fading_slot_is_drawn_fainter_and_an_empty_one_not_at_all() {
        let show = ShowState::default();
        let mut look = look_of(&show, "main");
        look.slots[0].weight = 0.25;
        let mut frame = full_frame();
        frame.slots[0].visibility = 0.5;
        frame.slots[4].visibility = 0.0;
        frame.slots[5].joints = None;
        let drawn = plan(&show, &look, &frame, PageView::default());
        assert!((drawn[0].visibility - 0.125).abs() < 1e-6);
        assert_eq!(
            drawn.iter().map(|d| d.index).collect::<Vec<_>>(),
            [0, 1, 2, 3]
        );
    }

    #[test]
    fn a_scaled_avatar_grows_from_the_floor_under_the_performer() {
        let show = ShowState::default();
        let mut look = look_of(&show, "main");
        look.slots[0].scale = 0.5;
        look.slots[0].offset_m = Vec3::new(1.0, 0.0, 0.0);
        let drawn = plan(&show, &look, &full_frame(), PageView::default());
        let hips = Vec3::new(0.4, 0.9, -2.0);
        let placed = drawn[0].stage_from_performer(hips);
        // The foot point stays on the floor, moved by the offset; the hips come down to half.
        let floor = placed.transform_point3(Vec3::new(0.4, 0.0, -2.0));
        assert!(floor.distance(Vec3::new(1.4, 0.0, -2.0)) < 1e-6, "{floor}");
        let placed_hips = placed.transform_point3(hips);
        assert!((placed_hips.y - 0.45).abs() < 1e-6, "{placed_hips}");
        // Its shadow follows it, half the size; a tinted colour is multiplied.
        let shadow = drawn[0]
            .shadow(hips, 1.0)
            .unwrap_or_else(|| panic!("no shadow"));
        assert!(shadow.centre_m.distance(Vec3::new(1.4, 0.0, -2.0)) < 1e-6);
        assert!((shadow.radius_m - SHADOW_RADIUS_M / 2.0).abs() < 1e-6);
        assert_eq!(drawn[0].shadow(hips, 0.0), None);
        let mut red = drawn[0];
        red.look.tint = [1.0, 0.5, 0.0];
        assert_eq!(red.tinted([0.8, 0.8, 0.8]), [0.8, 0.4, 0.0]);
    }
}
