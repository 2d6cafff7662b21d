//! A slot's model over time: when the model a slot draws changes, the old one dissolves into the
//! new one (a screen-door crossfade, so two opaque models need no sorting) instead of popping;
//! while the new one still loads the old one stays. Pure: the page gives it what is ready and
//! the time.

use crate::stage_models::SlotModel;

/// How long a crossfade takes when no GO gives it a time (the operator changed the model).
pub const LIVE_CROSSFADE_S: f32 = 1.0;

/// What a slot draws: a library model by its name, or the default mannequin (`None`).
pub type ModelKey = Option<String>;

/// How much of a mesh's pixels are drawn, for a crossfade of two opaque models without sorting
/// them: a 4 × 4 ordered-dither pattern (screen door). A model going `Out(t)` keeps exactly the
/// pixels one coming `In(t)` leaves, so together they cover the figure once at every `t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dissolve {
    /// Every pixel.
    Whole,
    /// Coming in: this share of the pattern drawn (0..1).
    In(f32),
    /// Going out: this share of the pattern taken away (0..1).
    Out(f32),
}

/// A crossfade under way: the model leaving, when it began and how long it takes.
#[derive(Clone, Debug, PartialEq)]
struct Leaving {
    model: ModelKey,
    started_ms: f64,
    fade_ms: f64,
}

/// One slot's model and its crossfade.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelFade {
    shown: Option<ModelKey>,
    leaving: Option<Leaving>,
}

impl ModelFade {
    /// What the slot can draw now of what the show asks for it: `asked` (its model's name, if
    /// any) as `state` has it. `None` while the asked model loads.
    pub fn ready<T>(asked: Option<&str>, state: &SlotModel<'_, T>) -> Option<ModelKey> {
        match (asked, state) {
            (None, _) => Some(None),
            (Some(name), SlotModel::Model(_)) => Some(Some(name.to_owned())),
            (Some(_), SlotModel::Default) => None,
            // The default stands in for a model that cannot be drawn.
            (Some(_), SlotModel::Fallback(_)) => Some(None),
        }
    }

    /// Follows what is `ready` (see [`ModelFade::ready`]) at `now_ms`: a change starts a
    /// crossfade of `fade_s` (the last GO's, or [`LIVE_CROSSFADE_S`] after a live change). The
    /// first model is shown at once; one still loading leaves the old one on stage.
    pub fn update(&mut self, ready: Option<ModelKey>, fade_s: f32, now_ms: f64) {
        if self
            .leaving
            .as_ref()
            .is_some_and(|l| now_ms >= l.started_ms + l.fade_ms)
        {
            self.leaving = None;
        }
        let Some(ready) = ready else {
            if self.shown.is_none() {
                // Nothing shown yet and the model still loading: the default meanwhile.
                self.shown = Some(None);
            }
            return;
        };
        match self.shown.take() {
            None => self.shown = Some(ready),
            Some(shown) if shown == ready => self.shown = Some(shown),
            Some(shown) => {
                let fade_s = if fade_s > 0.0 {
                    fade_s
                } else {
                    LIVE_CROSSFADE_S
                };
                // A change mid-fade: the model that was coming in leaves; the older one goes.
                self.leaving = Some(Leaving {
                    model: shown,
                    started_ms: now_ms,
                    fade_ms: f64::from(fade_s) * 1000.0,
                });
                self.shown = Some(ready);
            }
        }
    }

    /// What to draw at `now_ms`: the model shown, whole or coming in, and the one leaving.
    pub fn drawn(&self, now_ms: f64) -> Vec<(ModelKey, Dissolve)> {
        let Some(shown) = &self.shown else {
            return Vec::new();
        };
        match &self.leaving {
            Some(leaving) if now_ms < leaving.started_ms + leaving.fade_ms => {
                let t = ((now_ms - leaving.started_ms) / leaving.fade_ms.max(1.0)) as f32;
                vec![
                    (shown.clone(), Dissolve::In(t)),
                    (leaving.model.clone(), Dissolve::Out(t)),
                ]
            }
            _ => vec![(shown.clone(), Dissolve::Whole)],
        }
    }

    /// The library models this slot still draws (to keep them loaded).
    pub fn kept(&self) -> impl Iterator<Item = &str> {
        self.shown
            .iter()
            .chain(self.leaving.iter().map(|l| &l.model))
            .filter_map(|m| m.as_deref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn named(name: &str) -> Option<ModelKey> {
        Some(Some(name.to_owned()))
    }

    #[test]
    fn a_live_change_crossfades_once_the_new_model_is_ready() {
        let mut fade = ModelFade::default();
        // The page opens while robot.glb loads: the default stands in meanwhile, and the robot
        // dissolves in over the live crossfade's second.
        fade.update(None, 0.0, 0.0);
        assert_eq!(fade.drawn(0.0), vec![(None, Dissolve::Whole)]);
        fade.update(named("robot.glb"), 0.0, 100.0);
        assert_eq!(
            fade.drawn(600.0),
            vec![
                (Some("robot.glb".into()), Dissolve::In(0.5)),
                (None, Dissolve::Out(0.5))
            ]
        );
        assert_eq!(fade.kept().collect::<Vec<_>>(), ["robot.glb"]);
        fade.update(named("robot.glb"), 0.0, 1200.0);
        assert_eq!(
            fade.drawn(1200.0),
            vec![(Some("robot.glb".into()), Dissolve::Whole)]
        );

        // The operator picks child.vrm: while it loads the robot stays whole.
        fade.update(None, 0.0, 2000.0);
        assert_eq!(
            fade.drawn(2000.0),
            vec![(Some("robot.glb".into()), Dissolve::Whole)]
        );
        // Ready: a GO's 4 s fade gives the crossfade its time.
        fade.update(named("child.vrm"), 4.0, 3000.0);
        assert_eq!(
            fade.drawn(4000.0),
            vec![
                (Some("child.vrm".into()), Dissolve::In(0.25)),
                (Some("robot.glb".into()), Dissolve::Out(0.25))
            ]
        );
        assert_eq!(fade.kept().collect::<Vec<_>>(), ["child.vrm", "robot.glb"]);
        fade.update(named("child.vrm"), 4.0, 7000.0);
        assert_eq!(
            fade.kept().collect::<Vec<_>>(),
            ["child.vrm"],
            "the robot can go"
        );
    }

    #[test]
    fn the_first_ready_model_is_shown_at_once_and_a_fallback_is_the_default() {
        let mut fade = ModelFade::default();
        fade.update(named("robot.glb"), 0.0, 0.0);
        assert_eq!(
            fade.drawn(0.0),
            vec![(Some("robot.glb".into()), Dissolve::Whole)]
        );
        let broken = SlotModel::<u32>::Fallback("not a glTF");
        assert_eq!(ModelFade::ready(Some("bad.glb"), &broken), Some(None));
        assert_eq!(
            ModelFade::ready(Some("bad.glb"), &SlotModel::<u32>::Default),
            None
        );
        assert_eq!(
            ModelFade::ready(None, &SlotModel::<u32>::Default),
            Some(None)
        );
    }
}
