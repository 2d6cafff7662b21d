//! The stage page: draws the newest frame on every animation frame as the show says for its
//! output (`?output=`: camera, background, light, slots; each slot's model, look, skeleton view,
//! label), fading over a GO's time, and reports its figures to the bridge and to
//! `window.kehastusStage`. What to draw is decided by `stage_look` and `draw_plan`; this is the
//! page's glue.

use std::cell::RefCell;
use std::rc::Rc;

use glam::Vec2;
use shared::Role;
use shared::avatar::feet::sole_height_m;
use shared::avatar::mannequin::mannequin_glb;
use shared::avatar::retarget::performer_leg_m;
use shared::protocol::ClientStats;
use shared::{SlotFrame, StageFrame};
use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;

use crate::draw_plan::{self, PageView};
use crate::frame_times::FrameTimes;
use crate::interpolate::{FrameHistory, Sample, Timing};
use crate::scene;
use crate::slot_pose::{Colours, Footing, SlotFeet, pose_slot_model};
use crate::stage_figures::{Figure, StageFigures};
use crate::stage_look::{Look, LookFade, TargetLook};
use crate::stage_models::{self, SlotModel};
use shared::look::MAIN_OUTPUT;
use shared::names::validate_output_name;

use super::gpu::{Backend, Renderer};
use super::link::Link;
use super::page;
use super::stage_files::{Decoded, Followed, Loaded as _, LoadedModel, LoadedSet};
use crate::model_fade::{Dissolve, ModelFade};
use crate::render::{AvatarDraw, PosedMesh, StageView, scenery_draws};

/// Starts the stage in the canvas with id `canvas_id`, drawn with `backend` (`webgpu` or
/// `webgl2`, which the page chose: www/stage.js); labels go into the element `labels_id`.
#[wasm_bindgen]
pub async fn start_stage(
    canvas_id: String,
    labels_id: String,
    backend: String,
) -> Result<(), JsValue> {
    page::init_logging();
    let backend = Backend::parse(&backend)?;
    let (document, canvas) = page::canvas(&canvas_id)?;
    let labels_root = document
        .get_element_by_id(&labels_id)
        .ok_or_else(|| format!("no element #{labels_id}"))?;
    let (width, height) = page::backing_store_size(&canvas);
    canvas.set_width(width);
    canvas.set_height(height);
    let mut renderer = Renderer::new(canvas.clone(), backend).await?;
    // The default avatar, generated and read back through the same loader as any model.
    let decoded = Rc::default();
    let default_model =
        LoadedModel::load(&mut renderer, &mannequin_glb([0.5; 3]), ("", 0), &decoded)?;
    log::info!("stage drawing with {}", backend.name());
    let problems_box = document.create_element("div")?;
    problems_box.set_id("stage-problems");
    labels_root.append_child(&problems_box)?;

    let mut labels = Vec::new();
    for index in 0..shared::SLOT_COUNT {
        let label = document.create_element("div")?;
        label.set_class_name(&format!("slot-label slot-{}", index + 1));
        label.set_text_content(Some(&(index + 1).to_string()));
        labels_root.append_child(&label)?;
        labels.push(label.dyn_into::<web_sys::HtmlElement>()?);
    }

    let name = page::query_param("name").unwrap_or_else(|| "stage".to_owned());
    let role = if page::query_param("preview").is_some() {
        Role::Preview
    } else {
        Role::Stage
    };
    // ?view=avatars (default), skeleton, or both.
    let view = page::query_param("view").unwrap_or_default();
    // ?timing=predict (default) or delay.
    let mut problems = Vec::new();
    let timing = match page::query_param("timing") {
        None => Timing::default(),
        Some(text) => Timing::parse(&text).unwrap_or_else(|| {
            problems.push(format!(
                "timing={text} is neither predict nor delay: predicting"
            ));
            Timing::default()
        }),
    };
    // ?output=side: one of the show's outputs (its camera, background, light, slots).
    let output = match page::query_param("output") {
        None => MAIN_OUTPUT.to_owned(),
        Some(name) => match validate_output_name(&name) {
            Ok(()) => name,
            Err(why) => {
                problems.push(format!("{why}: showing {MAIN_OUTPUT:?}"));
                MAIN_OUTPUT.to_owned()
            }
        },
    };
    let app = Rc::new(RefCell::new(StageApp {
        default_model,
        models: Followed::default(),
        sets: Followed::default(),
        decoded,
        next_generation: 1,
        show_revision: None,
        page_problems: problems,
        problems: Vec::new(),
        timing,
        problems_box: problems_box.dyn_into::<web_sys::HtmlElement>()?,
        renderer,
        canvas,
        labels,
        labels_shown: std::cell::Cell::new(0),
        link: Link::new(role, name, None, None),
        history: FrameHistory::default(),
        output,
        output_problem: None,
        look_fade: LookFade::default(),
        look: None,
        view: PageView {
            avatars: view != "skeleton",
            skeleton: view == "skeleton" || view == "both",
        },
        counters: Counters::default(),
        feet: Default::default(),
        fades: Default::default(),
    }));
    run_animation_loop(move |now_ms| app.borrow_mut().frame(now_ms));
    Ok(())
}

