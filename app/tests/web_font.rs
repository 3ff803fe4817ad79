//! The web build's font (`assets/fonts/Ubuntu-Light-subset.ttf.gz`, installed by
//! `platform/web.rs`) inflates to a TrueType font, and that font with egui's icon font behind it
//! (the web build's two fonts) has a glyph for every non-ASCII character the app's and core's
//! code can put on screen. A character outside the subset would be drawn as a box in the browser
//! only, where no other test looks at the glyphs.

use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use egui::epaint::text::{FontDefinitions, FontFamily, FontId, Fonts, TextOptions};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("app/ is inside the workspace")
        .to_path_buf()
}

fn inflated_subset() -> Vec<u8> {
    let gz = std::fs::read(workspace().join("assets/fonts/Ubuntu-Light-subset.ttf.gz"))
        .expect("the web font is in assets/fonts");
    let mut ttf = Vec::new();
    flate2::read::GzDecoder::new(gz.as_slice())
        .read_to_end(&mut ttf)
        .expect("the web font is gzip");
    ttf
}

/// Every `.rs` file under `dir`, recursively.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("source folder is readable") {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The non-ASCII characters of the code outside comments: in this code base those are the
/// strings drawn on screen (units, arrows, Greek letters, sub- and superscripts).
fn characters_in_code() -> BTreeSet<char> {
    let mut files = Vec::new();
    for dir in ["app/src", "core/src"] {
        rust_files(&workspace().join(dir), &mut files);
    }
    let mut chars = BTreeSet::new();
    for file in files {
        let text = std::fs::read_to_string(&file).expect("source is UTF-8");
        for line in text.lines() {
            let code = line.trim_start();
            if code.starts_with("//") {
                continue;
            }
            chars.extend(code.chars().filter(|c| !c.is_ascii()));
        }
    }
    chars
}

#[test]
fn the_web_font_inflates_to_the_subset_truetype_font() {
    let ttf = inflated_subset();
    // assets/fonts/README.md: 303,856 bytes; a TrueType file starts with version 1.0.
    assert_eq!(ttf.len(), 303_856);
    assert_eq!(ttf.get(..4), Some(&[0u8, 1, 0, 0][..]));
}

#[test]
fn the_web_fonts_draw_every_character_of_the_ui() {
    let mut definitions = FontDefinitions::empty();
    definitions.font_data.insert(
        "Ubuntu-Light".to_owned(),
        Arc::new(egui::FontData::from_owned(inflated_subset())),
    );
    let icons = FontDefinitions::default()
        .font_data
        .get("egui-icons")
        .cloned()
        .expect("egui's default fonts have the icon font");
    definitions.font_data.insert("egui-icons".to_owned(), icons);
    definitions.families.insert(
        FontFamily::Proportional,
        vec!["Ubuntu-Light".to_owned(), "egui-icons".to_owned()],
    );
    let mut fonts = Fonts::new(TextOptions::default(), definitions);
    let font = FontId::proportional(14.0);

    let mut chars = characters_in_code();
    // The filters' parameter documentation is drawn too (the filters panel's tooltips), from
    // doc comments the scan above skips.
    for spec in imulab_core::filter::FILTERS {
        let filter = imulab_core::filter::build_filter(
            spec.name,
            spec.needs.mag_required || spec.needs.mag_optional,
        )
        .expect("every registered filter builds");
        for p in filter.parameters() {
            let doc = imulab_app::panels::filters::doc_on_screen(p.doc);
            chars.extend(doc.chars().filter(|c| !c.is_ascii()));
            chars.extend(p.unit.chars().filter(|c| !c.is_ascii()));
        }
    }
    // The code has its µ, °, arrows and Greek letters; an empty set would mean the scan broke.
    assert!(chars.contains(&'µ') && chars.contains(&'°'), "{chars:?}");
    let missing: String = chars
        .iter()
        .filter(|&&c| !fonts.has_glyph(&font, c))
        .collect();
    assert!(
        missing.is_empty(),
        "characters in the code that the web font cannot draw: {missing:?}"
    );
}
