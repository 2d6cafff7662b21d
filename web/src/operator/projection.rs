//! The Projection tab: per output, its picture's corners dragged on a picture of the projector's
//! raster (grid points and mask points too), nudged a pixel at a time, soft edges, masks, trim,
//! a test pattern on that output only, a lock, and the settings as JSON to copy and paste.
//! Every change is a `SetStageOutput` the bridge checks; while a point is dragged the panel
//! draws the moved picture at once and sends it each frame (the stage follows live).

use egui::{Color32, Pos2, Rect, Sense, Slider, Stroke, TextEdit, Vec2};
use glam::DVec2;
use shared::look::{MAIN_OUTPUT, StageOutput};
use shared::projection::{CornerPin, GridWarp, Mask, Projection, TestPattern};
use shared::show::{Command, ShowState};

use super::settings::slider_row;
use super::{Action, OperatorView};
use crate::texts::{Texts, tr};

/// A nudge's step: one pixel of a 1920 × 1080 raster, across and down.
const NUDGE: [f32; 2] = [1.0 / 1920.0, 1.0 / 1080.0];

/// A handle's radius, points: 44 across, a fingertip.
const HANDLE_RADIUS: f32 = 22.0;

/// How far past the raster a point may be dragged (the bridge's own bound is one raster).
const DRAG_REACH: f32 = 0.5;

/// A point the operator can drag or nudge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Handle {
    /// A corner of the pin (top-left, top-right, bottom-right, bottom-left).
    Corner(usize),
    /// A grid warp point, row by row.
    Grid(usize),
    /// A mask's point: which mask, which point.
    MaskPoint(usize, usize),
}

/// What the panel remembers between frames.
#[derive(Clone, Debug, Default, PartialEq)]
struct Editing {
    /// The output being set up.
    output: String,
    /// The point the nudge buttons move.
    selected: Option<Handle>,
    /// The projection being dragged, drawn ahead of the bridge's echo.
    draft: Option<Projection>,
    /// Settings pasted in.
    import: String,
    /// Why the pasted settings cannot be used.
    import_problem: Option<String>,
}

/// The Projection tab.
pub fn projection_ui(ui: &mut egui::Ui, view: &OperatorView, actions: &mut Vec<Action>) {
    let show = view.show.clone().unwrap_or_default();
    let id = ui.make_persistent_id("projection editing");
    let mut editing: Editing = ui.data_mut(|d| d.get_temp(id)).unwrap_or_default();
    if show.stage_outputs.get(&editing.output).is_none() {
        editing.output = MAIN_OUTPUT.to_owned();
        editing.draft = None;
        editing.selected = None;
    }
    let texts = &view.texts;
    output_choice_ui(ui, &show, &mut editing);
    if let Some(output) = show.stage_outputs.get(&editing.output).cloned() {
        ui.add_enabled_ui(view.can_set_up(), |ui| {
            output_ui(ui, texts, &output, &mut editing, actions);
        });
    }
    ui.data_mut(|d| d.insert_temp(id, editing));
}

fn output_choice_ui(ui: &mut egui::Ui, show: &ShowState, editing: &mut Editing) {
    ui.horizontal_wrapped(|ui| {
        for output in show.stage_outputs.all() {
            if ui
                .selectable_label(editing.output == output.name, &output.name)
                .clicked()
                && editing.output != output.name
            {
                editing.output.clone_from(&output.name);
                editing.draft = None;
                editing.selected = None;
            }
        }
    });
}