/// Why a set is not drawn when the bridge does not list it.
const SET_NOT_LISTED: &str = "it is not in the bridge's sets library";

struct StageApp {
    default_model: LoadedModel,
    models: Followed<LoadedModel>,
    sets: Followed<LoadedSet>,
    decoded: Decoded,
    next_generation: u64,
    show_revision: Option<u64>,
    problems: Vec<String>,
    /// What is wrong with the page's own address, always among the problems.
    page_problems: Vec<String>,
    timing: Timing,
    problems_box: web_sys::HtmlElement,
    renderer: Renderer,
    canvas: web_sys::HtmlCanvasElement,
    labels: Vec<web_sys::HtmlElement>,
    /// How many labels the last refresh showed.
    labels_shown: std::cell::Cell<usize>,
    link: Link,
    history: FrameHistory,
    /// The output this page shows (`?output=`, `main` without).
    output: String,
    /// Why it shows another, if it does.
    output_problem: Option<String>,
    look_fade: LookFade,
    /// The look of the last refresh.
    look: Option<Look>,
    view: PageView,
    counters: Counters,
    feet: [SlotFeet; shared::SLOT_COUNT],
    /// Each slot's model over time (a crossfade when it changes).
    fades: [ModelFade; shared::SLOT_COUNT],
}

/// The avatars of one refresh, posed.
struct Posed {
    meshes: Vec<PosedMesh>,
    shadows: Vec<crate::render::ContactShadow>,
    /// Which slots they are.
    slots: Vec<usize>,
}

/// Rates measured over the last whole second.
#[derive(Default)]
struct Counters {
    frames_drawn: u64,
    window_start_ms: f64,
    drawn_in_window: u32,
    received_at_window_start: u64,
    drawn_per_s: f32,
    received_per_s: f32,
    newest_frame_at_ms: f64,
    newest_frame_age_ms: f32,
    last_stats_sent_ms: f64,
    last_export_ms: f64,
    avatars_drawn: usize,
    /// Which slots' avatars were drawn in the last frame.
    drawn_slots: Vec<usize>,
    avatar_meshes_drawn: usize,
    frame_times: FrameTimes,
    textures_decoded: u32,
    last_ping_ms: f64,
    /// Sensor-to-screen latencies of the refreshes since the last report: sum and count.
    latency_sum_ms: f64,
    latency_count: u32,
    /// The mean of the last report's refreshes.
    sensor_to_screen_ms: Option<f32>,
    /// Whether the look is fading (a GO under way).
    fading: bool,
    /// The background drawn, linear RGB top and bottom.
    background: [[f32; 3]; 2],
    /// The set drawn in the last frame.
    set_drawn: Option<String>,
    /// Whether the last frame went through the output's projection, and its test pattern.
    mapped: bool,
    test_pattern: Option<&'static str>,
}

