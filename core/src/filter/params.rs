//! Filter parameters, each declared once.
//!
//! Every filter's parameter struct is written with [`filter_params!`]: one entry a field, with
//! its documentation, type and default, and for the fields that can be changed by name while
//! the filter runs (the app's live editing, `imulab fuse --list`, the benchmark runners'
//! `--param`) its unit and range. From that one list the macro makes the struct (each field
//! documented, its unit and range appended), its `Default`, and the access by name that
//! [`OrientationFilter::parameters`](super::OrientationFilter::parameters) and
//! [`OrientationFilter::set_parameter`](super::OrientationFilter::set_parameter) need:
//! `parameters()` (a [`ParamInfo`] for each such field, in declaration order, its `doc` the
//! field's documentation), `get(name)`, `set(name, value)` (range-checked) and `check()`. A
//! name that is not such a field is [`FilterError::UnknownParameter`].
//!
//! A field is one of
//! - `#[param(unit = "s", min = 0.0, max = 60.0)] pub tau_secs: f64 = 0.0`: a number with its
//!   unit (`""`: dimensionless) and range;
//! - `#[param(flag)] pub use_mag: bool = true`: yes or no, by name 1 or 0 (a value ≥ 0.5 is
//!   yes), shown as a checkbox;
//! - `#[param(max_dt)] pub max_dt_secs: f64 = 1.0`: the largest time step, with the unit, range
//!   and documentation every filter that has it as a parameter shares;
//! - no `#[param]`: a plain field, set when the filter is built and checked by its constructor.
//!
//! A field's documentation is its doc comment, or `#[doc = …]` with a macro for a text every
//! filter shares (`repeated_mag_doc!()`).

use super::{FilterError, ParamInfo};

