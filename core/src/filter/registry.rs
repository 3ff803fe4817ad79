//! The filter family by name: what `imulab fuse --list`, `--filter NAME` and the app's filter
//! picker offer.

use super::{
    ECompass, ECompassParams, Eskf, EskfParams, FilterError, GyroIntegration, GyroParams, Imulab,
    ImulabParams, Madgwick, MadgwickParams, Mahony, MahonyParams, OrientationFilter, Tilt,
    TiltParams,
};

/// Which sensors a filter reads.
#[expect(
    clippy::struct_excessive_bools,
    reason = "four independent yes/no facts; an enum of their combinations would read worse"
)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SensorNeeds {
    /// Needs the gyroscope.
    pub gyro: bool,
    /// Needs the accelerometer.
    pub accel: bool,
    /// Needs the magnetometer even as a "6D" filter (e.g. the eCompass).
    pub mag_required: bool,
    /// Can use the magnetometer (9D) when asked to.
    pub mag_optional: bool,
}

/// What the gyro + accelerometer fusion filters read: both always, the magnetometer in 9D.
const FUSION: SensorNeeds = SensorNeeds {
    gyro: true,
    accel: true,
    mag_required: false,
    mag_optional: true,
};

/// One entry of the family.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FilterSpec {
    /// Name on the command line and in the UI (`"mahony"`).
    pub name: &'static str,
    /// Name as shown to people (`"Mahony"`).
    pub label: &'static str,
    /// One line: what it is and where it comes from.
    pub summary: &'static str,
    /// The sensors it reads.
    pub needs: SensorNeeds,
}

/// The filter used when none is named (imulab's own: the most accurate on BROAD, see
/// `BENCHMARKS.md`).
pub const DEFAULT_FILTER: &str = "imulab";

/// Every filter, in the order they are listed.
pub const FILTERS: &[FilterSpec] = &[
    // best: imulab's own filter.
    FilterSpec {
        name: "imulab",
        label: "imulab",
        summary: "imulab's own filter: error-state Kalman tilt, the gyro's bias, scale and \
              cross-axis errors learnt in motion and at rest, magnetometer heading with \
              disturbance rejection",
        needs: FUSION,
    },
    FilterSpec {
        name: "mahony",
        label: "Mahony",
        summary: "Mahony's explicit complementary filter with gyro-bias integral (Mahony et al. 2008)",
        needs: FUSION,
    },
    // family: Madgwick.
    FilterSpec {
        name: "madgwick",
        label: "Madgwick",
        summary: "Madgwick's gradient-descent filter with gain β, IMU and MARG (Madgwick 2010/2011)",
        needs: FUSION,
    },
    // family: error-state Kalman filter.
    FilterSpec {
        name: "eskf",
        label: "Error-state Kalman",
        summary: "Error-state Kalman filter with gyro-bias states, 6D/9D, heading-only magnetometer \
                  (after NXP's accel+gyro(+mag) Kalman filters)",
        needs: FUSION,
    },
    // family: eCompass.
    FilterSpec {
        name: "ecompass",
        label: "eCompass",
        summary: "Tilt-compensated compass from accelerometer and magnetometer, no gyro, with the \
                  inclination δ (NXP's 6DOF eCompass, AN4248)",
        needs: SensorNeeds {
            gyro: false,
            accel: true,
            mag_required: true,
            mag_optional: false,
        },
    },
    // family: accelerometer-only tilt.
    FilterSpec {
        name: "tilt",
        label: "Accelerometer tilt",
        summary: "Roll and pitch from the accelerometer alone, heading 0 (NXP AN3461)",
        needs: SensorNeeds {
            gyro: false,
            accel: true,
            mag_required: false,
            mag_optional: false,
        },
    },
    // family: gyro-only integration.
    FilterSpec {
        name: "gyro",
        label: "Gyro integration",
        summary: "Gyro-only integration from the first sample's accelerometer/magnetometer \
                  orientation; drifts with the gyro bias",
        needs: SensorNeeds {
            gyro: true,
            accel: false,
            mag_required: false,
            mag_optional: true,
        },
    },
];

/// The spec of the filter called `name` (case-insensitive).
pub fn filter_spec(name: &str) -> Result<&'static FilterSpec, FilterError> {
    FILTERS
        .iter()
        .find(|f| f.name.eq_ignore_ascii_case(name.trim()))
        .ok_or_else(|| FilterError::UnknownFilter {
            name: name.to_owned(),
            known: FILTERS
                .iter()
                .map(|f| f.name)
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// Build the filter called `name` with its default parameters; `use_mag` selects 9D where the
/// filter can use the magnetometer (ignored by filters that cannot; filters that require it
/// always use it).
pub fn build_filter(
    name: &str,
    use_mag: bool,
) -> Result<Box<dyn OrientationFilter + Send>, FilterError> {
    let spec = filter_spec(name)?;
    Ok(match spec.name {
        "mahony" => Box::new(Mahony::new(MahonyParams {
            use_mag,
            ..MahonyParams::default()
        })?),
        // best: imulab's own filter.
        "imulab" => Box::new(Imulab::new(ImulabParams {
            use_mag,
            ..ImulabParams::default()
        })?),
        // family: Madgwick.
        "madgwick" => Box::new(Madgwick::new(MadgwickParams {
            use_mag,
            ..MadgwickParams::default()
        })?),
        // family: error-state Kalman filter.
        "eskf" => Box::new(Eskf::new(EskfParams {
            use_mag,
            ..EskfParams::default()
        })?),
        // family: eCompass (always uses the magnetometer).
        "ecompass" => Box::new(ECompass::new(ECompassParams::default())?),
        // family: accelerometer-only tilt.
        "tilt" => Box::new(Tilt::new(TiltParams::default())?),
        // family: gyro-only integration (the magnetometer only for the start heading).
        "gyro" => Box::new(GyroIntegration::new(GyroParams {
            use_mag,
            ..GyroParams::default()
        })?),
        _ => {
            return Err(FilterError::UnknownFilter {
                name: name.to_owned(),
                known: String::new(),
            });
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_filter_builds_and_names_are_unique() {
        for (i, f) in FILTERS.iter().enumerate() {
            assert!(build_filter(f.name, true).is_ok(), "{}", f.name);
            assert!(build_filter(f.name, false).is_ok(), "{}", f.name);
            assert!(FILTERS[..i].iter().all(|g| g.name != f.name));
        }
        assert!(filter_spec(DEFAULT_FILTER).is_ok());
        assert!(matches!(
            build_filter("kalman-of-doom", true),
            Err(FilterError::UnknownFilter { .. })
        ));
    }

    #[test]
    fn flags_are_the_yes_no_parameters_of_every_filter() {
        let mut flags = Vec::new();
        for f in FILTERS {
            let mut filter = build_filter(f.name, true).expect("builds");
            for p in filter.parameters() {
                if p.is_flag() {
                    flags.push(p.name);
                    // A flag takes 0 and 1 and reports them back as set.
                    for v in [1.0, 0.0, p.default] {
                        filter.set_parameter(p.name, v).expect("0 and 1 accepted");
                        let now = filter
                            .parameters()
                            .into_iter()
                            .find(|q| q.name == p.name)
                            .expect("still listed");
                        assert!((now.value - v).abs() < 1e-12, "{}.{}", f.name, p.name);
                    }
                } else {
                    // Not a flag: some value strictly between the ends of its range exists.
                    assert!(p.max > p.min, "{}.{}", f.name, p.name);
                }
            }
        }
        assert!(flags.contains(&"reference_form"), "{flags:?}");
        assert!(flags.len() >= 3, "{flags:?}");
    }
}