impl StageApp {
    fn frame(&mut self, now_ms: f64) {
        let work_started_ms = page::now_ms();
        if self.link.poll(now_ms) {
            self.counters.newest_frame_at_ms = now_ms;
            if let Some(frame) = self.link.latest.clone() {
                self.history.push(frame, now_ms);
            }
        }
        self.follow_show();
        // The bridge's clock, so that the page can say how old what it draws is: four pings a
        // second for the first five seconds (the fastest answer of the last eight counts), one
        // a second after.
        let ping_every_ms = if now_ms < 5_000.0 { 250.0 } else { 1000.0 };
        if now_ms - self.counters.last_ping_ms >= ping_every_ms {
            self.counters.last_ping_ms = now_ms;
            self.link.send_ping();
        }
        // What to draw now, as the page's timing says.
        let sample = self.history.sample(now_ms, self.timing);
        let shown_bridge_micros = sample.as_ref().map(|s| s.shown_bridge_micros);
        let shown = sample.map(|Sample { frame, .. }| frame);
        let show = self.link.show.clone().unwrap_or_default();
        let (width, height) = page::backing_store_size(&self.canvas);
        if (width, height) != self.renderer.size() {
            self.canvas.set_width(width);
            self.canvas.set_height(height);
            self.renderer.resize(width, height);
        }
        // This output's look now (faded toward the show's over the last GO's time), and what
        // each slot draws with it.
        let (output, output_problem) = show.stage_outputs.for_page(&self.output);
        // Only the bridge's show counts: before it arrives there is no output to miss, and its
        // first look (a page opened mid-show) is shown at once, not faded to.
        if self.link.show.is_some() {
            self.output_problem = output_problem;
            self.look_fade
                .aim(TargetLook::of(&show, &output), show.cues.fade_s, now_ms);
        }
        let look = self
            .look_fade
            .at(now_ms)
            .unwrap_or_else(|| Look::reached(&TargetLook::of(&show, &output)));
        let plan = shown
            .as_ref()
            .map(|f| draw_plan::plan(&show, &look, f, self.view))
            .unwrap_or_default();
        let planned = |keep: &dyn Fn(&draw_plan::SlotDraw) -> bool| {
            shown.as_ref().map(|f| {
                only_slots(f, |s| {
                    plan.iter()
                        .any(|d| d.index == usize::from(s.index) && keep(d))
                })
            })
        };
        // Every drawn slot's joints (counted for the page's figures), labels where the plan
        // asks, moved with their avatars; cubes and lines drawn for skeletons only.
        let mut draw = planned(&|_| true)
            .as_ref()
            .map(scene::skeleton_scene)
            .unwrap_or_default();
        draw.labels.retain(|label| {
            plan.iter()
                .any(|d| d.index == usize::from(label.slot_index) && d.label)
        });
        for label in &mut draw.labels {
            let hips = shown
                .as_ref()
                .and_then(|f| f.slots.get(usize::from(label.slot_index)))
                .and_then(|s| s.pose.as_ref())
                .map(|p| p.hips_position_m);
            let drawn = plan
                .iter()
                .find(|d| d.index == usize::from(label.slot_index));
            if let (Some(hips), Some(drawn)) = (hips, drawn) {
                label.anchor_m = drawn
                    .stage_from_performer(hips)
                    .transform_point3(label.anchor_m);
            }
        }
        let skeleton = scene::SceneDraw {
            labels: Vec::new(),
            ..planned(&|d| d.skeleton)
                .as_ref()
                .map(scene::skeleton_scene)
                .unwrap_or_default()
        };
        // Each slot's model, crossfading from the one it drew when that changes.
        for (index, fade) in self.fades.iter_mut().enumerate() {
            let asked = show.slots[index].model.as_deref();
            let ready = ModelFade::ready(asked, &self.models.files.slot(&show, index));
            fade.update(ready, show.cues.fade_s, now_ms);
        }
        let Posed {
            meshes: posed,
            shadows,
            slots: drawn_slots,
        } = self.pose_avatars(&plan, shown.as_ref(), &look, now_ms);
        let slots_drawn = drawn_slots.len();
        let avatars: Vec<AvatarDraw<'_>> = posed.iter().map(PosedMesh::draw).collect();
        // The set, as much of it as the look has (a change of set fades through none).
        let scenery = match look
            .set
            .as_deref()
            .map(|name| self.sets.files.file(name, SET_NOT_LISTED))
        {
            Some(SlotModel::Model(set)) => {
                scenery_draws(&set.scene, &set.gpu.meshes, look.set_weight)
            }
            _ => Vec::new(),
        };
        self.counters.set_drawn = (!scenery.is_empty()).then(|| look.set.clone()).flatten();
        let stage_view = StageView::from_look(&look, (width, height), shadows);
        let pattern = output.test_pattern.map(|p| (p, output.name.as_str()));
        self.counters.mapped = pattern.is_some() || !output.projection.is_identity();
        self.counters.test_pattern = output.test_pattern.map(|p| p.name());
        if self.renderer.render(
            &stage_view,
            &skeleton,
            &scenery,
            &avatars,
            &output.projection,
            pattern,
        ) {
            self.counters.avatars_drawn = slots_drawn;
            self.counters.drawn_slots = drawn_slots;
            self.counters.avatar_meshes_drawn = avatars.len();
            self.counters.frames_drawn += 1;
            self.counters.drawn_in_window += 1;
            self.counters.newest_frame_age_ms = (now_ms - self.counters.newest_frame_at_ms) as f32;
            if let (Some(offset), Some(shown)) =
                (self.link.clock.offset_micros(), shown_bridge_micros)
                && shown > 0.0
            {
                let bridge_now = super::link::page_micros() as f64 + offset as f64;
                self.counters.latency_sum_ms += (bridge_now - shown) / 1000.0;
                self.counters.latency_count += 1;
            }
        }
        self.counters.fading = self.look_fade.fading(now_ms);
        self.counters.background = look.background;
        self.look = Some(look);
        self.place_labels(&draw, &output);
        self.counters
            .frame_times
            .push((page::now_ms() - work_started_ms) as f32);
        self.tick_counters(now_ms, &draw);
    }