fn output_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    output: &StageOutput,
    editing: &mut Editing,
    actions: &mut Vec<Action>,
) {
    pattern_ui(ui, texts, output, actions);
    let mut locked = output.projection.locked;
    if ui
        .checkbox(&mut locked, tr!(texts, "projection-locked"))
        .changed()
    {
        // The lock alone changes: the bridge takes an unlock only on its own.
        let mut projection = output.projection.clone();
        projection.locked = locked;
        send(output, projection, actions);
        editing.draft = None;
    }
    if output.projection.locked {
        ui.label(tr!(texts, "projection-locked-note"));
    }
    ui.add_enabled_ui(!output.projection.locked, |ui| {
        let mut projection = editing
            .draft
            .clone()
            .unwrap_or_else(|| output.projection.clone());
        let before = projection.clone();
        ui.label(tr!(texts, "projection-raster"));
        let dragging = raster_ui(ui, texts, &mut projection, editing);
        nudge_ui(ui, texts, &mut projection, editing);
        shape_ui(ui, texts, &mut projection, editing);
        edges_ui(ui, texts, &mut projection);
        trim_ui(ui, texts, &mut projection);
        if projection != before && projection.validate().is_ok() {
            send(output, projection.clone(), actions);
        }
        editing.draft = dragging.then_some(projection);
        interchange_ui(ui, texts, output, editing, actions);
    });
}

/// Sends `output` with `projection`, if the bridge could take it.
fn send(output: &StageOutput, projection: Projection, actions: &mut Vec<Action>) {
    if projection.validate().is_err() {
        return;
    }
    actions.push(Action::Command(Command::SetStageOutput(Box::new(
        StageOutput {
            projection,
            ..output.clone()
        },
    ))));
}

fn pattern_ui(ui: &mut egui::Ui, texts: &Texts, output: &StageOutput, actions: &mut Vec<Action>) {
    ui.horizontal_wrapped(|ui| {
        ui.label(tr!(texts, "projection-pattern"));
        let choices = [
            (None, tr!(texts, "projection-pattern-off")),
            (
                Some(TestPattern::Grid),
                tr!(texts, "projection-pattern-grid"),
            ),
            (
                Some(TestPattern::Circles),
                tr!(texts, "projection-pattern-circles"),
            ),
            (
                Some(TestPattern::Ramps),
                tr!(texts, "projection-pattern-ramps"),
            ),
            (
                Some(TestPattern::Blend),
                tr!(texts, "projection-pattern-blend"),
            ),
        ];
        for (pattern, label) in choices {
            if ui
                .selectable_label(output.test_pattern == pattern, label)
                .clicked()
                && output.test_pattern != pattern
            {
                actions.push(Action::Command(Command::SetStageOutput(Box::new(
                    StageOutput {
                        test_pattern: pattern,
                        ..output.clone()
                    },
                ))));
            }
        }
    });
}

