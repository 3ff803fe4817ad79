//! Recognising CSV header columns: which sensor and axis, and the unit if the name states one.
//!
//! Names are matched case-insensitively on their words: `Gyroscope X (deg/s)`, `gyro_x[rad/s]`,
//! `gx`, `acc_x`, `accel_x`, `ax (m/s^2)`, `mag_x`, `mx`, `Magnetometer X (uT)`, x-IMU3's
//! `Timestamp (us)` and `X (a.u.)`, `EuRoC`'s `w_RS_S_x [rad s^-1]` / `a_RS_S_x [m s^-2]`.

use super::units::{AnyUnit, parse_unit};

/// A sensor with three axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Sensor {
    Gyro,
    Accel,
    Mag,
}

/// What one column holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Target {
    Time,
    /// Sensor and axis 0..=2.
    Axis(Sensor, u8),
    Ignore,
}

/// One classified column.
#[derive(Clone, Debug)]
pub(crate) struct Column {
    pub target: Target,
    pub unit: Option<AnyUnit>,
    pub name: String,
}

/// Split a header cell into its name and the unit written in `( )` or `[ ]`, if any.
fn split_unit(cell: &str) -> (String, Option<String>) {
    let cell = cell.trim().trim_matches('"').trim_matches('\'').trim();
    for (open, close) in [('(', ')'), ('[', ']')] {
        // `a` and `b` are the byte positions of ASCII brackets: char boundaries.
        if let Some(a) = cell.rfind(open)
            && let Some((before, rest)) = cell.split_at_checked(a)
            && let Some(b) = rest.find(close)
            && let (Some(unit), Some(after)) = (rest.get(1..b), rest.get(b + 1..))
        {
            let name = format!("{before}{after}");
            return (name.trim().to_owned(), Some(unit.to_owned()));
        }
    }
    (cell.to_owned(), None)
}

fn sensor_word(w: &str) -> Option<Sensor> {
    Some(match w {
        "gyro" | "gyroscope" | "gyr" | "gyros" | "g" | "w" | "omega" | "angvel" | "angular"
        | "rate" => Sensor::Gyro,
        "acc" | "accel" | "accelerometer" | "acceleration" | "accl" | "a" | "accelero" => {
            Sensor::Accel
        }
        "mag" | "magn" | "magnetometer" | "magnetic" | "m" | "b" | "compass" | "field" => {
            Sensor::Mag
        }
        _ => return None,
    })
}

fn axis_of(w: &str) -> Option<u8> {
    match w {
        "x" => Some(0),
        "y" => Some(1),
        "z" => Some(2),
        _ => None,
    }
}

/// Unit suffixes written into the name with an underscore (`gyro_x_dps`, `t_ms`).
fn unit_word(w: &str) -> Option<AnyUnit> {
    match w {
        "dps" | "degps" | "rads" | "radps" | "mps2" | "ms2" | "ut" | "gauss" | "ms" | "us"
        | "ns" | "sec" | "secs" | "s" | "g" => parse_unit(match w {
            "rads" => "rad/s",
            "ms2" => "m/s^2",
            other => other,
        }),
        _ => None,
    }
}

fn is_time_word(w: &str) -> bool {
    matches!(
        w,
        "t" | "time" | "timestamp" | "ts" | "seconds" | "secs" | "sec" | "stamp"
    )
}

