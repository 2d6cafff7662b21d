//! How the stage looks, as the show decides it: each named output's framing, background, light
//! and grid and which slots it shows, and each slot's own look (scale, offset, tint, label).
//!
//! Everything here is checked by `validate` before it is kept (a sentence for the operator when
//! not), so a page can draw any look it is sent. Colours are sRGB bytes, as the operator picks
//! them: no value of the type is out of range.

use serde::{Deserialize, Serialize};

use crate::frame::SLOT_COUNT;
use crate::names::validate_output_name;
use crate::projection::{self, TestPattern};

/// The most stage outputs a show has (projectors, monitors, a preview).
pub const MAX_OUTPUTS: usize = 8;

/// The output a stage page shows without `?output=`, which a show always has.
pub const MAIN_OUTPUT: &str = "main";

/// A colour as the operator picks it: sRGB, 0..=255 a channel.
pub type Srgb = [u8; 3];

/// Checks that `value` is a finite number within `min..=max`, naming it in the sentence.
fn check_range(name: &str, value: f32, min: f32, max: f32) -> Result<(), String> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(format!(
            "{name} must be between {min} and {max}, not {value}"
        ))
    }
}

/// How the camera turns stage space into a picture.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Projection {
    /// As an eye sees: the vertical field of view, degrees (10..=120).
    Perspective {
        /// Degrees.
        fov_y_deg: f32,
    },
    /// Flat, without perspective, for a backdrop look: the stage height the picture shows,
    /// metres (0.5..=40).
    Orthographic {
        /// Metres.
        height_m: f32,
    },
}

/// Where an output's camera is and how its picture sits on the projector.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Framing {
    /// The eye, stage space, metres (each within ±50).
    pub eye_m: [f32; 3],
    /// The point looked at, stage space (each within ±50, at least 10 cm from the eye, not
    /// straight above or below it).
    pub target_m: [f32; 3],
    /// Perspective or flat.
    pub projection: Projection,
    /// Left and right exchanged, for a projector behind the screen.
    pub mirror: bool,
    /// The picture's width over its height (0.25..=4), letterboxed into the output; `None`
    /// fills whatever shape the output has.
    pub aspect: Option<f32>,
    /// The share of the output's width and height the picture keeps, centred (0.5..=1): a
    /// margin where a projector's edge is cut or keystoned.
    pub safe_area: f32,
}

/// A starting point for a framing, one button each on the dashboard.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FramingPreset {
    /// From the front row, a little above head height (the stage's framing since the start).
    Front,
    /// Further back and wider: the whole tracked area with room around it.
    Wide,
    /// From high above the front edge, looking down at 45°: where everyone stands.
    High,
    /// Flat, from the front, no perspective: avatars as on a painted backdrop.
    Flat,
}

impl FramingPreset {
    /// Every preset, in the dashboard's order.
    pub const ALL: [Self; 4] = [Self::Front, Self::Wide, Self::High, Self::Flat];

    /// Its name on the dashboard and in OSC.
    pub fn label(self) -> &'static str {
        match self {
            Self::Front => "Front",
            Self::Wide => "Wide",
            Self::High => "High",
            Self::Flat => "Flat",
        }
    }

    /// The framing it stands for (not mirrored, filling the output).
    pub fn framing(self) -> Framing {
        let (eye_m, target_m, projection) = match self {
            Self::Front => (
                [0.0, 1.7, 3.2],
                [0.0, 0.95, -2.6],
                Projection::Perspective { fov_y_deg: 48.0 },
            ),
            Self::Wide => (
                [0.0, 2.2, 5.5],
                [0.0, 0.9, -2.5],
                Projection::Perspective { fov_y_deg: 50.0 },
            ),
            Self::High => (
                [0.0, 6.5, 2.0],
                [0.0, 0.0, -2.5],
                Projection::Perspective { fov_y_deg: 55.0 },
            ),
            Self::Flat => (
                [0.0, 1.1, 8.0],
                [0.0, 1.1, -2.5],
                Projection::Orthographic { height_m: 2.6 },
            ),
        };
        Framing {
            eye_m,
            target_m,
            projection,
            mirror: false,
            aspect: None,
            safe_area: 1.0,
        }
    }
}

impl Default for Framing {
    fn default() -> Self {
        FramingPreset::Front.framing()
    }
}

