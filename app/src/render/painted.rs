//! Text painted into a 3D view, noted for the layout report.
//!
//! The layout report checks the text of egui's widgets; a 3D view paints its labels freely
//! inside its canvas, where a label cut at the edge can be part of the drawing (an axis
//! label turned out of view). The labels a view places on purpose (its header line, the
//! radius and field labels) are noted here as they are painted, so that the report checks
//! them like widget text: outside the window, cut by the canvas, over other text.

/// One painted label: what it says, where its glyphs are, what clips it.
#[derive(Clone, Debug, PartialEq)]
pub struct PaintedText {
    /// Its text (the first 40 characters).
    pub says: String,
    /// Its glyphs' rectangle.
    pub rect: egui::Rect,
    /// What clips it (the view, and a scroll area the view is in).
    pub clip: egui::Rect,
    /// The view it is painted into: a label reaching beyond it is cut.
    pub view: egui::Rect,
    /// The layer it is painted on.
    pub layer: egui::LayerId,
}

/// The labels of one pass.
#[derive(Clone, Default)]
struct Noted {
    pass: u64,
    texts: Vec<PaintedText>,
}

fn id() -> egui::Id {
    egui::Id::unique("imulab_painted_texts")
}

/// Note a label painted with `painter` over `rect` into the view `view`.
pub fn note(painter: &egui::Painter, view: egui::Rect, says: &str, rect: egui::Rect) {
    let pass = painter.ctx().cumulative_pass_nr();
    let text = PaintedText {
        says: says.chars().take(40).collect(),
        rect,
        clip: painter.clip_rect(),
        view,
        layer: painter.layer_id(),
    };
    painter.ctx().data_mut(|d| {
        let noted = d.get_temp_mut_or_default::<Noted>(id());
        if noted.pass != pass {
            noted.pass = pass;
            noted.texts.clear();
        }
        noted.texts.push(text);
    });
}

/// The labels noted in the pass being laid out.
pub fn this_pass(ctx: &egui::Context) -> Vec<PaintedText> {
    let pass = ctx.cumulative_pass_nr();
    ctx.data(|d| {
        d.get_temp::<Noted>(id())
            .filter(|n| n.pass == pass)
            .map(|n| n.texts)
            .unwrap_or_default()
    })
}