/// Classify one header cell.
pub(crate) fn classify(cell: &str) -> Column {
    let (name, unit_text) = split_unit(cell);
    let lower = name.to_ascii_lowercase();
    let mut unit = unit_text.as_deref().and_then(parse_unit);
    let words: Vec<&str> = lower
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .collect();
    let display = cell.trim().trim_matches('"').to_owned();
    let column = |target, unit| Column {
        target,
        unit,
        name: display.clone(),
    };
    let Some((first, rest)) = words.split_first() else {
        return column(Target::Ignore, unit);
    };
    // Time: the first word is a time word ("Time (s)", "timestamp_ns", "t", "#timestamp [ns]").
    if is_time_word(first) {
        if unit.is_none() {
            unit = rest.iter().find_map(|w| unit_word(w));
        }
        if matches!(unit, None | Some(AnyUnit::Time(_))) {
            return column(Target::Time, unit);
        }
    }
    // A unit written as the last word (`gyro_x_dps`).
    let mut words = words;
    if unit.is_none()
        && words.len() > 2
        && let Some(u) = words.last().and_then(|w| unit_word(w))
        && !matches!(u, AnyUnit::Time(_))
    {
        unit = Some(u);
        words.pop();
    }
    // The axis: a last word x/y/z, or a word ending in x/y/z after a sensor prefix (gx, accx).
    let mut axis = None;
    let mut sensor = None;
    for (i, w) in words.iter().enumerate().rev() {
        if let Some(a) = axis_of(w) {
            axis = Some(a);
            // Sensor word anywhere else in the name.
            sensor = words
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .find_map(|(_, w)| sensor_word(w));
            break;
        }
        // Words are ASCII (split on everything else above).
        if w.len() >= 2
            && let Some((head, last)) = w.split_at_checked(w.len() - 1)
            && let Some(a) = axis_of(last)
            && let Some(s) = sensor_word(head)
        {
            axis = Some(a);
            sensor = Some(s);
            break;
        }
        if w.len() >= 3
            && w.ends_with("axis")
            && let Some(a) = w.get(..1).and_then(axis_of)
        {
            // "xaxis"
            axis = Some(a);
            break;
        }
    }
    let Some(axis) = axis else {
        return column(Target::Ignore, unit);
    };
    // Derived sensors x-io writes next to the raw ones are not raw sensor data.
    if words.iter().any(|w| {
        matches!(
            *w,
            "quaternion"
                | "euler"
                | "linear"
                | "earth"
                | "high"
                | "highg"
                | "roll"
                | "pitch"
                | "yaw"
        )
    }) {
        return column(Target::Ignore, unit);
    }
    let sensor = match (sensor, unit) {
        (Some(s), _) => s,
        (None, Some(AnyUnit::Gyro(_))) => Sensor::Gyro,
        (None, Some(AnyUnit::Accel(_))) => Sensor::Accel,
        (None, Some(AnyUnit::Mag(_))) => Sensor::Mag,
        // Bare x, y, z columns (x-IMU3's `X (a.u.)`, calibration dumps with a header) are
        // taken as a magnetometer; any other unknown name (`gravity_x`, `pos_x`) is ignored.
        (None, None) => {
            let bare = words.iter().all(|w| axis_of(w).is_some() || *w == "axis");
            if bare {
                Sensor::Mag
            } else {
                return column(Target::Ignore, unit);
            }
        }
        (None, Some(AnyUnit::Time(_))) => return column(Target::Ignore, unit),
    };
    // A unit that contradicts the sensor is dropped (and the caller reports the column).
    let unit = match (sensor, unit) {
        (Sensor::Gyro, Some(AnyUnit::Gyro(_)))
        | (Sensor::Accel, Some(AnyUnit::Accel(_)))
        | (Sensor::Mag, Some(AnyUnit::Mag(_)))
        | (_, None) => unit,
        // "m" for a magnetometer in "mag_x (mG)" parses as milli-g: take it as milli-gauss.
        (Sensor::Mag, Some(AnyUnit::Accel(super::units::AccelUnit::MilliG))) => {
            Some(AnyUnit::Mag(super::units::MagUnit::MilliGauss))
        }
        _ => None,
    };
    column(Target::Axis(sensor, axis), unit)
}

/// Does this header hold a quaternion (`W,X,Y,Z` or `qw,qx,qy,qz` columns, like BROAD's
/// `.truth.csv` or x-IMU3's `Quaternion.csv`) rather than sensor axes?
pub(crate) fn is_quaternion_header(cells: &[&str]) -> bool {
    let names: Vec<String> = cells
        .iter()
        .map(|c| split_unit(c).0.to_ascii_lowercase())
        .collect();
    let has = |n: &str| names.iter().any(|x| x == n);
    (has("w") && has("x") && has("y") && has("z"))
        || (has("qw") && has("qx") && has("qy") && has("qz"))
        || names.iter().any(|n| n.starts_with("quaternion w"))
}