/// The raster, the picture as it lands on it, and a handle on every point; returns whether a
/// point is being dragged.
fn raster_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    projection: &mut Projection,
    editing: &mut Editing,
) -> bool {
    let width = ui.available_width().min(960.0) - 2.0 * HANDLE_RADIUS;
    let size = Vec2::new(width, width * 9.0 / 16.0);
    let (outer, painter) =
        ui.allocate_painter(size + Vec2::splat(2.0 * HANDLE_RADIUS), Sense::hover());
    let raster = Rect::from_min_size(outer.rect.min + Vec2::splat(HANDLE_RADIUS), size);
    let to_screen = |p: DVec2| raster.min + Vec2::new(p.x as f32, p.y as f32) * raster.size();
    let from_screen = |p: Pos2| {
        let f = (p - raster.min) / raster.size();
        DVec2::new(f64::from(f.x), f64::from(f.y))
    };
    painter.rect_filled(raster, 0.0, Color32::from_gray(30));
    painter.rect_stroke(
        raster,
        0.0,
        Stroke::new(1.0, Color32::from_gray(90)),
        egui::StrokeKind::Inside,
    );
    // The picture's lines, eighths each way, where the projection puts them.
    let line = |points: Vec<Pos2>, width: f32, colour: Color32| {
        painter.add(egui::Shape::line(points, Stroke::new(width, colour)));
    };
    for i in 0..=8 {
        let t = f64::from(i) / 8.0;
        let edge = i == 0 || i == 8;
        let (width, colour) = if edge {
            (3.0, Color32::from_rgb(120, 200, 255))
        } else {
            (1.0, Color32::from_rgb(70, 110, 150))
        };
        let across = (0..=32)
            .map(|k| to_screen(projection.raster_from_picture(DVec2::new(f64::from(k) / 32.0, t))))
            .collect();
        let down = (0..=32)
            .map(|k| to_screen(projection.raster_from_picture(DVec2::new(t, f64::from(k) / 32.0))))
            .collect();
        line(across, width, colour);
        line(down, width, colour);
    }
    for mask in &projection.masks {
        let mut points: Vec<Pos2> = mask
            .points
            .iter()
            .map(|[x, y]| to_screen(DVec2::new(f64::from(*x), f64::from(*y))))
            .collect();
        if let Some(first) = points.first().copied() {
            points.push(first);
        }
        line(points, 2.0, Color32::from_rgb(230, 90, 90));
    }

    // The handles: corners, grid points, mask points.
    let pin = projection.pin.raster_from_picture();
    let mut handles: Vec<(Handle, DVec2)> = projection
        .pin
        .corners
        .iter()
        .enumerate()
        .map(|(i, [x, y])| (Handle::Corner(i), DVec2::new(f64::from(*x), f64::from(*y))))
        .collect();
    if let Some(grid) = &projection.grid {
        for (i, [x, y]) in grid.points.iter().enumerate() {
            let raster_point = pin.map(DVec2::new(f64::from(*x), f64::from(*y)));
            handles.push((Handle::Grid(i), raster_point));
        }
    }
    for (m, mask) in projection.masks.iter().enumerate() {
        for (i, [x, y]) in mask.points.iter().enumerate() {
            handles.push((
                Handle::MaskPoint(m, i),
                DVec2::new(f64::from(*x), f64::from(*y)),
            ));
        }
    }
    let mut dragging = false;
    for (handle, at) in handles {
        let centre = to_screen(at);
        let area = Rect::from_center_size(centre, Vec2::splat(2.0 * HANDLE_RADIUS));
        let response = ui.interact(
            area,
            ui.scope_id()
                .with(("projection handle", handle_key(handle))), // not words: an id
            Sense::click_and_drag(),
        );
        let name = handle_name(texts, handle);
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, name.as_str()));
        if response.clicked() || response.drag_started() {
            editing.selected = Some(handle);
        }
        if response.dragged()
            && let Some(pointer) = response.interact_pointer_pos()
        {
            dragging = true;
            let reach = -f64::from(DRAG_REACH)..=1.0 + f64::from(DRAG_REACH);
            let to = from_screen(pointer)
                .clamp(DVec2::splat(*reach.start()), DVec2::splat(*reach.end()));
            let mut moved = projection.clone();
            move_to(&mut moved, handle, to);
            // A drag that would fold the picture stops at the last good place.
            if moved.validate().is_ok() {
                *projection = moved;
            }
        }
        let chosen = editing.selected == Some(handle);
        let (fill, radius) = match handle {
            Handle::Corner(_) => (Color32::from_rgb(255, 200, 60), 12.0),
            Handle::Grid(_) => (Color32::from_rgb(120, 200, 255), 8.0),
            Handle::MaskPoint(..) => (Color32::from_rgb(230, 90, 90), 8.0),
        };
        let ring = if chosen {
            Color32::WHITE
        } else {
            Color32::BLACK
        };
        painter.circle(centre, radius, fill, Stroke::new(2.0, ring));
    }
    dragging
}

/// What a handle is called (for a screen reader, and the tests that find it).
fn handle_name(texts: &Texts, handle: Handle) -> String {
    match handle {
        Handle::Corner(i) => {
            let key = [
                "projection-corner-top-left",
                "projection-corner-top-right",
                "projection-corner-bottom-right",
                "projection-corner-bottom-left",
            ][i.min(3)];
            texts.format(key, None)
        }
        Handle::Grid(i) => tr!(texts, "projection-grid-point", number = i + 1),
        Handle::MaskPoint(m, i) => {
            tr!(texts, "projection-mask-point", mask = m + 1, number = i + 1)
        }
    }
}

