//! The layout report the embedder asks for (`window.imulab.layoutReport()`): the top-level
//! panels of the frame, and what is laid out wrong: a panel outside the window or over
//! another, text outside the window, cut off at the side of what holds it, or over other text,
//! a 3D view's header or legend under the view's drawing.
//!
//! Made from what egui painted this frame (every text shape with its clip rectangle), the
//! rectangles the app's layout noted for its panels and the labels the 3D views noted
//! (`crate::render::painted`), so it needs no help from the panels; made only when asked for,
//! as it walks every shape.

use crate::bridge::{LayoutItem, LayoutReport};
use crate::screen::ScreenClass;

use super::ImulabApp;

/// Report at most this many problems (the first ones say enough).
const MAX_PROBLEMS: usize = 40;

/// Overlaps and overhangs smaller than this (points) are rounding, not layout.
const SLACK: f32 = 1.5;

/// A central area smaller than this (points, either way) leaves the view no room.
const MIN_CENTRAL: f32 = 80.0;

impl ImulabApp {
    /// Publish a layout report of this frame if the embedder asked for one.
    pub(super) fn publish_layout_report(&self, ctx: &egui::Context) {
        if self.bridge.take_layout_request() {
            self.bridge.publish_layout_report(layout_report(
                ctx,
                &self.panel_rects,
                self.frame_count,
            ));
        }
    }
}

