//! An output's look as the page draws it at a moment: the show's look for this output, reached
//! over the last GO's fade from wherever the page was. Pure: the page gives it the show and the
//! time.

use glam::Vec3;
use shared::SLOT_COUNT;
use shared::look::{Framing, Lights, Projection, SlotLook, StageOutput, linear_from_srgb};
use shared::show::{BLACKOUT_FADE_S, ShowState};

use crate::camera::{CameraProjection, StageCamera};

/// What a page aims for: its output and every slot's look and whether it is shown there.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetLook {
    /// The output the page shows.
    pub output: StageOutput,
    /// Each slot's look.
    pub slots: [SlotLook; SLOT_COUNT],
    /// Each slot drawn on this output at all (the operator's visible and the output's slots,
    /// and no blackout).
    pub shown: [bool; SLOT_COUNT],
    /// The show is blacked out.
    pub blackout: bool,
}

impl TargetLook {
    /// The look `show` asks of the output `output` (already chosen by name).
    pub fn of(show: &ShowState, output: &StageOutput) -> Self {
        Self {
            output: output.clone(),
            slots: std::array::from_fn(|i| show.slots[i].look),
            shown: std::array::from_fn(|i| {
                !show.blackout && show.slots[i].visible && output.slots[i]
            }),
            blackout: show.blackout,
        }
    }
}

/// A slot's look at a moment of a fade.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlotShown {
    /// Against the performer.
    pub scale: f32,
    /// Stage metres.
    pub offset_m: Vec3,
    /// Linear RGB multiplier.
    pub tint: [f32; 3],
    /// Its number over the head.
    pub label: bool,
    /// This output draws the slot at all (its skeleton view too).
    pub on_output: bool,
    /// How much of it is drawn, 0..1 (fading in or out on this output).
    pub weight: f32,
}

/// The whole look at a moment.
#[derive(Clone, Debug, PartialEq)]
pub struct Look {
    /// The camera.
    pub camera: StageCamera,
    /// Mirrored for rear projection.
    pub mirror: bool,
    /// The framing's aspect and safe area (for the viewport).
    pub framing: Framing,
    /// Linear RGB, top and bottom of the picture.
    pub background: [[f32; 3]; 2],
    /// The key, fill and ambient light.
    pub lights: Lights,
    /// The floor grid.
    pub grid: bool,
    /// Contact shadows, 0..1.
    pub shadows: f32,
    /// The set drawn (a file of the sets library).
    pub set: Option<String>,
    /// How much of it, 0..1: a change of set fades the old one out over the first half of the
    /// fade and the new one in over the second.
    pub set_weight: f32,
    /// The show is blacked out (pages for the audience draw no performer, skeletons included).
    pub blackout: bool,
    /// Each slot.
    pub slots: [SlotShown; SLOT_COUNT],
}

impl Look {
    /// The look of `target` once reached.
    pub fn reached(target: &TargetLook) -> Self {
        let output = &target.output;
        let linear = |c: [u8; 3]| c.map(linear_from_srgb);
        Self {
            camera: StageCamera::from_framing(&output.framing),
            mirror: output.framing.mirror,
            framing: output.framing,
            background: [
                linear(output.background.top),
                linear(output.background.bottom),
            ],
            lights: output.lights,
            grid: output.grid,
            shadows: if output.shadows { 1.0 } else { 0.0 },
            set: output.set.clone(),
            set_weight: 1.0,
            blackout: target.blackout,
            slots: std::array::from_fn(|i| {
                let look = target.slots[i];
                SlotShown {
                    scale: look.scale,
                    offset_m: Vec3::from(look.offset_m),
                    tint: linear(look.tint),
                    label: look.label,
                    on_output: output.slots[i],
                    weight: if target.shown[i] { 1.0 } else { 0.0 },
                }
            }),
        }
    }