impl Framing {
    /// Checks every value (a NaN eye, a zero field of view, an eye on its target are refused).
    pub fn validate(&self) -> Result<(), String> {
        for (axis, (eye, target)) in ["x", "y", "z"]
            .iter()
            .zip(self.eye_m.iter().zip(&self.target_m))
        {
            check_range(&format!("the camera's {axis}"), *eye, -50.0, 50.0)?;
            check_range(&format!("the camera target's {axis}"), *target, -50.0, 50.0)?;
        }
        let look = [
            self.target_m[0] - self.eye_m[0],
            self.target_m[1] - self.eye_m[1],
            self.target_m[2] - self.eye_m[2],
        ];
        let length = look.iter().map(|v| v * v).sum::<f32>().sqrt();
        if length < 0.1 {
            return Err("the camera must be at least 10 cm from what it looks at".to_owned());
        }
        // Straight down or up leaves no way to tell the picture's up.
        if (look[1] / length).abs() > 0.999 {
            return Err(
                "the camera cannot look straight down or up: move its target a little forward"
                    .to_owned(),
            );
        }
        match self.projection {
            Projection::Perspective { fov_y_deg } => {
                check_range("the field of view (degrees)", fov_y_deg, 10.0, 120.0)?;
            }
            Projection::Orthographic { height_m } => {
                check_range("the flat view's height (metres)", height_m, 0.5, 40.0)?;
            }
        }
        if let Some(aspect) = self.aspect {
            check_range("the picture's aspect (width / height)", aspect, 0.25, 4.0)?;
        }
        check_range("the safe area", self.safe_area, 0.5, 1.0)
    }

    /// Where the picture goes on an output of `width` × `height` pixels: `(x, y, width,
    /// height)` from the top left, inside the safe area and letterboxed to the aspect.
    pub fn viewport(&self, width: u32, height: u32) -> [f32; 4] {
        let (width, height) = (width.max(1) as f32, height.max(1) as f32);
        let safe = self.safe_area.clamp(0.5, 1.0);
        let (mut w, mut h) = (width * safe, height * safe);
        if let Some(aspect) = self.aspect.filter(|a| a.is_finite() && *a > 0.0) {
            if w / h > aspect {
                w = h * aspect;
            } else {
                h = w / aspect;
            }
        }
        [(width - w) / 2.0, (height - h) / 2.0, w, h]
    }
}

/// What is behind everything: a vertical gradient (the same colour twice for a plain one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Background {
    /// At the top of the picture.
    pub top: Srgb,
    /// At the bottom.
    pub bottom: Srgb,
}

impl Default for Background {
    fn default() -> Self {
        // The stage's blue-black since the start (linear 0.004, 0.005, 0.012).
        Self {
            top: [13, 16, 29],
            bottom: [13, 16, 29],
        }
    }
}

/// A directional light.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Light {
    /// Where it comes from around the vertical, degrees (0: from the audience, 90: from stage
    /// left as the audience sees it, that is from +x), −180..=180.
    pub azimuth_deg: f32,
    /// How high it is, degrees above the floor (−90..=90).
    pub elevation_deg: f32,
    /// Its strength (0..=4; 1 lights a surface facing it fully).
    pub intensity: f32,
}

impl Light {
    /// The unit direction toward the light, stage space.
    pub fn toward_light(&self) -> [f32; 3] {
        let (azimuth, elevation) = (
            self.azimuth_deg.to_radians(),
            self.elevation_deg.to_radians(),
        );
        [
            elevation.cos() * azimuth.sin(),
            elevation.sin(),
            elevation.cos() * azimuth.cos(),
        ]
    }

    fn validate(&self, name: &str) -> Result<(), String> {
        check_range(
            &format!("the {name} light's direction"),
            self.azimuth_deg,
            -180.0,
            180.0,
        )?;
        check_range(
            &format!("the {name} light's height"),
            self.elevation_deg,
            -90.0,
            90.0,
        )?;
        check_range(
            &format!("the {name} light's intensity"),
            self.intensity,
            0.0,
            4.0,
        )
    }
}

/// A key light, a fill light and the light that reaches everywhere.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lights {
    /// The main light.
    pub key: Light,
    /// The softer one from the other side.
    pub fill: Light,
    /// Light on every surface whatever its facing (0..=1).
    pub ambient: f32,
}

impl Default for Lights {
    fn default() -> Self {
        // The stage's one light since the start (toward (0.4, 0.9, 0.6), 0.35 + 0.65 lambert),
        // and a weak fill from the other side.
        Self {
            key: Light {
                azimuth_deg: 33.7,
                elevation_deg: 51.3,
                intensity: 0.65,
            },
            fill: Light {
                azimuth_deg: -60.0,
                elevation_deg: 20.0,
                intensity: 0.0,
            },
            ambient: 0.35,
        }
    }
}

