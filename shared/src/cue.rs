//! The cue list: named looks of the whole stage (each slot's model, visibility, skeleton view and
//! look; the outputs' framing, background, light), stored in the show and run with GO.
//!
//! A cue is applied by [`crate::show::ShowState::apply`] like every other command; the stage
//! pages then move to the new look over the cue's fade ([`CueList::fade_s`]).

use serde::{Deserialize, Serialize};

use crate::frame::SLOT_COUNT;
use crate::look::{SlotLook, StageOutput, StageOutputs, validate_outputs_in_cue};
use crate::said;
use crate::said::Said;

/// The most cues a show holds.
pub const MAX_CUES: usize = 100;

/// The longest cue name, bytes.
pub const MAX_CUE_NAME_LEN: usize = 48;

/// The longest fade, seconds.
pub const MAX_FADE_S: f32 = 60.0;

/// One slot as a cue sets it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CueSlot {
    /// A model of the library, or `None` for the default mannequin.
    pub model: Option<String>,
    /// Whether the avatar is drawn.
    pub visible: bool,
    /// Whether the skeleton view is drawn.
    pub skeleton: bool,
    /// Scale, offset, tint, label.
    pub look: SlotLook,
}

/// A named look of the whole stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cue {
    /// What the operator calls it ("Forest", "Act 2"): 1 to 48 bytes, no control characters.
    pub name: String,
    /// How long the stage takes to move to it, seconds (0..=60; 0 cuts).
    pub fade_s: f32,
    /// Every slot.
    pub slots: [CueSlot; SLOT_COUNT],
    /// The outputs it sets, by name (outputs it does not name are left as they are).
    pub outputs: Vec<StageOutput>,
    /// Whether it also sets its outputs' projection (pin, warp, edges, masks, trim): off, a
    /// cue changes the look and leaves the projectors as they are set up; a locked
    /// projection stays even so (cues stored before projection mapping leave it).
    #[serde(default)]
    pub moves_projection: bool,
}

impl Cue {
    /// Checks the name, the fade, every slot's look and model name, and the outputs (whether
    /// the models are in the library is the show's check).
    pub fn validate(&self) -> Result<(), String> {
        validate_cue_name(&self.name)?;
        if !(self.fade_s.is_finite() && (0.0..=MAX_FADE_S).contains(&self.fade_s)) {
            return Err(format!(
                "a cue's fade must be 0 to {MAX_FADE_S} s, not {}",
                self.fade_s
            ));
        }
        for (i, slot) in self.slots.iter().enumerate() {
            let number = i + 1;
            slot.look
                .validate()
                .map_err(|e| format!("slot {number}: {e}"))?;
            if let Some(model) = &slot.model {
                crate::names::validate_model_name(model)
                    .map_err(|e| format!("slot {number}: {e}"))?;
            }
        }
        validate_outputs_in_cue(&self.outputs)
    }
}

/// Checks a cue name: 1 to 48 bytes, no control characters, not only spaces.
pub fn validate_cue_name(name: &str) -> Result<(), String> {
    if name.trim().is_empty() || name.len() > MAX_CUE_NAME_LEN || name.chars().any(char::is_control)
    {
        return Err(format!(
            "a cue name must be 1 to {MAX_CUE_NAME_LEN} bytes of text, not {name:?}"
        ));
    }
    Ok(())
}

/// Why the cue list refused an edit or a GO: a sentence for the operator.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CueError {
    /// Not possible in the list as it is (no such cue, the list is full).
    #[error("{0}")]
    NotNow(Said),
    /// A number no cue could be stored as.
    #[error("{0}")]
    OutOfRange(Said),
}

/// Which cue GO runs.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CueTarget {
    /// The one after the current (the first when none has run).
    Next,
    /// The one before the current.
    Previous,
    /// By its number in the list, from 1.
    Number(u16),
    /// By its name (the first of that name).
    Name(String),
}

/// The show's cues and where the show is in them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CueList {
    /// In running order.
    pub cues: Vec<Cue>,
    /// The index of the cue that ran last, if any.
    pub current: Option<u16>,
    /// How long the stage takes to reach the look the show has now, seconds: the last GO's
    /// fade, 0 after any other change of the look (an edit is seen at once).
    pub fade_s: f32,
}

impl CueList {
    /// Checks the list as a show keeps it.
    pub fn validate(&self) -> Result<(), String> {
        if self.cues.len() > MAX_CUES {
            return Err(format!(
                "{} cues is too many: a show holds at most {MAX_CUES}",
                self.cues.len()
            ));
        }
        for (i, cue) in self.cues.iter().enumerate() {
            cue.validate().map_err(|e| format!("cue {}: {e}", i + 1))?;
        }
        if let Some(current) = self.current
            && usize::from(current) >= self.cues.len()
        {
            return Err(format!(
                "the current cue {} is not in the list",
                current + 1
            ));
        }
        if !(self.fade_s.is_finite() && (0.0..=MAX_FADE_S).contains(&self.fade_s)) {
            return Err(format!("a fade of {} s is not a fade", self.fade_s));
        }
        Ok(())
    }

