//! The filter family by name: what `imulab fuse --list`, `--filter NAME` and the app's filter
//! picker offer.

use super::{FilterError, Imulab, ImulabParams, Mahony, MahonyParams, OrientationFilter};

/// Which sensors a filter reads.
// Four independent yes/no facts; an enum of their combinations would read worse.
#[allow(clippy::struct_excessive_bools)]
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
    FilterSpec {
        name: "mahony",
        label: "Mahony",
        summary: "Mahony's explicit complementary filter with gyro-bias integral (Mahony et al. 2008)",
        needs: SensorNeeds {
            gyro: true,
            accel: true,
            mag_required: false,
            mag_optional: true,
        },
    },
    FilterSpec {
        name: "imulab",
        label: "imulab",
        summary: "imulab's own filter: error-state Kalman tilt and gyro bias, rest detection, \
              adaptive accelerometer weighting, magnetometer heading with disturbance rejection",
        needs: SensorNeeds {
            gyro: true,
            accel: true,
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
        "imulab" => Box::new(Imulab::new(ImulabParams {
            use_mag,
            ..ImulabParams::default()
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
}