/// Declare a filter's parameter struct (see the module docs for the forms of a field).
///
/// ```ignore
/// filter_params! {
///     /// Parameters of [`Tilt`].
///     #[derive(Clone, Copy, Debug, PartialEq)]
///     pub struct TiltParams {
///         /// Low-pass time constant of the accelerometer. …
///         #[param(unit = "s", min = 0.0, max = 60.0)]
///         pub tau_secs: f64 = 0.0,
///     }
/// }
/// ```
macro_rules! filter_params {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $(
                $(#[doc = $doc:expr])*
                $(#[param $kind:tt])?
                pub $field:ident: $ty:ty = $default:expr
            ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        pub struct $name {
            $(
                $(#[doc = $doc])*
                $(
                    #[doc = ""]
                    #[doc = $crate::filter::params::filter_params!(@doc_tail $kind)]
                )?
                pub $field: $ty,
            )*
        }

        impl Default for $name {
            fn default() -> Self {
                Self {
                    $($field: $default,)*
                }
            }
        }

        impl $name {
            /// Every parameter that can be changed by name, in order: its unit, range and
            /// documentation, its default and its value here.
            pub fn parameters(&self) -> Vec<$crate::filter::ParamInfo> {
                let defaults = Self::default();
                [$(
                    $crate::filter::params::filter_params!(
                        @info stringify!($field), defaults.$field, self.$field,
                        [$($doc),*], [$($kind)?]
                    )
                ),*]
                .into_iter()
                .flatten()
                .collect()
            }

            /// The value of the parameter called `name` (a flag as 0 or 1).
            pub fn get(&self, name: &str) -> Result<f64, $crate::filter::FilterError> {
                $($(
                    if name == stringify!($field) {
                        return Ok($crate::filter::params::filter_params!(
                            @to_f64 $kind, self.$field
                        ));
                    }
                )?)*
                Err($crate::filter::FilterError::UnknownParameter {
                    name: name.to_owned(),
                })
            }

            /// Set the parameter called `name` (a flag: yes for a value ≥ 0.5); a value outside
            /// its range is an error and changes nothing.
            pub fn set(
                &mut self,
                name: &str,
                value: f64,
            ) -> Result<(), $crate::filter::FilterError> {
                $($(
                    if name == stringify!($field) {
                        let (min, max) = $crate::filter::params::filter_params!(@range $kind);
                        $crate::filter::params::check_range(stringify!($field), value, min, max)?;
                        self.$field = $crate::filter::params::filter_params!(
                            @from_f64 $kind, value
                        );
                        return Ok(());
                    }
                )?)*
                Err($crate::filter::FilterError::UnknownParameter {
                    name: name.to_owned(),
                })
            }

            /// Check every parameter's value against its range, in order (for constructors):
            /// the first one outside is the error.
            pub fn check(&self) -> Result<(), $crate::filter::FilterError> {
                for p in self.parameters() {
                    $crate::filter::params::check_range(p.name, p.value, p.min, p.max)?;
                }
                Ok(())
            }
        }
    };

    (@info $name:expr, $default:expr, $value:expr, [$($doc:expr),*], []) => {
        None
    };
    (@info $name:expr, $default:expr, $value:expr, [$($doc:expr),*], [(flag)]) => {
        Some($crate::filter::params::flag_param(
            $name,
            $default,
            $value,
            concat!($($doc),*).trim_start(),
        ))
    };
    (@info $name:expr, $default:expr, $value:expr, [$($doc:expr),*], [(max_dt)]) => {
        Some($crate::filter::params::max_dt_param($default, $value))
    };
    (@info $name:expr, $default:expr, $value:expr, [$($doc:expr),*],
        [(unit = $unit:literal, min = $min:literal, max = $max:literal)]) => {
        Some($crate::filter::ParamInfo {
            name: $name,
            unit: $unit,
            default: $default,
            min: $min,
            max: $max,
            value: $value,
            doc: concat!($($doc),*).trim_start(),
        })
    };

    (@range (flag)) => {
        (0.0, 1.0)
    };
    (@range (max_dt)) => {
        (
            $crate::filter::params::MAX_DT_MIN_SECS,
            $crate::filter::params::MAX_DT_MAX_SECS,
        )
    };
    (@range (unit = $unit:literal, min = $min:literal, max = $max:literal)) => {
        ($min, $max)
    };

    (@to_f64 (flag), $value:expr) => {
        $crate::filter::params::flag($value)
    };
    (@to_f64 $kind:tt, $value:expr) => {
        $value
    };
    (@from_f64 (flag), $value:expr) => {
        $value >= 0.5
    };
    (@from_f64 $kind:tt, $value:expr) => {
        $value
    };

    (@doc_tail (flag)) => {
        "By name a flag: 1 yes, 0 no."
    };
    (@doc_tail (max_dt)) => {
        concat!(
            $crate::filter::params::max_dt_doc!(),
            " Seconds, from 1e-6 to 3600."
        )
    };
    (@doc_tail (unit = "", min = $min:literal, max = $max:literal)) => {
        concat!(
            "Dimensionless, from ",
            stringify!($min),
            " to ",
            stringify!($max),
            "."
        )
    };
    (@doc_tail (unit = $unit:literal, min = $min:literal, max = $max:literal)) => {
        concat!(
            "Unit ",
            $unit,
            ", from ",
            stringify!($min),
            " to ",
            stringify!($max),
            "."
        )
    };
}
pub(crate) use filter_params;

/// What `max_dt_secs` does, in every filter that has it as a parameter.
macro_rules! max_dt_doc {
    () => {
        "Largest time step accepted: a sample after a longer gap is skipped and counted (the \
         orientation is held across the gap)."
    };
}
pub(crate) use max_dt_doc;

/// What `ignore_repeated_mag` does, in every filter that has it.
macro_rules! repeated_mag_doc {
    () => {
        "While the body turns (|gyro| > 0.05 rad/s), a magnetometer reading bit-identical to \
         the previous one is no new reading. Sample-and-hold sensors (x-io's example: a 20 Hz \
         magnetometer repeated in a 100 Hz stream) would otherwise compare a stale field with \
         the current orientation: with 20 Hz in 100 Hz at ≈ 0.8 rad/s that costs ≈ 1° of \
         error. A still device may repeat quantised readings legitimately, so repeats are used \
         when it is still. Default on."
    };
}
pub(crate) use repeated_mag_doc;

/// The range of every filter's `max_dt_secs` parameter, seconds (the macro's `@doc_tail`
/// writes the same figures).
pub(crate) const MAX_DT_MIN_SECS: f64 = 1e-6;
/// See [`MAX_DT_MIN_SECS`].
pub(crate) const MAX_DT_MAX_SECS: f64 = 3600.0;

/// `value` if finite and within `min..=max`, else the error that names the parameter.
pub(crate) fn check_range(
    name: &'static str,
    value: f64,
    min: f64,
    max: f64,
) -> Result<(), FilterError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(FilterError::InvalidParameter {
            name,
            value,
            reason: "outside the parameter's range",
        })
    }
}

/// The flag value of a boolean parameter shown as a number (0 or 1).
pub(crate) fn flag(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// A boolean parameter's `ParamInfo` (range 0–1, values ≥ 0.5 mean yes).
pub(crate) fn flag_param(
    name: &'static str,
    default: bool,
    value: bool,
    doc: &'static str,
) -> ParamInfo {
    ParamInfo {
        name,
        unit: "",
        default: flag(default),
        min: 0.0,
        max: 1.0,
        value: flag(value),
        doc,
    }
}

/// The `max_dt_secs` parameter's `ParamInfo`.
pub(crate) fn max_dt_param(default: f64, value: f64) -> ParamInfo {
    ParamInfo {
        name: "max_dt_secs",
        unit: "s",
        default,
        min: MAX_DT_MIN_SECS,
        max: MAX_DT_MAX_SECS,
        value,
        doc: max_dt_doc!(),
    }
}

#[cfg(test)]
mod tests {
    use super::super::{
        ECompassParams, EskfParams, FilterError, GyroParams, ImulabParams, MadgwickParams,
        MahonyParams, TiltParams,
    };

    /// Every parameter of `$ty` read, set and refused by name as declared; the plain fields
    /// named in `$plain` are no parameters.
    macro_rules! check_by_name {
        ($ty:ty, [$($plain:literal),*]) => {{
            let defaults = <$ty>::default();
            let infos = defaults.parameters();
            assert!(!infos.is_empty());
            for (i, p) in infos.iter().enumerate() {
                assert!(infos[..i].iter().all(|q| q.name != p.name), "{} twice", p.name);
                assert!(!p.doc.is_empty() && !p.doc.starts_with(' '), "{}", p.name);
                assert!(p.min <= p.default && p.default <= p.max, "{}", p.name);
                assert_eq!(p.value.to_bits(), p.default.to_bits(), "{}", p.name);
                assert_eq!(defaults.get(p.name), Ok(p.value), "{}", p.name);
                // In range: set, and read back (a flag as 0 or 1).
                let mut q = defaults;
                let v = if p.is_flag() { 1.0 - p.default } else { p.max };
                assert_eq!(q.set(p.name, v), Ok(()), "{}", p.name);
                assert_eq!(q.get(p.name), Ok(v), "{}", p.name);
                assert_eq!(q.check(), Ok(()));
                // Out of range or not finite: an error naming it, nothing changed.
                for bad in [p.max + 1.0, p.min - 1.0, f64::NAN] {
                    let mut q = defaults;
                    assert!(
                        matches!(
                            q.set(p.name, bad),
                            Err(FilterError::InvalidParameter { name, .. }) if name == p.name
                        ),
                        "{} = {bad}",
                        p.name
                    );
                    assert_eq!(q, defaults);
                }
            }
            for name in ["no_such_parameter", "" $(, $plain)*] {
                let mut q = defaults;
                let unknown = FilterError::UnknownParameter {
                    name: name.to_owned(),
                };
                assert_eq!(q.get(name), Err(unknown.clone()), "{name}");
                assert_eq!(q.set(name, 0.5), Err(unknown), "{name}");
                assert_eq!(q, defaults);
            }
        }};
    }

    #[test]
    fn every_parameter_is_read_and_set_by_its_name_and_no_other() {
        check_by_name!(
            ImulabParams,
            ["use_mag", "max_dt_secs", "ignore_repeated_mag"]
        );
        check_by_name!(
            MahonyParams,
            ["use_mag", "max_dt_secs", "ignore_repeated_mag"]
        );
        check_by_name!(MadgwickParams, []);
        check_by_name!(EskfParams, []);
        check_by_name!(GyroParams, []);
        check_by_name!(TiltParams, []);
        check_by_name!(ECompassParams, []);
    }

    #[test]
    fn check_names_the_first_parameter_out_of_range() {
        let p = ImulabParams {
            tau_mag_secs: -1.0,
            mag_norm_th: f64::INFINITY,
            ..ImulabParams::default()
        };
        assert!(matches!(
            p.check(),
            Err(FilterError::InvalidParameter {
                name: "tau_mag_secs",
                ..
            })
        ));
    }
}