    /// Every planned avatar posed (each slot's model, crossfading, feet held), with its shadow.
    fn pose_avatars(
        &mut self,
        plan: &[draw_plan::SlotDraw],
        shown: Option<&StageFrame>,
        look: &Look,
        now_ms: f64,
    ) -> Posed {
        let mut posed: Vec<PosedMesh> = Vec::new();
        let mut shadows = Vec::new();
        let mut drawn_slots = Vec::new();
        for drawn in plan.iter().filter(|d| d.avatar) {
            let Some(slot) = shown.and_then(|f| f.slots.get(drawn.index)) else {
                continue;
            };
            let (Some(pose), Some(joints)) = (slot.pose.as_ref(), slot.joints.as_ref()) else {
                continue;
            };
            let index = drawn.index;
            shadows.extend(drawn.shadow(pose.hips_position_m, look.shadows));
            drawn_slots.push(index);
            let t_micros = (now_ms * 1000.0).max(0.0) as u64;
            for (model, dissolve) in self.fades[index].drawn(now_ms) {
                let (loaded, colours) = match model.as_deref() {
                    None => (&self.default_model, Colours::Slot),
                    Some(name) => match self.models.files.ready(name) {
                        Some(loaded) => (loaded, Colours::Own),
                        None => continue, // Freed meanwhile: only ever for a frame.
                    },
                };
                // A planted foot is held where it was planted (for one performer on one model:
                // the one coming in; the one leaving a crossfade goes without).
                let lock = (!matches!(dissolve, Dissolve::Out(_))).then(|| {
                    let key = (
                        slot.tracking_id.unwrap_or(0),
                        loaded.gpu.generation,
                        colours == Colours::Own,
                    );
                    self.feet[index].update(key, t_micros, joints)
                });
                let footing = Footing {
                    leg_m: performer_leg_m(joints),
                    sole_m: sole_height_m(joints),
                    lock,
                };
                let parts = pose_slot_model(&loaded.model, drawn, pose, footing, colours);
                posed.extend(PosedMesh::of_parts(
                    parts,
                    &loaded.gpu.meshes,
                    drawn.visibility,
                    dissolve,
                ));
            }
        }
        Posed {
            meshes: posed,
            shadows,
            slots: drawn_slots,
        }
    }

    /// Puts each drawn slot's label over its avatar: where the camera puts its anchor, then
    /// where the output's projection moves that point of the picture (none over a pattern).
    fn place_labels(&self, draw: &scene::SceneDraw, output: &shared::look::StageOutput) {
        let css_size = Vec2::new(
            self.canvas.client_width() as f32,
            self.canvas.client_height() as f32,
        );
        let mut shown = 0;
        for (index, label) in self.labels.iter().enumerate() {
            let style = label.style();
            let placed = self.look.as_ref().and_then(|look| {
                let at = draw
                    .labels
                    .iter()
                    .find(|l| usize::from(l.slot_index) == index)?;
                // The picture's own rectangle in CSS pixels, mirrored as it is drawn.
                let [x, y, w, h] = look
                    .framing
                    .viewport(css_size.x.max(1.0) as u32, css_size.y.max(1.0) as u32);
                let inside = look.camera.project(at.anchor_m, Vec2::new(w, h))?;
                let inside_x = if look.mirror { w - inside.x } else { inside.x };
                if output.test_pattern.is_some() {
                    return None;
                }
                let picture = Vec2::new(x + inside_x, y + inside.y) / css_size.max(Vec2::ONE);
                let raster = output
                    .projection
                    .raster_from_picture(picture.as_dvec2())
                    .as_vec2();
                Some((raster * css_size, at.opacity))
            });
            match placed {
                Some((at, opacity)) => {
                    shown += 1;
                    style.set_property("display", "block").ok();
                    style
                        .set_property("transform", &format!("translate({}px, {}px)", at.x, at.y))
                        .ok();
                    style.set_property("opacity", &opacity.to_string()).ok();
                }
                None => {
                    style.set_property("display", "none").ok();
                }
            }
        }
        self.labels_shown.set(shown);
    }