/// The report of the frame just laid out in `ctx`, with the app's `panels` by name.
pub(super) fn layout_report(
    ctx: &egui::Context,
    panels: &[(&'static str, egui::Rect)],
    frame: u64,
) -> LayoutReport {
    let window = ctx.content_rect();
    let mut problems = Vec::new();
    let painted = crate::render::painted::this_pass(ctx);
    panel_problems(window, panels, &mut problems);
    text_problems(ctx, window, panels, &painted, &mut problems);
    drawing_problems(
        &painted,
        &crate::render::painted::drawings_this_pass(ctx),
        &mut problems,
    );
    problems.truncate(MAX_PROBLEMS);
    LayoutReport {
        frame,
        window: corners(window),
        screen: match ScreenClass::of(ctx) {
            ScreenClass::Phone => "phone",
            ScreenClass::Tablet => "tablet",
            ScreenClass::Desktop => "desktop",
        }
        .to_owned(),
        panels: panels
            .iter()
            .map(|(name, rect)| item((*name).to_owned(), *rect))
            .collect(),
        labels: painted.into_iter().map(|t| item(t.says, t.rect)).collect(),
        problems,
    }
}

fn corners(r: egui::Rect) -> [f32; 4] {
    [r.min.x, r.min.y, r.max.x, r.max.y]
}

fn item(what: String, rect: egui::Rect) -> LayoutItem {
    LayoutItem {
        what,
        rect: corners(rect),
    }
}

/// Whether `a` and `b` share more than a sliver.
fn overlap(a: egui::Rect, b: egui::Rect) -> bool {
    let i = a.intersect(b);
    i.width() > SLACK && i.height() > SLACK
}

fn panel_problems(
    window: egui::Rect,
    panels: &[(&'static str, egui::Rect)],
    problems: &mut Vec<LayoutItem>,
) {
    for (k, (name, rect)) in panels.iter().enumerate() {
        if !window.expand(SLACK).contains_rect(*rect) {
            problems.push(item(format!("panel {name} outside the window"), *rect));
        }
        if *name == "central" && (rect.width() < MIN_CENTRAL || rect.height() < MIN_CENTRAL) {
            problems.push(item(format!("panel {name} has no room"), *rect));
        }
        for (other, other_rect) in panels.iter().skip(k + 1) {
            // A panel drawn inside another (the info below the cloud) is part of it.
            let nested = rect.contains_rect(*other_rect) || other_rect.contains_rect(*rect);
            if !nested && overlap(*rect, *other_rect) {
                problems.push(item(
                    format!("panels {name} and {other} overlap"),
                    rect.intersect(*other_rect),
                ));
            }
        }
    }
}

/// A view's header or legend under the scene the view drew (a label anchored in 3D is over
/// the scene on purpose).
fn drawing_problems(
    painted: &[crate::render::painted::PaintedText],
    drawings: &[egui::Rect],
    problems: &mut Vec<LayoutItem>,
) {
    for t in painted.iter().filter(|t| t.fixed) {
        for d in drawings.iter().filter(|d| t.view.contains_rect(**d)) {
            if overlap(t.rect, *d) {
                problems.push(item(
                    format!("text {:?} under its view's drawing", t.says),
                    t.rect.intersect(*d),
                ));
            }
        }
    }
}

/// One painted row of text: what it says, where its glyphs are, what clips it.
struct Text {
    says: String,
    rect: egui::Rect,
    clip: egui::Rect,
    layer: egui::LayerId,
    /// The view a label painted into a view (not a widget's) belongs to: reaching beyond it at
    /// any side is a cut.
    view: Option<egui::Rect>,
}

/// The smallest of `panels` holding `clip`'s centre (`"window"` if none does): where a text is.
fn panel_of(panels: &[(&'static str, egui::Rect)], clip: egui::Rect) -> &'static str {
    panels
        .iter()
        .filter(|(_, r)| r.contains(clip.center()))
        .min_by(|a, b| a.1.area().total_cmp(&b.1.area()))
        .map_or("window", |(name, _)| name)
}

fn text_problems(
    ctx: &egui::Context,
    window: egui::Rect,
    panels: &[(&'static str, egui::Rect)],
    painted: &[crate::render::painted::PaintedText],
    problems: &mut Vec<LayoutItem>,
) {
    let (layers, canvases) = ctx.viewport(|v| {
        let widgets = &v.this_pass.widgets;
        let layers: Vec<egui::LayerId> = widgets.layer_ids().collect();
        // Views that draw freely (the 3D views, plots): they sense clicks and drags over a
        // sizeable area and clip their labels to it; a label cut at their edge is a drawing.
        let canvases: Vec<egui::Rect> = widgets
            .layers()
            .flat_map(|(_, w)| w.iter())
            .filter(|w| {
                w.sense.senses_click()
                    && w.sense.senses_drag()
                    && w.rect.width() > 40.0
                    && w.rect.height() > 40.0
            })
            .map(|w| w.rect)
            .collect();
        (layers, canvases)
    });
    let in_canvas = |clip: egui::Rect| canvases.iter().any(|c| c.expand(SLACK).contains_rect(clip));
    let mut texts = Vec::new();
    ctx.graphics(|g| {
        for layer in &layers {
            let Some(list) = g.get(*layer) else {
                continue;
            };
            for shape in list.all_entries() {
                let egui::Shape::Text(t) = &shape.shape else {
                    continue;
                };
                if t.angle != 0.0 || in_canvas(shape.clip_rect) {
                    continue;
                }
                // Row by row: a wrapped text's bounding box also covers what sits beside its
                // first and last rows.
                for row in &t.galley.rows {
                    let rect = row
                        .row
                        .visuals
                        .mesh_bounds
                        .translate(t.pos.to_vec2() + row.pos.to_vec2());
                    if rect.is_positive() {
                        texts.push(Text {
                            says: row.row.glyphs.iter().map(|g| g.chr).take(40).collect(),
                            rect,
                            clip: shape.clip_rect,
                            layer: *layer,
                            view: None,
                        });
                    }
                }
            }
        }
    });
    // The views' own labels, which the walk above leaves out with the rest of their drawing.
    texts.extend(painted.iter().map(|p| Text {
        says: p.says.clone(),
        rect: p.rect,
        clip: p.clip,
        layer: p.layer,
        view: Some(p.view),
    }));
    for t in &texts {
        let panel = panel_of(panels, t.clip);
        if let Some(side) = outside(t, window) {
            problems.push(item(
                format!("text {:?} outside the window ({side}; in {panel})", t.says),
                t.rect,
            ));
        } else if let Some(side) = cut(t) {
            problems.push(item(
                format!("text {:?} cut at the {side} (in {panel})", t.says),
                t.rect,
            ));
        }
    }
    let visible: Vec<(&Text, egui::Rect)> = texts
        .iter()
        .map(|t| (t, t.rect.intersect(t.clip).intersect(window)))
        .filter(|(_, r)| r.is_positive())
        .collect();
    for (k, (a, ra)) in visible.iter().enumerate() {
        for (b, rb) in visible.iter().skip(k + 1) {
            if a.layer == b.layer && overlap(*ra, *rb) {
                problems.push(item(
                    format!(
                        "texts {:?} and {:?} overlap (in {})",
                        a.says,
                        b.says,
                        panel_of(panels, a.clip)
                    ),
                    ra.intersect(*rb),
                ));
            }
        }
        if problems.len() > MAX_PROBLEMS {
            return;
        }
    }
}

/// The window edge `t` reaches beyond, where nothing inside the window clips it (its clip
/// rectangle reaches that edge too): text laid out off the screen.
fn outside(t: &Text, window: egui::Rect) -> Option<&'static str> {
    if t.rect.max.x > window.max.x + SLACK && t.clip.max.x >= window.max.x - SLACK {
        Some("right")
    } else if t.rect.min.x < window.min.x - SLACK && t.clip.min.x <= window.min.x + SLACK {
        Some("left")
    } else if t.rect.max.y > window.max.y + SLACK && t.clip.max.y >= window.max.y - SLACK {
        Some("bottom")
    } else if t.rect.min.y < window.min.y - SLACK && t.clip.min.y <= window.min.y + SLACK {
        Some("top")
    } else {
        None
    }
}

/// The side at which `t` is shown in part, cut by what clips it (a panel too narrow for it).
/// Only sideways for widgets: above and below, a scroll area shows its content in part by
/// design; a label painted into a view is cut at any side.
fn cut(t: &Text) -> Option<&'static str> {
    let shown = t.rect.intersect(t.clip);
    if !shown.is_positive() {
        return None;
    }
    let view = t.view.unwrap_or(t.clip);
    if t.rect.max.x > t.clip.max.x.min(view.max.x) + SLACK {
        Some("right")
    } else if t.rect.min.x < t.clip.min.x.max(view.min.x) - SLACK {
        Some("left")
    } else if t.view.is_some() && t.rect.max.y > view.max.y + SLACK {
        Some("bottom")
    } else if t.view.is_some() && t.rect.min.y < view.min.y - SLACK {
        Some("top")
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x0: f32, y0: f32, x1: f32, y1: f32) -> egui::Rect {
        egui::Rect::from_min_max(egui::pos2(x0, y0), egui::pos2(x1, y1))
    }

    #[test]
    fn panels_outside_the_window_or_over_each_other_are_problems() {
        let window = rect(0.0, 0.0, 400.0, 800.0);
        let mut problems = Vec::new();
        panel_problems(
            window,
            &[
                ("top_bar", rect(0.0, 0.0, 400.0, 30.0)),
                ("readouts", rect(0.0, 30.0, 250.0, 760.0)),
                ("side_right", rect(180.0, 30.0, 400.0, 760.0)),
                ("info", rect(200.0, 500.0, 400.0, 760.0)),
                ("central", rect(250.0, 30.0, 260.0, 760.0)),
                ("plots", rect(0.0, 600.0, 420.0, 760.0)),
            ],
            &mut problems,
        );
        let what: Vec<&str> = problems.iter().map(|p| p.what.as_str()).collect();
        assert!(
            what.contains(&"panels readouts and side_right overlap"),
            "{what:?}"
        );
        assert!(what.contains(&"panel central has no room"), "{what:?}");
        assert!(what.contains(&"panel plots outside the window"), "{what:?}");
        assert!(
            !what.iter().any(|w| w.contains("side_right and info")),
            "nested panels are fine: {what:?}"
        );
        assert!(!what.iter().any(|w| w.contains("top_bar")), "{what:?}");
    }

    #[test]
    fn text_off_the_window_or_cut_by_its_panel_is_a_problem_but_not_scrolled_text() {
        let window = rect(0.0, 0.0, 400.0, 800.0);
        let text = |r: egui::Rect, clip: egui::Rect| Text {
            says: "Settings".to_owned(),
            rect: r,
            clip,
            layer: egui::LayerId::background(),
            view: None,
        };
        // Beyond the right edge, clipped only by the window: off the screen.
        let off = text(rect(380.0, 5.0, 440.0, 20.0), window);
        assert_eq!(outside(&off, window), Some("right"));
        // Below a scroll area's viewport, which ends above the window's bottom: scrolled.
        let scrolled = text(
            rect(10.0, 790.0, 80.0, 820.0),
            rect(0.0, 30.0, 250.0, 760.0),
        );
        assert_eq!(outside(&scrolled, window), None);
        assert_eq!(cut(&scrolled), None);
        // Wider than its panel: cut at the right.
        let wide = text(
            rect(200.0, 40.0, 300.0, 55.0),
            rect(0.0, 30.0, 250.0, 760.0),
        );
        assert_eq!(cut(&wide), Some("right"));
        // A view's label over its top edge is cut; a widget's (scrolled) is not.
        let view = rect(300.0, 100.0, 400.0, 300.0);
        let mut over_top = text(rect(320.0, 95.0, 380.0, 110.0), view);
        assert_eq!(cut(&over_top), None);
        over_top.view = Some(view);
        assert_eq!(cut(&over_top), Some("top"));
    }
}