    /// Between `self` (at 0) and `to` (at 1). Numbers move smoothly; what cannot (perspective
    /// against flat, mirror, grid, labels) changes halfway.
    pub fn toward(&self, to: &Self, t: f32) -> Self {
        let t = t.clamp(0.0, 1.0);
        let lerp = |a: f32, b: f32| a + (b - a) * t;
        let lerp3 = |a: [f32; 3], b: [f32; 3]| std::array::from_fn(|i| lerp(a[i], b[i]));
        let late = t >= 0.5;
        let projection = match (self.camera.projection, to.camera.projection) {
            (
                CameraProjection::Perspective { fov_y_rad: a },
                CameraProjection::Perspective { fov_y_rad: b },
            ) => CameraProjection::Perspective {
                fov_y_rad: lerp(a, b),
            },
            (
                CameraProjection::Orthographic { height_m: a },
                CameraProjection::Orthographic { height_m: b },
            ) => CameraProjection::Orthographic {
                height_m: lerp(a, b),
            },
            (a, b) => pick(late, a, b),
        };
        let light = |a: shared::look::Light, b: shared::look::Light| shared::look::Light {
            azimuth_deg: lerp(a.azimuth_deg, b.azimuth_deg),
            elevation_deg: lerp(a.elevation_deg, b.elevation_deg),
            intensity: lerp(a.intensity, b.intensity),
        };
        Self {
            camera: StageCamera {
                eye_m: self.camera.eye_m.lerp(to.camera.eye_m, t),
                target_m: self.camera.target_m.lerp(to.camera.target_m, t),
                projection,
            },
            mirror: pick(late, self.mirror, to.mirror),
            framing: pick(late, self.framing, to.framing),
            background: [
                lerp3(self.background[0], to.background[0]),
                lerp3(self.background[1], to.background[1]),
            ],
            lights: Lights {
                key: light(self.lights.key, to.lights.key),
                fill: light(self.lights.fill, to.lights.fill),
                ambient: lerp(self.lights.ambient, to.lights.ambient),
            },
            grid: pick(late, self.grid, to.grid),
            shadows: lerp(self.shadows, to.shadows),
            set: pick(late || self.set == to.set, &self.set, &to.set).clone(),
            set_weight: if self.set == to.set {
                lerp(self.set_weight, to.set_weight)
            } else if late {
                to.set_weight * (2.0 * t - 1.0)
            } else {
                self.set_weight * (1.0 - 2.0 * t)
            },
            blackout: pick(late, self.blackout, to.blackout),
            slots: std::array::from_fn(|i| {
                let (a, b) = (self.slots[i], to.slots[i]);
                SlotShown {
                    scale: lerp(a.scale, b.scale),
                    offset_m: a.offset_m.lerp(b.offset_m, t),
                    tint: lerp3(a.tint, b.tint),
                    label: pick(late, a.label, b.label),
                    on_output: pick(late, a.on_output, b.on_output),
                    weight: lerp(a.weight, b.weight),
                }
            }),
        }
    }
}

/// `b` from halfway, `a` before.
fn pick<T>(late: bool, a: T, b: T) -> T {
    if late { b } else { a }
}

/// The page's look over time: when the show's look for this output changes, the page moves
/// from what it shows at that moment to the new look over the show's fade.
#[derive(Clone, Debug, Default)]
pub struct LookFade {
    target: Option<TargetLook>,
    from: Option<Look>,
    to: Option<Look>,
    started_ms: f64,
    fade_ms: f64,
}

impl LookFade {
    /// Aims at `target`, fading over `fade_s` from the look at `now_ms` if it is new (over
    /// [`BLACKOUT_FADE_S`] when the blackout goes on or off). The first target is shown at once.
    pub fn aim(&mut self, target: TargetLook, fade_s: f32, now_ms: f64) {
        if self.target.as_ref() == Some(&target) {
            return;
        }
        let fade_s = match &self.target {
            Some(old) if old.blackout != target.blackout => BLACKOUT_FADE_S,
            _ => fade_s,
        };
        let to = Look::reached(&target);
        let shown = self.at(now_ms);
        // Nothing shown yet: the first look is there at once, not faded to.
        self.fade_ms = if shown.is_some() {
            f64::from(fade_s.max(0.0)) * 1000.0
        } else {
            0.0
        };
        self.from = Some(shown.unwrap_or_else(|| to.clone()));
        self.to = Some(to);
        self.target = Some(target);
        self.started_ms = now_ms;
    }

