//! Text painted into a 3D view, noted for the layout report.
//!
//! The layout report checks the text of egui's widgets; a 3D view paints its labels freely
//! inside its canvas, where a label cut at the edge can be part of the drawing (an axis
//! label turned out of view). The labels a view places on purpose (its header line, the
//! radius and field labels) are noted here as they are painted, so that the report checks
//! them like widget text: outside the window, cut by the canvas, over other text; and where a
//! view drew its scene, so that the report finds its header or legend under the drawing.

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
    /// A fixed text of its view (the header, the colour legend), which the view's scene must
    /// leave clear: a label anchored in 3D is drawn over the scene on purpose.
    pub fixed: bool,
}

/// The labels of one pass.
#[derive(Clone, Default)]
struct Noted {
    pass: u64,
    texts: Vec<PaintedText>,
    /// Where the views drew their scenes.
    drawings: Vec<egui::Rect>,
}

fn id() -> egui::Id {
    egui::Id::unique("imulab_painted_texts")
}

/// Note a label painted with `painter` over `rect` into the view `view`.
pub fn note(painter: &egui::Painter, view: egui::Rect, says: &str, rect: egui::Rect) {
    note_text(painter, view, says, rect, false);
}

/// [`note`] for a fixed text of the view (its header, its legend): the layout report finds it
/// wrong when the view's scene is drawn under it.
pub fn note_fixed(painter: &egui::Painter, view: egui::Rect, says: &str, rect: egui::Rect) {
    note_text(painter, view, says, rect, true);
}

/// Note that a view drew its scene (points, lines, meshes) into `rect`.
pub fn note_drawing(ctx: &egui::Context, rect: egui::Rect) {
    with_noted(ctx, |noted| noted.drawings.push(rect));
}

fn note_text(painter: &egui::Painter, view: egui::Rect, says: &str, rect: egui::Rect, fixed: bool) {
    let text = PaintedText {
        says: says.chars().take(40).collect(),
        rect,
        clip: painter.clip_rect(),
        view,
        layer: painter.layer_id(),
        fixed,
    };
    with_noted(painter.ctx(), |noted| noted.texts.push(text));
}

/// `add` applied to this pass's notes (last pass's cleared first).
fn with_noted(ctx: &egui::Context, add: impl FnOnce(&mut Noted)) {
    let pass = ctx.cumulative_pass_nr();
    ctx.data_mut(|d| {
        let noted = d.get_temp_mut_or_default::<Noted>(id());
        if noted.pass != pass {
            *noted = Noted {
                pass,
                ..Noted::default()
            };
        }
        add(noted);
    });
}

/// The labels noted in the pass being laid out.
pub fn this_pass(ctx: &egui::Context) -> Vec<PaintedText> {
    this_pass_notes(ctx).texts
}

/// Where the views drew their scenes in the pass being laid out.
pub fn drawings_this_pass(ctx: &egui::Context) -> Vec<egui::Rect> {
    this_pass_notes(ctx).drawings
}

fn this_pass_notes(ctx: &egui::Context) -> Noted {
    let pass = ctx.cumulative_pass_nr();
    ctx.data(|d| {
        d.get_temp::<Noted>(id())
            .filter(|n| n.pass == pass)
            .unwrap_or_default()
    })
}

/// Clear space kept around a label placed in a view (points).
pub const LABEL_MARGIN: f32 = 2.0;

/// Places a view's labels: each goes only where it is whole inside the view and clear of the
/// view's fixed texts (header, legend, hint) and of the labels placed before it, and is noted
/// for the layout report.
pub struct Placer<'a> {
    painter: &'a egui::Painter,
    view: egui::Rect,
    room: egui::Rect,
    taken: Vec<egui::Rect>,
}

impl<'a> Placer<'a> {
    /// A placer for the view `view`, with `taken` already covered.
    pub fn new(painter: &'a egui::Painter, view: egui::Rect, taken: Vec<egui::Rect>) -> Self {
        Self {
            painter,
            view,
            room: view.shrink(LABEL_MARGIN),
            taken,
        }
    }

    /// The painter the labels go to.
    pub fn painter(&self) -> &'a egui::Painter {
        self.painter
    }

    /// The view the labels are placed in.
    pub fn view(&self) -> egui::Rect {
        self.view
    }

    /// The size `text` takes at `size` points.
    pub fn extent(&self, text: &str, size: f32, color: egui::Color32) -> egui::Vec2 {
        self.painter
            .layout_no_wrap(text.to_owned(), egui::FontId::proportional(size), color)
            .size()
    }

    /// Mark `rect` as covered.
    pub fn take(&mut self, rect: egui::Rect) {
        self.taken.push(rect);
    }

    /// Paint `text` centred on the first of `at` where it fits; where it went, `None` if it
    /// fits nowhere.
    pub fn place(
        &mut self,
        at: &[egui::Pos2],
        text: &str,
        size: f32,
        color: egui::Color32,
    ) -> Option<egui::Rect> {
        let extent = self.extent(text, size, color);
        self.place_sized(at.iter().copied(), extent, text, size, color)
    }

    /// [`Self::place`] of a text whose extent is known, at the first of `at` where it fits.
    pub fn place_sized(
        &mut self,
        at: impl IntoIterator<Item = egui::Pos2>,
        extent: egui::Vec2,
        text: &str,
        size: f32,
        color: egui::Color32,
    ) -> Option<egui::Rect> {
        for p in at {
            let r = egui::Rect::from_center_size(p, extent);
            let clear = self.room.contains_rect(r)
                && !self
                    .taken
                    .iter()
                    .any(|t| t.expand(LABEL_MARGIN).intersects(r));
            if clear {
                super::label(self.painter, p, text, size, color);
                note(self.painter, self.view, text, r);
                self.taken.push(r);
                return Some(r);
            }
        }
        None
    }

    /// Paint `text` at its 3D anchor's screen point `p`, or as near as it fits: moved inside
    /// the view when it would be cut at an edge, else a line above or below; left out when
    /// none of those is clear (a label over another reads as neither).
    pub fn place_near(
        &mut self,
        p: egui::Pos2,
        text: &str,
        size: f32,
        color: egui::Color32,
    ) -> bool {
        let extent = self.extent(text, size, color);
        let half = extent / 2.0;
        let inside = if self.room.width() > extent.x && self.room.height() > extent.y {
            egui::pos2(
                p.x.clamp(self.room.left() + half.x, self.room.right() - half.x),
                p.y.clamp(self.room.top() + half.y, self.room.bottom() - half.y),
            )
        } else {
            p
        };
        let line = egui::vec2(0.0, extent.y + LABEL_MARGIN);
        self.place_sized(
            [
                inside,
                inside - line,
                inside + line,
                inside - 2.0 * line,
                inside + 2.0 * line,
            ],
            extent,
            text,
            size,
            color,
        )
        .is_some()
    }
}