/// A key for a handle's widget id.
fn handle_key(handle: Handle) -> (u8, usize, usize) {
    match handle {
        Handle::Corner(i) => (0, i, 0),
        Handle::Grid(i) => (1, i, 0),
        Handle::MaskPoint(m, i) => (2, m, i),
    }
}

/// Where `handle` is now, raster fractions.
fn position(projection: &Projection, handle: Handle) -> Option<DVec2> {
    let point = |[x, y]: [f32; 2]| DVec2::new(f64::from(x), f64::from(y));
    match handle {
        Handle::Corner(i) => projection.pin.corners.get(i).copied().map(point),
        Handle::Grid(i) => {
            let grid = projection.grid.as_ref()?;
            let pinned = point(*grid.points.get(i)?);
            Some(projection.pin.raster_from_picture().map(pinned))
        }
        Handle::MaskPoint(m, i) => projection.masks.get(m)?.points.get(i).copied().map(point),
    }
}

/// Moves `handle` to the raster point `to` (a grid point through the pin's inverse).
fn move_to(projection: &mut Projection, handle: Handle, to: DVec2) {
    let value = [to.x as f32, to.y as f32];
    match handle {
        Handle::Corner(i) => {
            if let Some(corner) = projection.pin.corners.get_mut(i) {
                *corner = value;
            }
        }
        Handle::Grid(i) => {
            let Some(inverse) = projection.pin.raster_from_picture().inverse() else {
                return;
            };
            let pinned = inverse.map(to);
            if let Some(point) = projection.grid.as_mut().and_then(|g| g.points.get_mut(i)) {
                *point = [pinned.x as f32, pinned.y as f32];
            }
        }
        Handle::MaskPoint(m, i) => {
            if let Some(point) = projection
                .masks
                .get_mut(m)
                .and_then(|mask| mask.points.get_mut(i))
            {
                *point = value;
            }
        }
    }
}

fn nudge_ui(ui: &mut egui::Ui, texts: &Texts, projection: &mut Projection, editing: &Editing) {
    ui.horizontal_wrapped(|ui| {
        let Some(handle) = editing.selected else {
            ui.label(tr!(texts, "projection-none-chosen"));
            return;
        };
        let Some(at) = position(projection, handle) else {
            ui.label(tr!(texts, "projection-none-chosen"));
            return;
        };
        ui.label(tr!(texts, "projection-nudge"));
        let [dx, dy] = NUDGE.map(f64::from);
        for (key, step) in [
            ("projection-left", DVec2::new(-dx, 0.0)),
            ("projection-right", DVec2::new(dx, 0.0)),
            ("projection-up", DVec2::new(0.0, -dy)),
            ("projection-down", DVec2::new(0.0, dy)),
        ] {
            if ui.button(texts.format(key, None)).clicked() {
                let mut moved = projection.clone();
                move_to(&mut moved, handle, at + step);
                if moved.validate().is_ok() {
                    *projection = moved;
                }
            }
        }
    });
}

/// Reset of the corners, the grid warp's size, masks added and removed, their feather.
fn shape_ui(ui: &mut egui::Ui, texts: &Texts, projection: &mut Projection, editing: &mut Editing) {
    ui.horizontal_wrapped(|ui| {
        if ui.button(tr!(texts, "projection-reset-corners")).clicked() {
            projection.pin = CornerPin::default();
        }
        ui.label(tr!(texts, "projection-grid"));
        let current = projection.grid.as_ref().map(|g| (g.columns, g.rows));
        if ui
            .selectable_label(current.is_none(), tr!(texts, "projection-grid-off"))
            .clicked()
        {
            projection.grid = None;
            editing.selected = None;
        }
        for n in [3_u16, 5] {
            let label = tr!(texts, "projection-grid-size", columns = n, rows = n);
            if ui
                .selectable_label(current == Some((n, n)), label)
                .clicked()
                && current != Some((n, n))
            {
                projection.grid = GridWarp::at_rest(n, n).ok();
                editing.selected = None;
            }
        }
    });
    ui.horizontal_wrapped(|ui| {
        if ui.button(tr!(texts, "projection-add-mask")).clicked()
            && projection.masks.len() < shared::projection::MAX_MASKS
        {
            projection.masks.push(Mask {
                points: vec![[0.0, 0.8], [0.15, 0.8], [0.15, 1.0], [0.0, 1.0]],
                feather: 0.02,
            });
        }
        if ui
            .add_enabled(
                !projection.masks.is_empty(),
                egui::Button::new(tr!(texts, "projection-remove-mask")),
            )
            .clicked()
        {
            projection.masks.pop();
            editing.selected = None;
        }
    });
    if let Some(mask) = projection.masks.last_mut() {
        slider_row(
            ui,
            tr!(texts, "projection-mask-feather"),
            Slider::new(&mut mask.feather, 0.0..=shared::projection::MAX_FEATHER),
        );
    }
}

