//! How the app writes a quantity that more than one panel shows, one rule per quantity, so that
//! two panels never show the same figure differently: the playback speed at every screen size,
//! times (the playback bar's clock, the recording info's duration), the Earth's field angles
//! (inclination, declination) in the Field section, the Calibrate mode's check against them and
//! the Learn mode's field lesson.

/// `"1.00×"`: the playback speed, always with two decimals (egui's slider would pick its
/// decimals from its width, one on a phone's narrow slider and two on a laptop's).
pub fn speed_text(speed: f64) -> String {
    format!("{speed:.2}×")
}

/// The speed typed into the speed slider's value, with or without the `×`.
pub fn parse_speed(text: &str) -> Option<f64> {
    text.trim().trim_end_matches(['×', 'x']).trim().parse().ok()
}

/// `secs` in whole `per_sec`ths of a second, rounded down, as a clock counts: a figure written
/// with fewer decimals is then the start of one written with more, never a rounding up of it.
/// (A millionth of a step is added first, so that 59.98 s stored as 59.97999… is still 5,998
/// hundredths.)
fn counted(secs: f64, per_sec: f64) -> f64 {
    (secs.max(0.0) * per_sec + 1e-6).floor()
}

/// `"0:59.9"`: a time as the playback bar's clock writes it, minutes and seconds to the tenth,
/// rounded down as a clock counts, so that the clock never runs ahead of the time and agrees
/// with [`seconds_text`]: a recording of 59.98 s ends at "0:59.9", where the info says
/// "59.98 s" (rounded to the tenth the clock said "1:00.0").
pub fn clock_text(secs: f64) -> String {
    let tenths = counted(secs, 10.0);
    let minutes = (tenths / 600.0).floor();
    let rest = (tenths - minutes * 600.0) / 10.0;
    format!("{minutes:.0}:{rest:04.1}")
}

/// `"59.98 s"`: a time in seconds to the hundredth (the recording info's duration), rounded
/// down as [`clock_text`] is.
pub fn seconds_text(secs: f64) -> String {
    format!("{:.2} s", counted(secs, 100.0) / 100.0)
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
    fn the_clock_counts_tenths_and_agrees_with_the_seconds() {
        assert_eq!(clock_text(0.0), "0:00.0");
        assert_eq!(clock_text(65.25), "1:05.2");
        assert_eq!(clock_text(-1.0), "0:00.0");
        assert_eq!(clock_text(0.3), "0:00.3");
        // Rounded down, as the info's duration: a recording of 59.98 s, like the demo's 3,000
        // samples at 50 Hz, ends at 0:59.9 (it was rounded to 1:00.0 beside the info's
        // 59.98 s), and never reads "0:60.0".
        assert_eq!(clock_text(59.98), "0:59.9");
        assert_eq!(seconds_text(59.98), "59.98 s");
        assert_eq!(clock_text(119.96), "1:59.9");
        assert_eq!(clock_text(59.94), "0:59.9");
        assert_eq!(clock_text(60.0), "1:00.0");
        assert_eq!(clock_text(3599.99), "59:59.9");
        assert_eq!(seconds_text(59.996), "59.99 s");
        assert_eq!(seconds_text(0.07), "0.07 s");
        // Every time the two write: the clock is the seconds' figure cut to a tenth.
        for k in 0..20_000_u32 {
            let secs = f64::from(k) * 0.013;
            let seconds = seconds_text(secs);
            let clock = clock_text(secs);
            let (m, s) = clock.split_once(':').expect("m:ss.s");
            let from_clock = m.parse::<f64>().unwrap() * 60.0 + s.parse::<f64>().unwrap();
            let from_seconds: f64 = seconds.trim_end_matches(" s").parse().unwrap();
            assert!(
                from_clock <= from_seconds + 1e-9 && from_seconds - from_clock < 0.1 - 1e-9,
                "{secs}: {clock} beside {seconds}"
            );
        }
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