/// Does this header look like x-io's own layout (x-io GUIs, x-IMU3 `Inertial.csv`)?
pub(crate) fn is_xio_layout(cells: &[&str]) -> bool {
    let first = cells.first().map(|c| c.trim().to_ascii_lowercase());
    let time_ok = matches!(first.as_deref(), Some("time (s)" | "timestamp (us)"));
    time_ok
        && cells.iter().skip(1).any(|c| {
            let c = c.trim();
            c.starts_with("Gyroscope X")
                || c.starts_with("Accelerometer X")
                || c.starts_with("Magnetometer X")
                || c == "X (a.u.)"
                || c == "X Axis (g)"
        })
}

#[cfg(test)]
mod tests {
    use super::super::units::{AccelUnit, GyroUnit, MagUnit, TimeUnit};
    use super::*;

    fn t(cell: &str) -> (Target, Option<AnyUnit>) {
        let c = classify(cell);
        (c.target, c.unit)
    }

    #[test]
    fn common_names() {
        use Sensor::{Accel, Gyro, Mag};
        assert_eq!(
            t("Time (s)"),
            (Target::Time, Some(AnyUnit::Time(TimeUnit::Secs)))
        );
        assert_eq!(
            t("Timestamp (us)"),
            (Target::Time, Some(AnyUnit::Time(TimeUnit::Micros)))
        );
        assert_eq!(
            t("timestamp_ns"),
            (Target::Time, Some(AnyUnit::Time(TimeUnit::Nanos)))
        );
        assert_eq!(t("t"), (Target::Time, None));
        assert_eq!(
            t("Gyroscope X (deg/s)"),
            (
                Target::Axis(Gyro, 0),
                Some(AnyUnit::Gyro(GyroUnit::DegPerS))
            )
        );
        assert_eq!(
            t("gyro_z[rad/s]"),
            (
                Target::Axis(Gyro, 2),
                Some(AnyUnit::Gyro(GyroUnit::RadPerS))
            )
        );
        assert_eq!(t("gx"), (Target::Axis(Gyro, 0), None));
        assert_eq!(t("acc_y"), (Target::Axis(Accel, 1), None));
        assert_eq!(t("accel_x"), (Target::Axis(Accel, 0), None));
        assert_eq!(
            t("ax (m/s^2)"),
            (
                Target::Axis(Accel, 0),
                Some(AnyUnit::Accel(AccelUnit::MPerS2))
            )
        );
        assert_eq!(t("AccZ"), (Target::Axis(Accel, 2), None));
        assert_eq!(t("mx"), (Target::Axis(Mag, 0), None));
        assert_eq!(t("mag_y"), (Target::Axis(Mag, 1), None));
        assert_eq!(
            t("Magnetometer Z (uT)"),
            (
                Target::Axis(Mag, 2),
                Some(AnyUnit::Mag(MagUnit::MicroTesla))
            )
        );
        assert_eq!(
            t("X (a.u.)"),
            (Target::Axis(Mag, 0), Some(AnyUnit::Mag(MagUnit::Unscaled)))
        );
        assert_eq!(
            t("X Axis (g)"),
            (Target::Axis(Accel, 0), Some(AnyUnit::Accel(AccelUnit::G)))
        );
        assert_eq!(
            t("w_RS_S_x [rad s^-1]"),
            (
                Target::Axis(Gyro, 0),
                Some(AnyUnit::Gyro(GyroUnit::RadPerS))
            )
        );
        assert_eq!(
            t("a_RS_S_y [m s^-2]"),
            (
                Target::Axis(Accel, 1),
                Some(AnyUnit::Accel(AccelUnit::MPerS2))
            )
        );
        assert_eq!(
            t("gyro_x_dps"),
            (
                Target::Axis(Gyro, 0),
                Some(AnyUnit::Gyro(GyroUnit::DegPerS))
            )
        );
        assert_eq!(t("Barometer (hPa)").0, Target::Ignore);
        assert_eq!(t("Quaternion X").0, Target::Ignore);
        assert_eq!(t("temperature").0, Target::Ignore);
        assert_eq!(t("gravity_x").0, Target::Ignore);
        assert_eq!(t("pos_x").0, Target::Ignore);
        assert_eq!(t("x").0, Target::Axis(Mag, 0));
    }
}