    fn tick_counters(&mut self, now_ms: f64, draw: &scene::SceneDraw) {
        let c = &mut self.counters;
        let window_ms = now_ms - c.window_start_ms;
        if window_ms >= 1000.0 {
            c.drawn_per_s = (f64::from(c.drawn_in_window) * 1000.0 / window_ms) as f32;
            // Counted from the link: several frames may arrive between two animation frames.
            let received = self.link.frames_received - c.received_at_window_start;
            c.received_per_s = (received as f64 * 1000.0 / window_ms) as f32;
            c.drawn_in_window = 0;
            c.frame_times.roll();
            c.received_at_window_start = self.link.frames_received;
            c.window_start_ms = now_ms;
        }
        if now_ms - c.last_stats_sent_ms >= 2000.0 {
            c.last_stats_sent_ms = now_ms;
            if c.latency_count > 0 {
                c.sensor_to_screen_ms =
                    Some((c.latency_sum_ms / f64::from(c.latency_count)) as f32);
            }
            c.latency_sum_ms = 0.0;
            c.latency_count = 0;
            let stats = ClientStats {
                frames_drawn_per_s: c.drawn_per_s,
                frames_received_per_s: c.received_per_s,
                newest_frame_age_ms: c.newest_frame_age_ms.max(0.0),
                reconnects: self.link.reconnects,
                backend: Some(self.renderer.backend().name().to_owned()),
                problems: self.problems.clone(),
                sensor_to_screen_ms: c.sensor_to_screen_ms,
                timing: Some(self.timing),
                output: Some(self.output.clone()),
            };
            self.link.send_stats(stats);
        }
        if now_ms - c.last_export_ms >= 250.0 {
            c.last_export_ms = now_ms;
            let figures = self.figures(draw, now_ms);
            let fields: Vec<(&str, JsValue)> = figures
                .entries()
                .into_iter()
                .map(|(name, figure)| {
                    let value = match figure {
                        Figure::Number(n) => JsValue::from_f64(n),
                        Figure::Text(text) => JsValue::from_str(&text),
                        Figure::Flag(flag) => JsValue::from_bool(flag),
                        Figure::Unknown => JsValue::NULL,
                    };
                    (name, value)
                })
                .collect();
            page::export("kehastusStage", &fields);
        }
    }

    /// The page's figures now.
    fn figures(&self, draw: &scene::SceneDraw, now_ms: f64) -> StageFigures {
        let c = &self.counters;
        let mut figures = StageFigures {
            backend: self.renderer.backend().name(),
            status: StageFigures::status_of(&self.link.status),
            frames_drawn: c.frames_drawn,
            frames_received: self.link.frames_received,
            frames_since_connect: self.link.frames_since_connect,
            drawn_per_s: c.drawn_per_s,
            received_per_s: c.received_per_s,
            cubes: draw.cubes.len(),
            avatars: c.avatars_drawn,
            drawn_slots: c.drawn_slots.clone(),
            avatar_meshes: c.avatar_meshes_drawn,
            reconnects: self.link.reconnects,
            slot_models: self.slot_models(),
            output: self.output.clone(),
            crossfades: self
                .fades
                .iter()
                .filter(|f| f.drawn(now_ms).len() > 1)
                .count(),
            set: c.set_drawn.clone(),
            mapped: c.mapped,
            test_pattern: c.test_pattern,
            fading: c.fading,
            background: c.background,
            labels_shown: self.labels_shown.get(),
            timing: self.timing.name(),
            sensor_to_screen_ms: c.sensor_to_screen_ms,
            problems: self.problems.clone(),
            textures_decoded: c.textures_decoded,
            frame_times: c.frame_times.summary,
            show_revision: self.show_revision,
            ..StageFigures::default()
        };
        figures.set_frame(self.link.latest.as_ref());
        figures.set_projection(self.look.as_ref().map(|l| l.camera.projection));
        figures
    }
}