fn edges_ui(ui: &mut egui::Ui, texts: &Texts, projection: &mut Projection) {
    ui.label(tr!(texts, "projection-edges"));
    for (edge, key) in projection.edges.iter_mut().zip([
        "projection-edge-top",
        "projection-edge-right",
        "projection-edge-bottom",
        "projection-edge-left",
    ]) {
        slider_row(
            ui,
            texts.format(key, None),
            Slider::new(&mut edge.width, 0.0..=0.5),
        );
    }
    // One curve and one gamma for every side: two overlapping projectors must share them.
    let mut curve = projection.edges[0].curve;
    let mut gamma = projection.edges[0].gamma;
    slider_row(
        ui,
        tr!(texts, "projection-edge-curve"),
        Slider::new(&mut curve, 1.0..=8.0),
    );
    slider_row(
        ui,
        tr!(texts, "projection-edge-gamma"),
        Slider::new(&mut gamma, 1.0..=3.0),
    );
    for edge in &mut projection.edges {
        edge.curve = curve;
        edge.gamma = gamma;
    }
}

fn trim_ui(ui: &mut egui::Ui, texts: &Texts, projection: &mut Projection) {
    let trim = &mut projection.trim;
    ui.label(tr!(texts, "projection-trim"));
    slider_row(
        ui,
        tr!(texts, "projection-brightness"),
        Slider::new(&mut trim.brightness, 0.0..=2.0),
    );
    for (value, key) in
        trim.colour
            .iter_mut()
            .zip(["projection-red", "projection-green", "projection-blue"])
    {
        slider_row(ui, texts.format(key, None), Slider::new(value, 0.0..=2.0));
    }
    slider_row(
        ui,
        tr!(texts, "projection-black-lift"),
        Slider::new(&mut trim.black_lift, 0.0..=0.2),
    );
}