impl Lights {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), String> {
        self.key.validate("key")?;
        self.fill.validate("fill")?;
        check_range("the ambient light", self.ambient, 0.0, 1.0)
    }
}

/// One stage output: a projector or screen with its own camera, background, light and slots,
/// fed by the same stream as every other.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageOutput {
    /// Its name in the page's address (`/?output=side`).
    pub name: String,
    /// Its camera.
    pub framing: Framing,
    /// Behind everything.
    pub background: Background,
    /// On the avatars.
    pub lights: Lights,
    /// The floor grid (an aid for setting up; off in a show).
    pub grid: bool,
    /// A soft shadow on the floor under every avatar, so that it stands rather than floats.
    pub shadows: bool,
    /// Which slots this output draws.
    pub slots: [bool; SLOT_COUNT],
    /// The set (scenery) drawn around the performers: a file of the sets library (outputs
    /// saved before there were sets have none).
    #[serde(default)]
    pub set: Option<String>,
    /// How its picture lands on its projector's raster: pin, warp, soft edges, masks, trim
    /// (outputs saved before projection mapping fill the raster as they did).
    #[serde(default)]
    pub projection: projection::Projection,
    /// A pattern shown instead of the stage while the projector is set up (a show file always
    /// opens with none: [`StageOutputs::without_test_patterns`]).
    #[serde(default)]
    pub test_pattern: Option<TestPattern>,
}

impl StageOutput {
    /// An output of this name with the show's defaults: framed from the front, dark, no grid,
    /// shadows, every slot.
    pub fn named(name: &str) -> Self {
        Self {
            name: name.to_owned(),
            framing: Framing::default(),
            background: Background::default(),
            lights: Lights::default(),
            grid: false,
            shadows: true,
            slots: [true; SLOT_COUNT],
            set: None,
            projection: projection::Projection::default(),
            test_pattern: None,
        }
    }

    /// Checks the name and every value.
    pub fn validate(&self) -> Result<(), String> {
        validate_output_name(&self.name)?;
        let name = &self.name;
        if let Some(set) = &self.set {
            crate::names::validate_set_name(set).map_err(|e| format!("output {name}: {e}"))?;
        }
        self.framing
            .validate()
            .map_err(|e| format!("output {name}: {e}"))?;
        self.projection
            .validate()
            .map_err(|e| format!("output {name}: {e}"))?;
        self.lights
            .validate()
            .map_err(|e| format!("output {name}: {e}"))
    }

    /// This output as a cue leaves it when the output was `current` before: the cue's look,
    /// but the projection it has now unless the cue `moves_projection` (and never a locked
    /// one), and its test pattern as it is (a cue changes the look, not the set-up).
    pub fn as_cue_leaves(&self, current: &Self, moves_projection: bool) -> Self {
        let projection = if moves_projection && !current.projection.locked {
            self.projection.clone()
        } else {
            current.projection.clone()
        };
        Self {
            projection,
            test_pattern: current.test_pattern,
            ..self.clone()
        }
    }
}

/// The show's stage outputs: `main` first, at most [`MAX_OUTPUTS`], names unique.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct StageOutputs(Vec<StageOutput>);

impl Default for StageOutputs {
    fn default() -> Self {
        Self(vec![StageOutput::named(MAIN_OUTPUT)])
    }
}

impl StageOutputs {
    /// Every output, `main` first.
    pub fn all(&self) -> &[StageOutput] {
        &self.0
    }

    /// The output of this name.
    pub fn get(&self, name: &str) -> Option<&StageOutput> {
        self.0.iter().find(|o| o.name == name)
    }

    /// What a page asking for `name` shows: that output, else `main` (with the reason).
    pub fn for_page(&self, name: &str) -> (StageOutput, Option<String>) {
        match (self.get(name), self.0.first()) {
            (Some(output), _) => (output.clone(), None),
            (None, Some(main)) => (
                main.clone(),
                Some(format!(
                    "this show has no output {name:?}: showing {MAIN_OUTPUT:?}"
                )),
            ),
            // Never (a show always has main), but a page still draws.
            (None, None) => (
                StageOutput::named(MAIN_OUTPUT),
                Some("this show has no outputs at all".to_owned()),
            ),
        }
    }

    /// Adds `output`, or replaces the one of its name; refused when it would make too many.
    pub fn set(&mut self, output: StageOutput) -> Result<(), String> {
        output.validate()?;
        let full = self.0.len() >= MAX_OUTPUTS;
        match self.0.iter_mut().find(|o| o.name == output.name) {
            Some(existing) => *existing = output,
            None if full => {
                return Err(format!(
                    "a show has at most {MAX_OUTPUTS} outputs: remove one first"
                ));
            }
            None => self.0.push(output),
        }
        Ok(())
    }

