//! How well slots keep their performers: run the whole pipeline over the demo scenario and check
//! each visible avatar against the demo's ground truth.

use std::collections::HashMap;

use shared::SLOT_COUNT;
use shared::track::TrackSettings;

use crate::pipeline::Pipeline;
use crate::source::demo::DemoScene;

/// Tracking figures over a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackFigures {
    /// Frames with at least one visible avatar.
    pub frames: u32,
    /// Of those, the fraction in which every visible avatar shows the performer that slot had
    /// first: each performer keeps their own avatar.
    pub all_right: f32,
    /// Visible avatar-frames showing another performer than the slot's own.
    pub wrong_avatar_frames: u32,
    /// Frames in which a performer on stage had no visible avatar.
    pub missing_frames: u32,
    /// Times a visible avatar went from one performer to another: what the audience sees as an
    /// avatar jumping to another actor.
    pub switches: u32,
}

/// Runs `frames` demo frames with `settings` and scores them.
pub fn evaluate(scene: &DemoScene, settings: TrackSettings, frames: u64) -> TrackFigures {
    let mut pipeline = Pipeline::new(Default::default(), settings, Default::default());
    let mut owner: [Option<usize>; SLOT_COUNT] = [None; SLOT_COUNT];
    let mut shown: [Option<usize>; SLOT_COUNT] = [None; SLOT_COUNT];
    let mut performer_of: HashMap<u64, usize> = HashMap::new();
    let mut scored = 0u32;
    let mut right = 0u32;
    let mut wrong_avatar_frames = 0u32;
    let mut missing_frames = 0u32;
    let mut switches = 0u32;
    // Who each slot's avatar last visibly showed.
    let mut last_visible: [Option<usize>; SLOT_COUNT] = [None; SLOT_COUNT];
    for frame_index in 0..frames {
        let truth = scene.truth_at(frame_index);
        for t in &truth {
            performer_of.insert(t.tracking_id, t.performer);
        }
        let frame = pipeline.process(&scene.frame_at(frame_index), 0);
        let mut visible_performers = Vec::new();
        let mut all_right = true;
        let mut any_visible = false;
        for slot in &frame.slots {
            let index = usize::from(slot.index);
            if let Some(performer) = slot.tracking_id.and_then(|id| performer_of.get(&id)) {
                shown[index] = Some(*performer);
                owner[index].get_or_insert(*performer);
            }
            if slot.visibility > 0.0 && slot.joints.is_some() {
                any_visible = true;
                visible_performers.extend(shown[index]);
                if shown[index] != owner[index] {
                    all_right = false;
                    wrong_avatar_frames += 1;
                }
                if let Some(performer) = shown[index] {
                    if last_visible[index].is_some_and(|last| last != performer) {
                        switches += 1;
                    }
                    last_visible[index] = Some(performer);
                }
            }
        }
        if truth
            .iter()
            .any(|t| !visible_performers.contains(&t.performer))
        {
            missing_frames += 1;
        }
        if any_visible {
            scored += 1;
            right += u32::from(all_right);
        }
    }
    TrackFigures {
        frames: scored,
        all_right: right as f32 / scored.max(1) as f32,
        wrong_avatar_frames,
        missing_frames,
        switches,
    }
}

#[cfg(test)]
mod tests {
    use shared::track::TrackPolicy;

    use super::*;
    use crate::source::demo::loop_frames;

    /// Today's (session 8) default tracker on these scenarios, seed 1, two loops, measured at
    /// 07093ee before the global assignment replaced it: the figures to stay ahead of.
    const SESSION_8_SHOW_UNSHOWN_FRAMES: u32 = 254;

    fn seed_rule() -> TrackSettings {
        TrackSettings {
            policy: TrackPolicy::Seed,
            ..TrackSettings::default()
        }
    }

    #[test]
    fn the_default_keeps_everyone_on_their_own_avatar_in_the_show_demo() {
        let frames = 2 * loop_frames();
        let scene = DemoScene::new(1);
        let seed = evaluate(&scene, seed_rule(), frames);
        let default = evaluate(&scene, TrackSettings::default(), frames);
        eprintln!("show seed rule {seed:?}\nshow default   {default:?}");
        assert!(default.all_right >= 0.99, "{default:?}");
        assert!(
            default.all_right > seed.all_right + 0.5,
            "{default:?} vs {seed:?}"
        );
        assert!(
            default.missing_frames < SESSION_8_SHOW_UNSHOWN_FRAMES,
            "{default:?}: a newcomer who may be an absent owner waits unseen, but less than before"
        );
    }

    #[test]
    fn the_default_keeps_everyone_on_their_own_avatar_through_the_crossings() {
        let frames = 2 * loop_frames();
        let scene = DemoScene::crossings(1);
        let seed = evaluate(&scene, seed_rule(), frames);
        let default = evaluate(&scene, TrackSettings::default(), frames);
        eprintln!("crossings seed rule {seed:?}\ncrossings default   {default:?}");
        assert!(default.all_right >= 0.97, "{default:?}");
        assert!(default.switches <= 2, "{default:?}");
        assert!(default.missing_frames < frames as u32 / 10, "{default:?}");
    }

    #[test]
    fn the_calm_demo_keeps_six_performers_in_view_on_their_own_slots() {
        let frames = 2 * loop_frames();
        let scene = DemoScene::of(crate::source::demo::Scenario::Calm, 1);
        // The sensor sees all six in every frame, each under one id through both loops.
        for frame_index in (0..frames).step_by(15) {
            let truth = scene.truth_at(frame_index);
            assert_eq!(truth.len(), 6, "frame {frame_index}");
            for t in &truth {
                assert_eq!(t.tracking_id, scene.truth_at(0)[t.performer].tracking_id);
            }
        }
        let figures = evaluate(&scene, TrackSettings::default(), frames);
        eprintln!("calm default {figures:?}");
        assert_eq!(figures.switches, 0, "{figures:?}");
        assert_eq!(figures.wrong_avatar_frames, 0, "{figures:?}");
        // Only the first frames, before each avatar fades in, miss anyone.
        assert!(figures.missing_frames < 30, "{figures:?}");
    }

    #[test]
    fn the_figures_hold_for_other_noise() {
        // The scenarios' sensor noise and outliers from other seeds: no tuning to one.
        for seed in 2..=4 {
            for (name, scene, least) in [
                ("show", DemoScene::new(seed), 0.99),
                ("crossings", DemoScene::crossings(seed), 0.97),
            ] {
                let figures = evaluate(&scene, TrackSettings::default(), 2 * loop_frames());
                eprintln!("seed {seed} {name}: {figures:?}");
                assert!(
                    figures.all_right >= least,
                    "seed {seed} {name}: {figures:?}"
                );
            }
        }
    }
}