/// The projection as JSON (docs/PROTOCOL.md) to copy, and pasted JSON to use.
fn interchange_ui(
    ui: &mut egui::Ui,
    texts: &Texts,
    output: &StageOutput,
    editing: &mut Editing,
    actions: &mut Vec<Action>,
) {
    if ui.button(tr!(texts, "projection-export")).clicked()
        && let Ok(json) = serde_json::to_string_pretty(&output.projection)
    {
        ui.ctx().copy_text(json);
    }
    let label = ui.label(tr!(texts, "projection-import"));
    ui.add(
        TextEdit::multiline(&mut editing.import)
            .desired_rows(3)
            .desired_width(f32::INFINITY),
    )
    .labelled_by(label.id);
    if ui
        .add_enabled(
            !editing.import.trim().is_empty(),
            egui::Button::new(tr!(texts, "projection-import-use")),
        )
        .clicked()
    {
        let read = serde_json::from_str::<Projection>(&editing.import)
            .map_err(|err| err.to_string())
            .and_then(|p| p.validate().map(|()| p).map_err(|err| err.to_string()));
        match read {
            Ok(projection) => {
                send(output, projection, actions);
                editing.import.clear();
                editing.import_problem = None;
            }
            Err(why) => editing.import_problem = Some(why),
        }
    }
    if let Some(why) = &editing.import_problem {
        ui.colored_label(
            Color32::from_rgb(255, 120, 120),
            tr!(texts, "projection-import-problem", why = why.as_str()),
        );
    }
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;

    use super::super::Panel;
    use super::super::test_support::{harness, live_view};
    use super::*;

    fn sent(actions: &[Action]) -> Vec<StageOutput> {
        actions
            .iter()
            .filter_map(|a| match a {
                Action::Command(Command::SetStageOutput(output)) => {
                    Some(StageOutput::clone(output))
                }
                _ => None,
            })
            .collect()
    }

    #[test]
    fn a_pattern_is_shown_on_the_chosen_output_only() {
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            assert_eq!(show.stage_outputs.set(StageOutput::named("side")), Ok(()));
        }
        let mut h = harness(view, Panel::Projection, egui::vec2(1024.0, 2400.0));
        h.get_by_label("side").click();
        h.run();
        h.get_by_label("Circles").click();
        h.run();
        let outputs = sent(&h.state().actions);
        assert_eq!(outputs.len(), 1, "{:?}", h.state().actions);
        assert_eq!(outputs[0].name, "side");
        assert_eq!(outputs[0].test_pattern, Some(TestPattern::Circles));
    }

    #[test]
    fn a_dragged_corner_moves_the_picture_and_a_nudge_moves_it_one_pixel() {
        let mut h = harness(live_view(), Panel::Projection, egui::vec2(1024.0, 2400.0));
        h.run();
        let start = h.get_by_label("Top-left corner").rect().center();
        h.hover_at(start);
        h.run();
        h.drag_at(start);
        h.run();
        for step in 1..=3 {
            h.hover_at(start + Vec2::new(20.0, 10.0) * step as f32);
            h.run();
        }
        let to = start + Vec2::new(60.0, 30.0);
        h.drop_at(to);
        h.run();
        let outputs = sent(&h.state().actions);
        let last = outputs.last().expect("the drag sent the output");
        let [x, y] = last.projection.pin.corners[0];
        assert!(x > 0.03 && y > 0.02, "the corner moved in: {x}, {y}");
        assert_eq!(
            last.projection.pin.corners[1],
            [1.0, 0.0],
            "the others stay"
        );
        assert_eq!(last.validate(), Ok(()));
        assert!(
            outputs.len() >= 2,
            "the stage follows the drag, frame by frame"
        );

        // Chosen by the drag, the corner is nudged one pixel right, from where the show
        // (which this test's bridge never changed) has it.
        h.state_mut().actions.clear();
        h.get_by_label("Move right").click();
        h.run();
        let nudged = sent(&h.state().actions);
        let nudged = nudged.last().expect("a nudge sends");
        assert_eq!(nudged.projection.pin.corners[0], [NUDGE[0], 0.0]);
    }

    #[test]
    fn a_locked_projection_only_unlocks_and_bad_json_is_explained() {
        let mut view = live_view();
        if let Some(show) = view.show.as_mut() {
            let mut main = StageOutput::named(MAIN_OUTPUT);
            main.projection.locked = true;
            assert_eq!(show.stage_outputs.set(main), Ok(()));
        }
        let mut h = harness(view, Panel::Projection, egui::vec2(1024.0, 2400.0));
        h.run();
        assert!(h.query_by_label_contains("unlock").is_some());
        h.get_by_label("Locked").click();
        h.run();
        let outputs = sent(&h.state().actions);
        assert_eq!(outputs.len(), 1);
        assert!(!outputs[0].projection.locked);
        assert_eq!(
            outputs[0].projection.with_lock_of(&Projection::default()),
            Projection::default(),
            "nothing but the lock"
        );

        let mut h = harness(live_view(), Panel::Projection, egui::vec2(1024.0, 2400.0));
        h.get_by_label("Paste settings (JSON)").focus();
        h.run();
        h.get_by_label("Paste settings (JSON)")
            .type_text(r#"{"pin":{"corners":[[1,0],[0,0],[0,1],[1,1]]}}"#);
        h.run();
        h.get_by_label("Use these settings").click();
        h.run();
        assert!(sent(&h.state().actions).is_empty());
        assert!(h.query_by_label_contains("cannot be used").is_some());
    }
}