    /// The outputs with every test pattern off: how a show opens, so that no audience sees a
    /// grid left on at the last set-up.
    pub fn without_test_patterns(mut self) -> Self {
        for output in &mut self.0 {
            output.test_pattern = None;
        }
        self
    }

    /// Removes the output of this name (never `main`).
    pub fn remove(&mut self, name: &str) -> Result<(), String> {
        if name == MAIN_OUTPUT {
            return Err(format!("the {MAIN_OUTPUT:?} output cannot be removed"));
        }
        let before = self.0.len();
        self.0.retain(|o| o.name != name);
        if self.0.len() == before {
            return Err(format!("there is no output {name:?}"));
        }
        Ok(())
    }

    /// Checks the list as a show keeps it.
    pub fn validate(&self) -> Result<(), String> {
        if self.0.first().map(|o| o.name.as_str()) != Some(MAIN_OUTPUT) {
            return Err(format!("the first output must be {MAIN_OUTPUT:?}"));
        }
        validate_outputs_in_cue(&self.0)
    }
}

/// Checks outputs as a cue names them: at most [`MAX_OUTPUTS`], names unique, each valid.
pub fn validate_outputs_in_cue(outputs: &[StageOutput]) -> Result<(), String> {
    if outputs.len() > MAX_OUTPUTS {
        return Err(format!(
            "{} outputs is too many: a show has at most {MAX_OUTPUTS}",
            outputs.len()
        ));
    }
    for (i, output) in outputs.iter().enumerate() {
        output.validate()?;
        if outputs[..i].iter().any(|o| o.name == output.name) {
            return Err(format!("there are two outputs named {}", output.name));
        }
    }
    Ok(())
}

/// The smallest and largest scale a slot's avatar may have.
pub const SCALE_RANGE: (f32, f32) = (0.2, 3.0);

/// How one slot's avatar looks, on every output.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlotLook {
    /// Its size against the performer's (0.2..=3): a child and an adult on the same model. It
    /// grows from where the performer stands on the floor.
    pub scale: f32,
    /// Moved from where the performer is, stage metres (each within ±10).
    pub offset_m: [f32; 3],
    /// Multiplies the model's colours (white leaves them as they are).
    pub tint: Srgb,
    /// The slot's number over the avatar's head (an operator's aid the audience does not see
    /// unless wanted).
    pub label: bool,
}

impl Default for SlotLook {
    fn default() -> Self {
        Self {
            scale: 1.0,
            offset_m: [0.0; 3],
            tint: [255; 3],
            label: false,
        }
    }
}

impl SlotLook {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), String> {
        check_range(
            "the avatar's scale",
            self.scale,
            SCALE_RANGE.0,
            SCALE_RANGE.1,
        )?;
        for (axis, value) in ["x", "y", "z"].iter().zip(self.offset_m) {
            check_range(&format!("the avatar's offset {axis}"), value, -10.0, 10.0)?;
        }
        Ok(())
    }
}