    /// The look at `now_ms` (`None` before the first target).
    pub fn at(&self, now_ms: f64) -> Option<Look> {
        let (from, to) = (self.from.as_ref()?, self.to.as_ref()?);
        if self.fade_ms <= 0.0 {
            return Some(to.clone());
        }
        let t = ((now_ms - self.started_ms) / self.fade_ms).clamp(0.0, 1.0) as f32;
        // Ease in and out, as a lighting desk's fade.
        let eased = t * t * (3.0 - 2.0 * t);
        Some(from.toward(to, eased))
    }

    /// Whether a fade is under way at `now_ms`.
    pub fn fading(&self, now_ms: f64) -> bool {
        self.fade_ms > 0.0 && now_ms - self.started_ms < self.fade_ms
    }
}

/// The camera a framing describes.
impl StageCamera {
    /// From the show's framing.
    pub fn from_framing(framing: &Framing) -> Self {
        Self {
            eye_m: Vec3::from(framing.eye_m),
            target_m: Vec3::from(framing.target_m),
            projection: match framing.projection {
                Projection::Perspective { fov_y_deg } => CameraProjection::Perspective {
                    fov_y_rad: fov_y_deg.to_radians(),
                },
                Projection::Orthographic { height_m } => {
                    CameraProjection::Orthographic { height_m }
                }
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared::look::FramingPreset;

    fn target(show: &ShowState) -> TargetLook {
        let output = show.stage_outputs.for_page("main").0;
        TargetLook::of(show, &output)
    }

    #[test]
    fn a_blackout_fades_every_avatar_out_in_a_second_and_back_whatever_the_cues_fade() {
        let mut show = ShowState::default();
        show.slots[3].visible = false;
        let mut fade = LookFade::default();
        fade.aim(target(&show), 8.0, 0.0);
        show.blackout = true;
        fade.aim(target(&show), 8.0, 1000.0);
        let weights =
            |fade: &LookFade, at_ms| fade.at(at_ms).map(|l| l.slots.map(|s| s.weight)).unwrap();
        let half = weights(&fade, 1500.0);
        assert!(
            half.iter().enumerate().all(|(i, w)| if i == 3 {
                *w == 0.0
            } else {
                *w > 0.2 && *w < 0.8
            }),
            "{half:?}"
        );
        assert_eq!(
            weights(&fade, 2000.0),
            [0.0; SLOT_COUNT],
            "out in one second"
        );
        // Back: as they were, the hidden slot still hidden.
        show.blackout = false;
        fade.aim(target(&show), 8.0, 5000.0);
        assert_eq!(weights(&fade, 6000.0), [1.0, 1.0, 1.0, 0.0, 1.0, 1.0]);
        // A cue's change afterwards fades over the cue's time again.
        show.slots[0].visible = false;
        fade.aim(target(&show), 8.0, 7000.0);
        assert!(
            weights(&fade, 8000.0)[0] > 0.9,
            "still fading over the cue's 8 s"
        );
    }

    #[test]
    fn the_first_look_is_shown_at_once_and_a_go_fades_to_the_next() {
        let mut show = ShowState::default();
        let mut fade = LookFade::default();
        assert_eq!(fade.at(0.0), None);
        fade.aim(target(&show), 3.0, 1000.0);
        let first = fade.at(1000.0).unwrap_or_else(|| panic!("no look"));
        assert_eq!(first, Look::reached(&target(&show)));
        assert!(!fade.fading(1000.0), "the first look faded in");

        show.slots[1].look.scale = 0.5;
        show.slots[2].visible = false;
        let mut main = show.stage_outputs.for_page("main").0;
        main.background.top = [255, 255, 255];
        show.stage_outputs.set(main).unwrap_or_default();
        fade.aim(target(&show), 2.0, 5000.0);
        assert!(fade.fading(5000.0));
        let start = fade.at(5000.0).unwrap_or_else(|| panic!("no look"));
        assert_eq!(start, first, "a fade starts from what is shown");
        let middle = fade.at(6000.0).unwrap_or_else(|| panic!("no look"));
        assert!(
            (middle.slots[1].scale - 0.75).abs() < 1e-4,
            "{}",
            middle.slots[1].scale
        );
        assert!((middle.slots[2].weight - 0.5).abs() < 1e-4);
        assert!((middle.background[0][0] - (first.background[0][0] + 1.0) / 2.0).abs() < 1e-4);
        let end = fade.at(7000.0).unwrap_or_else(|| panic!("no look"));
        assert_eq!(end, Look::reached(&target(&show)));
        assert!(!fade.fading(7000.0));
        // The same target again starts nothing.
        fade.aim(target(&show), 2.0, 8000.0);
        assert!(!fade.fading(8000.0));
    }

    #[test]
    fn a_new_target_mid_fade_starts_from_where_the_fade_was() {
        let mut show = ShowState::default();
        let mut fade = LookFade::default();
        fade.aim(target(&show), 0.0, 0.0);
        show.slots[0].look.scale = 2.0;
        fade.aim(target(&show), 1.0, 0.0);
        let halfway = fade.at(500.0).unwrap_or_else(|| panic!("no look"));
        show.slots[0].look.scale = 1.0;
        fade.aim(target(&show), 0.0, 500.0);
        // A cut (no fade) lands at once.
        assert_eq!(fade.at(500.0).map(|l| l.slots[0].scale), Some(1.0));
        assert!(halfway.slots[0].scale > 1.0 && halfway.slots[0].scale < 2.0);
    }

    #[test]
    fn perspective_and_flat_change_halfway_and_cameras_glide() {
        let front = StageOutput::named("main");
        let flat = StageOutput {
            framing: FramingPreset::Flat.framing(),
            ..StageOutput::named("main")
        };
        let show = ShowState::default();
        let a = Look::reached(&TargetLook::of(&show, &front));
        let b = Look::reached(&TargetLook::of(&show, &flat));
        let early = a.toward(&b, 0.25);
        let late = a.toward(&b, 0.75);
        assert!(matches!(
            early.camera.projection,
            CameraProjection::Perspective { .. }
        ));
        assert!(matches!(
            late.camera.projection,
            CameraProjection::Orthographic { .. }
        ));
        let quarter = a.camera.eye_m.lerp(b.camera.eye_m, 0.25);
        assert!(early.camera.eye_m.distance(quarter) < 1e-5);
    }

    #[test]
    fn a_new_set_fades_in_after_the_old_one_fades_out() {
        let show = ShowState::default();
        let with = |set: Option<&str>| {
            Look::reached(&TargetLook::of(
                &show,
                &StageOutput {
                    set: set.map(str::to_owned),
                    ..StageOutput::named("main")
                },
            ))
        };
        let (studio, forest, bare) = (
            with(Some("studio.glb")),
            with(Some("forest.glb")),
            with(None),
        );
        let seen = |look: &Look| (look.set.clone(), (look.set_weight * 100.0).round());
        assert_eq!(
            seen(&studio.toward(&forest, 0.25)),
            (Some("studio.glb".into()), 50.0)
        );
        assert_eq!(
            seen(&studio.toward(&forest, 0.5)),
            (Some("forest.glb".into()), 0.0)
        );
        assert_eq!(
            seen(&studio.toward(&forest, 0.9)),
            (Some("forest.glb".into()), 80.0)
        );
        assert_eq!(
            seen(&studio.toward(&bare, 0.4)),
            (Some("studio.glb".into()), 20.0)
        );
        assert_eq!(seen(&studio.toward(&bare, 0.6)).0, None);
        // The same set stays whole through any other change.
        assert_eq!(
            seen(&studio.toward(&studio, 0.5)),
            (Some("studio.glb".into()), 100.0)
        );
    }
}
