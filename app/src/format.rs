//! How the app writes a quantity that more than one panel shows, one rule per quantity, so that
//! two panels never show the same figure differently: the playback speed at every screen size,
//! the Earth's field angles (inclination, declination) in the Field section, the Calibrate
//! mode's check against them and the Learn mode's field lesson.

/// `"1.00×"`: the playback speed, always with two decimals (egui's slider would pick its
/// decimals from its width, one on a phone's narrow slider and two on a laptop's).
pub fn speed_text(speed: f64) -> String {
    format!("{speed:.2}×")
}

/// The speed typed into the speed slider's value, with or without the `×`.
pub fn parse_speed(text: &str) -> Option<f64> {
    text.trim().trim_end_matches(['×', 'x']).trim().parse().ok()
}

/// An angle of the Earth's field (inclination, declination) in degrees, one decimal, as
/// measured (the Calibrate mode's fit against the accelerometer) and as modelled (the World
/// Magnetic Model, whose own uncertainty is a few tenths of a degree, so a second decimal
/// would be noise): `"66.6°"`, or `—` if not finite.
pub fn field_angle_text(rad: f64) -> String {
    field_angle(rad, false)
}

/// [`field_angle_text`] with its sign: `"+66.6°"`.
pub fn signed_field_angle_text(rad: f64) -> String {
    field_angle(rad, true)
}

fn field_angle(rad: f64, signed: bool) -> String {
    let deg = rad.to_degrees();
    if !deg.is_finite() {
        return "—".to_owned();
    }
    // Rounded before the sign is written, so that −0.04° reads "0.0°", not "-0.0°".
    let deg = if deg.abs() < 0.05 { 0.0 } else { deg };
    if signed {
        format!("{deg:+.1}°")
    } else {
        format!("{deg:.1}°")
    }
}

/// [`field_angle_text`] with its uncertainty (1σ, the same decimals): `"66.6° ± 0.2°"`.
pub fn field_angle_pm_text(rad: f64, sigma_rad: f64) -> String {
    format!(
        "{} ± {}",
        field_angle_text(rad),
        field_angle_text(sigma_rad)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_speed_has_two_decimals_and_reads_back() {
        assert_eq!(speed_text(1.0), "1.00×");
        assert_eq!(speed_text(0.25), "0.25×");
        assert_eq!(parse_speed("2.5×"), Some(2.5));
        assert_eq!(parse_speed(" 3 "), Some(3.0));
        assert_eq!(parse_speed("fast"), None);
    }

    #[test]
    fn field_angles_have_one_decimal() {
        assert_eq!(field_angle_text(66.56_f64.to_radians()), "66.6°");
        assert_eq!(signed_field_angle_text(-(4.96_f64.to_radians())), "-5.0°");
        assert_eq!(signed_field_angle_text(-(0.04_f64.to_radians())), "+0.0°");
        assert_eq!(
            field_angle_pm_text(67.04_f64.to_radians(), 0.21_f64.to_radians()),
            "67.0° ± 0.2°"
        );
        assert_eq!(field_angle_text(f64::NAN), "—");
    }
}