/// Linear light 0..1 as an sRGB-encoded value 0..1 (the inverse of [`linear_from_srgb`], as the
/// shaders' `srgb_from_linear`), for a clear colour or a texture's mip levels.
pub fn srgb_from_linear(linear: f32) -> f32 {
    let c = linear.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// A colour byte into linear light, as the shaders take colours.
pub fn linear_from_srgb(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_is_a_valid_framing() {
        for preset in FramingPreset::ALL {
            assert_eq!(preset.framing().validate(), Ok(()), "{preset:?}");
        }
    }

    #[test]
    fn hostile_framings_are_refused_with_a_sentence() {
        let good = Framing::default();
        let cases: Vec<(Framing, &str)> = vec![
            (
                Framing {
                    eye_m: [f32::NAN, 1.0, 1.0],
                    ..good
                },
                "camera's x",
            ),
            (
                Framing {
                    projection: Projection::Perspective { fov_y_deg: 0.0 },
                    ..good
                },
                "field of view",
            ),
            (
                Framing {
                    projection: Projection::Orthographic {
                        height_m: f32::INFINITY,
                    },
                    ..good
                },
                "flat view",
            ),
            (
                Framing {
                    target_m: good.eye_m,
                    ..good
                },
                "10 cm",
            ),
            (
                Framing {
                    eye_m: [0.0, 9.0, 0.0],
                    target_m: [0.0, 0.0, 0.0],
                    ..good
                },
                "straight down",
            ),
            (
                Framing {
                    aspect: Some(0.0),
                    ..good
                },
                "aspect",
            ),
            (
                Framing {
                    safe_area: 0.2,
                    ..good
                },
                "safe area",
            ),
        ];
        for (framing, words) in cases {
            let error = framing.validate().err().unwrap_or_default();
            assert!(error.contains(words), "{framing:?}: {error:?}");
        }
    }

    #[test]
    fn the_viewport_keeps_the_aspect_inside_the_safe_area() {
        let framing = Framing {
            aspect: Some(16.0 / 9.0),
            safe_area: 0.9,
            ..Framing::default()
        };
        // A 4:3 projector: bars above and below.
        let [x, y, w, h] = framing.viewport(1024, 768);
        assert!((w - 1024.0 * 0.9).abs() < 0.01, "{w}");
        assert!((w / h - 16.0 / 9.0).abs() < 1e-3);
        assert!((x - (1024.0 - w) / 2.0).abs() < 0.01 && y > 768.0 * 0.05);
        // A tall output: the width bounds it.
        let [_, _, w, h] = framing.viewport(500, 2000);
        assert!((w - 450.0).abs() < 0.01 && (w / h - 16.0 / 9.0).abs() < 1e-3);
        // No aspect: the whole output.
        assert_eq!(
            Framing::default().viewport(640, 480),
            [0.0, 0.0, 640.0, 480.0]
        );
    }

    #[test]
    fn the_default_key_light_is_the_stage_s_old_light() {
        let toward = Lights::default().key.toward_light();
        let old = [0.4f32, 0.9, 0.6];
        let length = old.iter().map(|v| v * v).sum::<f32>().sqrt();
        for (a, b) in toward.iter().zip(old) {
            assert!((a - b / length).abs() < 2e-3, "{toward:?}");
        }
    }

    #[test]
    fn outputs_keep_main_first_unique_names_and_at_most_eight() {
        let mut outputs = StageOutputs::default();
        assert_eq!(outputs.validate(), Ok(()));
        let side = StageOutput::named("side");
        assert_eq!(outputs.set(side.clone()), Ok(()));
        let mut wide = side.clone();
        wide.framing = FramingPreset::Wide.framing();
        assert_eq!(outputs.set(wide.clone()), Ok(()));
        assert_eq!(outputs.all().len(), 2);
        assert_eq!(outputs.for_page("side"), (wide, None));
        let (shown, why) = outputs.for_page("back");
        assert_eq!(shown.name, MAIN_OUTPUT);
        assert!(why.unwrap_or_default().contains("no output \"back\""));
        assert!(outputs.remove(MAIN_OUTPUT).is_err());
        assert!(outputs.remove("back").is_err());
        for i in 0..6 {
            assert_eq!(outputs.set(StageOutput::named(&format!("o{i}"))), Ok(()));
        }
        let full = outputs.clone();
        assert!(outputs.set(StageOutput::named("ninth")).is_err());
        assert_eq!(outputs, full, "a refused output changes nothing");
        assert_eq!(outputs.remove("side"), Ok(()));
        assert_eq!(outputs.all().len(), 7);
        let twice = [side.clone(), side];
        assert!(
            validate_outputs_in_cue(&twice)
                .err()
                .unwrap_or_default()
                .contains("two outputs")
        );
    }

    #[test]
    fn slot_looks_out_of_range_are_refused() {
        for scale in [0.0, 1000.0, f32::NAN, -1.0] {
            let look = SlotLook {
                scale,
                ..SlotLook::default()
            };
            assert!(look.validate().is_err(), "{scale}");
        }
        let far = SlotLook {
            offset_m: [0.0, 0.0, 11.0],
            ..SlotLook::default()
        };
        assert!(
            far.validate()
                .err()
                .unwrap_or_default()
                .contains("offset z")
        );
        assert_eq!(SlotLook::default().validate(), Ok(()));
    }

    #[test]
    fn linear_light_encodes_back_to_its_byte() {
        for byte in 0..=255u8 {
            let back = (srgb_from_linear(linear_from_srgb(byte)) * 255.0).round();
            assert_eq!(back, f32::from(byte));
        }
        assert_eq!(srgb_from_linear(-1.0), 0.0);
        assert!((srgb_from_linear(2.0) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn srgb_bytes_become_linear_light() {
        assert_eq!(linear_from_srgb(0), 0.0);
        assert!((linear_from_srgb(255) - 1.0).abs() < 1e-6);
        assert!((linear_from_srgb(188) - 0.5).abs() < 0.01);
    }
}
