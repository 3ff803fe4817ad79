//! Reading the JSON export back (`imulab calibrate --json`, or any object with its keys).
//!
//! The text is parsed by `serde_json` into a [`Value`] and the keys are picked from it as the
//! export writes them: `hard_iron` (3 numbers) and `soft_iron` (3 rows of 3) are required;
//! `field_strength`, `model` and `units` are taken when they have the right type (a number, a
//! string) and left out otherwise, like `null`; other keys are ignored. Natively `serde_json`'s
//! `float_roundtrip` is on (`core/Cargo.toml`), so every number of an export reads back to the
//! `f64` that was written.

use super::{ExportError, ExportFormat, ImportedCalibration, malformed};
use nalgebra::{Matrix3, Vector3};
use serde_json::Value;

/// The calibration in a JSON export.
pub(super) fn json(text: &str) -> Result<ImportedCalibration, ExportError> {
    let malformed = |reason: String| malformed(ExportFormat::Json, reason);
    let value: Value = serde_json::from_str(text).map_err(|e| malformed(e.to_string()))?;
    let hard = value
        .get("hard_iron")
        .and_then(three_numbers)
        .ok_or_else(|| malformed("no \"hard_iron\": [x, y, z]".to_owned()))?;
    let soft_rows = value
        .get("soft_iron")
        .and_then(Value::as_array)
        .filter(|rows| rows.len() == 3)
        .and_then(|rows| rows.iter().map(three_numbers).collect::<Option<Vec<_>>>())
        .ok_or_else(|| malformed("no \"soft_iron\": 3 rows of 3 numbers".to_owned()))?;
    let text_of = |key: &str| value.get(key).and_then(Value::as_str).map(str::to_owned);
    Ok(ImportedCalibration {
        hard_iron: Vector3::from(hard),
        soft_iron: Matrix3::from_fn(|i, j| soft_rows[i][j]),
        field_strength: value.get("field_strength").and_then(Value::as_f64),
        model: text_of("model"),
        units: text_of("units"),
    })
}

/// An array of exactly three numbers.
fn three_numbers(value: &Value) -> Option<[f64; 3]> {
    match value.as_array()?.as_slice() {
        [x, y, z] => Some([x.as_f64()?, y.as_f64()?, z.as_f64()?]),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#""hard_iron":[1,2.5e1,-3],"soft_iron":[[1,0,0],[0,1,0],[0,0,1]]"#;

    #[test]
    fn escapes_are_decoded_and_optional_keys_of_another_type_are_left_out() {
        let cal = json(&format!(
            r#"{{{BASE},"model":"x\"\u00e9\n","units":7,"field_strength":"47","n":null}}"#
        ))
        .expect("valid");
        assert_eq!(cal.hard_iron, Vector3::new(1.0, 25.0, -3.0));
        assert_eq!(cal.soft_iron, Matrix3::identity());
        assert_eq!(cal.model.as_deref(), Some("x\"é\n"));
        assert_eq!((cal.units, cal.field_strength), (None, None));
    }

    #[test]
    fn garbage_is_malformed() {
        let deep = format!("{}1{}", "[".repeat(1000), "]".repeat(1000));
        for bad in [
            "",
            "{",
            "[1,",
            "{\"a\" 1}",
            "\"abc",
            "[1e999]",
            &"[".repeat(1000),
            &deep,
            &format!("{{{BASE}}} trailing"),
            &format!(r#"{{{BASE},"x":1e999}}"#),
            r#"{"hard_iron":[1,2],"soft_iron":[[1,0,0],[0,1,0],[0,0,1]]}"#,
            r#"{"hard_iron":[1,2,3],"soft_iron":[[1,0,0],[0,1,0]]}"#,
            r#"{"hard_iron":[1,2,"3"],"soft_iron":[[1,0,0],[0,1,0],[0,0,1]]}"#,
        ] {
            assert!(
                matches!(
                    json(bad),
                    Err(ExportError::Malformed { format: "json", .. })
                ),
                "{bad}"
            );
        }
    }
}