impl StageApp {
    /// Fetches what a new show asks for, frees what it no longer uses, and reads fetched files.
    fn follow_show(&mut self) {
        let revision = self.link.show.as_ref().map(|s| s.revision);
        if revision != self.show_revision {
            self.show_revision = revision;
            self.models.files.look_again();
            self.sets.files.look_again();
        }
        if let Some(show) = self.link.show.as_ref() {
            // The models the show asks for and those a crossfade still draws; the set of this
            // output and the one a fade still draws.
            let kept = self.fades.iter().flat_map(ModelFade::kept);
            let wanted = stage_models::models_wanted(show, kept);
            let listing = stage_models::model_listing(show);
            self.models.follow(wanted, listing, &mut self.renderer);
            let (output, _) = show.stage_outputs.for_page(&self.output);
            let drawn = self.look.as_ref().and_then(|l| l.set.clone());
            let wanted = stage_models::sets_wanted(output.set, drawn);
            let listing = stage_models::set_listing(show);
            self.sets.follow(wanted, listing, &mut self.renderer);
        }
        let generation = &mut self.next_generation;
        self.models
            .read_arrived(&mut self.renderer, generation, &self.decoded);
        self.sets
            .read_arrived(&mut self.renderer, generation, &self.decoded);
        let decoded: Vec<_> = self.decoded.borrow_mut().drain(..).collect();
        for (name, generation, index, texture) in decoded {
            let renderer = &mut self.renderer;
            // The model or set of that name whose load this decode belongs to (none if it was
            // replaced or freed meanwhile).
            let target = match self.models.loaded_mut(&name, generation) {
                Some(target) => Some(target),
                None => self.sets.loaded_mut(&name, generation),
            };
            match (target, texture) {
                (Some((gpu, meshes)), Ok(texture)) => {
                    gpu.texture_decoded(renderer, meshes, index, &texture);
                    self.counters.textures_decoded += 1;
                }
                (Some(_), Err(reason)) => {
                    log::warn!("{name}: texture {index} is drawn as plain colour: {reason}");
                }
                (None, _) => {}
            }
        }
        let mut problems = self.page_problems.clone();
        problems.extend(self.output_problem.clone());
        if let Some(show) = self.link.show.as_ref() {
            problems.extend(self.models.files.problems(show));
            let (output, _) = show.stage_outputs.for_page(&self.output);
            if let Some(name) = &output.set
                && let SlotModel::Fallback(reason) = self.sets.files.file(name, SET_NOT_LISTED)
            {
                problems.push(format!(
                    "The set {name} cannot be shown ({reason}); the stage is drawn without it"
                ));
            }
        }
        if problems != self.problems {
            self.problems_box
                .set_text_content(Some(&problems.join("\n")));
            let display = if problems.is_empty() { "none" } else { "block" };
            self.problems_box
                .style()
                .set_property("display", display)
                .ok();
            self.problems = problems;
        }
    }

    /// What each slot draws, for tests: `default`, a model's name, or `fallback`.
    fn slot_models(&self) -> Vec<String> {
        let show = self.link.show.clone().unwrap_or_default();
        (0..shared::SLOT_COUNT)
            .map(|index| {
                if !show.slots[index].visible {
                    return "hidden".to_owned();
                }
                match self.models.files.slot(&show, index) {
                    SlotModel::Default => "default".to_owned(),
                    SlotModel::Fallback(_) => "fallback".to_owned(),
                    SlotModel::Model(_) => show.slots[index].model.clone().unwrap_or_default(),
                }
            })
            .collect()
    }
}

/// A copy of `frame` with the slots `keep` rejects emptied.
fn only_slots(frame: &StageFrame, keep: impl Fn(&SlotFrame) -> bool) -> StageFrame {
    let mut out = frame.clone();
    for slot in &mut out.slots {
        if !keep(slot) {
            *slot = SlotFrame::empty(slot.index);
        }
    }
    out
}

/// Calls `frame(now_ms)` on every animation frame, forever.
fn run_animation_loop(mut frame: impl FnMut(f64) + 'static) {
    type Callback = Closure<dyn FnMut(f64)>;
    let slot: Rc<RefCell<Option<Callback>>> = Rc::new(RefCell::new(None));
    let next = slot.clone();
    *slot.borrow_mut() = Some(Closure::new(move |now_ms: f64| {
        frame(now_ms);
        if let Some(callback) = next.borrow().as_ref() {
            request_animation_frame(callback);
        }
    }));
    if let Some(callback) = slot.borrow().as_ref() {
        request_animation_frame(callback);
    };
}

fn request_animation_frame(callback: &Closure<dyn FnMut(f64)>) {
    if let Some(window) = web_sys::window() {
        window
            .request_animation_frame(callback.as_ref().unchecked_ref())
            .ok();
    }
}