    /// The index `target` names, or why there is none.
    pub fn find(&self, target: &CueTarget) -> Result<usize, Said> {
        let count = self.cues.len();
        if count == 0 {
            return Err(said!("bridge-no-cues"));
        }
        let current = self.current.map(usize::from);
        match target {
            CueTarget::Next => match current {
                None => Ok(0),
                Some(i) if i + 1 < count => Ok(i + 1),
                Some(i) => Err(said!("bridge-last-cue", number = i + 1)),
            },
            CueTarget::Previous => match current {
                Some(i) if i > 0 => Ok(i - 1),
                _ => Err(said!("bridge-first-cue")),
            },
            CueTarget::Number(number) => {
                let number = usize::from(*number);
                if (1..=count).contains(&number) {
                    Ok(number - 1)
                } else {
                    Err(said!("bridge-no-cue", number = number, count = count))
                }
            }
            CueTarget::Name(name) => self
                .cues
                .iter()
                .position(|cue| &cue.name == name)
                .ok_or_else(|| said!("bridge-no-cue-named", name = name)),
        }
    }

    /// Stores `cue` as number `number` (from 1): replacing that cue, or after the last one.
    /// Whether its models and sets are in the libraries is the show's check.
    pub fn store(&mut self, number: u16, cue: &Cue) -> Result<(), CueError> {
        let count = self.cues.len();
        match usize::from(number) {
            n @ 1.. if n <= count => self.cues[n - 1] = cue.clone(),
            n if n == count + 1 && count < MAX_CUES => self.cues.push(cue.clone()),
            _ if count >= MAX_CUES => {
                return Err(CueError::NotNow(said!(
                    "bridge-cues-full",
                    count = MAX_CUES
                )));
            }
            n => {
                return Err(CueError::OutOfRange(said!(
                    "bridge-cue-number",
                    number = n,
                    count = count + 1
                )));
            }
        }
        Ok(())
    }

    /// Removes cue `number` (from 1); the current cue stays the one it was (none if it was
    /// this one).
    pub fn delete(&mut self, number: u16) -> Result<(), CueError> {
        let index = self
            .find(&CueTarget::Number(number))
            .map_err(CueError::NotNow)?;
        self.cues.remove(index);
        self.current = match self.current.map(usize::from) {
            Some(current) if current == index => None,
            Some(current) if current > index => u16::try_from(current - 1).ok(),
            other => other.and_then(|c| u16::try_from(c).ok()),
        };
        Ok(())
    }

    /// GO: the cue `target` names and `outputs` as it leaves them (worked out on a copy, so a
    /// cue that cannot run changes nothing); the list then holds it as the current cue, with
    /// its fade. Setting the slots is the show's part.
    pub fn go(
        &mut self,
        target: &CueTarget,
        outputs: &StageOutputs,
    ) -> Result<(Cue, StageOutputs), CueError> {
        let index = self.find(target).map_err(CueError::NotNow)?;
        let cue = self.cues[index].clone();
        let mut outputs = outputs.clone();
        for output in &cue.outputs {
            let left = match outputs.get(&output.name) {
                Some(current) => output.as_cue_leaves(current, cue.moves_projection),
                None if cue.moves_projection => output.clone(),
                None => StageOutput {
                    projection: crate::projection::Projection::default(),
                    test_pattern: None,
                    ..output.clone()
                },
            };
            outputs.set(left).map_err(|why| {
                CueError::NotNow(said!(
                    "bridge-cue-cannot-run",
                    number = index + 1,
                    why = why
                ))
            })?;
        }
        self.current = u16::try_from(index).ok();
        self.fade_s = cue.fade_s;
        Ok((cue, outputs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cue(name: &str) -> Cue {
        Cue {
            name: name.to_owned(),
            fade_s: 1.0,
            slots: std::array::from_fn(|_| CueSlot {
                model: None,
                visible: true,
                skeleton: false,
                look: SlotLook::default(),
            }),
            outputs: Vec::new(),
            moves_projection: false,
        }
    }

    #[test]
    fn go_finds_next_previous_numbers_and_names() {
        let mut list = CueList {
            cues: vec![cue("Open"), cue("Forest"), cue("Storm")],
            ..CueList::default()
        };
        assert_eq!(list.find(&CueTarget::Next), Ok(0));
        assert!(list.find(&CueTarget::Previous).is_err());
        list.current = Some(1);
        assert_eq!(list.find(&CueTarget::Next), Ok(2));
        assert_eq!(list.find(&CueTarget::Previous), Ok(0));
        assert_eq!(list.find(&CueTarget::Number(3)), Ok(2));
        assert_eq!(list.find(&CueTarget::Name("Forest".into())), Ok(1));
        list.current = Some(2);
        let last = list
            .find(&CueTarget::Next)
            .err()
            .map(|s| s.to_string())
            .unwrap_or_default();
        assert!(last.contains("last"), "{last}");
        for missing in [CueTarget::Number(0), CueTarget::Number(4)] {
            let error = list
                .find(&missing)
                .err()
                .map(|s| s.to_string())
                .unwrap_or_default();
            assert!(error.contains("cues are 1 to 3"), "{error}");
        }
        assert!(list.find(&CueTarget::Name("Sea".into())).is_err());
        assert!(CueList::default().find(&CueTarget::Next).is_err());
    }

    #[test]
    fn bad_cues_are_refused_with_a_sentence() {
        let mut bad = cue("Open");
        bad.fade_s = f32::NAN;
        assert!(bad.validate().err().unwrap_or_default().contains("fade"));
        for name in ["", "   ", "a\nb", &"x".repeat(49)] {
            assert!(cue(name).validate().is_err(), "{name:?}");
        }
        let mut scaled = cue("Giant");
        scaled.slots[2].look.scale = 1000.0;
        let error = scaled.validate().err().unwrap_or_default();
        assert!(error.starts_with("slot 3:"), "{error}");
        let mut path = cue("Path");
        path.slots[0].model = Some("../x.glb".into());
        assert!(path.validate().is_err());
        assert_eq!(cue("Open").validate(), Ok(()));
    }
}
