//! Orientations the device reports itself: which one is shown (the device's own while it
//! sends them, else the fusion), the x-IMU3 earth-frame setting, their count and rate.

use imulab_core::filter::EarthFrame;
use imulab_core::formats::{DeviceOrientation, OrientationSource};
use nalgebra::UnitQuaternion;

use super::LivePipeline;

/// A device orientation is shown for this long after it arrived (app clock, seconds); then the
/// fusion takes over again.
pub const DEVICE_ORIENTATION_HOLD_SECS: f64 = 2.0;

/// Where the shown orientation comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShownOrientation {
    /// Nothing has arrived yet (identity is shown).
    None,
    /// Fused from the samples by the pipeline's filter.
    Fused,
    /// The device's own orientation, not fused.
    Device(OrientationSource),
}

impl LivePipeline {
    /// Move the parser's device orientations into the pipeline (NED, the x-IMU3 frame setting
    /// applied; non-finite ones dropped).
    pub(super) fn take_device_orientations(&mut self) {
        for mut o in self.parser.take_orientations() {
            if o.earth_from_body.coords.iter().all(|c| c.is_finite()) {
                o.earth_from_body =
                    ximu3_in_ned(o.source, o.earth_from_body, self.options.ximu3_earth_frame);
                self.device_orientation = Some((o, self.now_secs));
                self.new_orientations.push(o);
                self.orientations_total += 1;
            }
        }
    }

    /// The device orientations of the latest [`Self::feed`], in order (NED, the x-IMU3 frame
    /// setting applied).
    pub fn new_orientations(&self) -> &[DeviceOrientation] {
        &self.new_orientations
    }

    /// The earth frame x-IMU3 orientations are read in (see the module docs); applies to the
    /// orientations that arrive from now on.
    pub fn set_ximu3_earth_frame(&mut self, frame: EarthFrame) {
        self.options.ximu3_earth_frame = frame;
    }

    /// The earth frame x-IMU3 orientations are read in.
    pub fn ximu3_earth_frame(&self) -> EarthFrame {
        self.options.ximu3_earth_frame
    }

    /// The latest device orientation if it arrived within [`DEVICE_ORIENTATION_HOLD_SECS`].
    pub(super) fn fresh_device_orientation(&self) -> Option<&DeviceOrientation> {
        self.device_orientation
            .as_ref()
            .filter(|(_, at)| self.now_secs - at <= DEVICE_ORIENTATION_HOLD_SECS)
            .map(|(o, _)| o)
    }

    /// Where the shown orientation comes from.
    pub fn shown_orientation(&self) -> ShownOrientation {
        if let Some(o) = self.fresh_device_orientation() {
            ShownOrientation::Device(o.source)
        } else if !self.history.is_empty() {
            ShownOrientation::Fused
        } else if let Some((o, _)) = &self.device_orientation {
            ShownOrientation::Device(o.source)
        } else {
            ShownOrientation::None
        }
    }

    /// The latest orientation the device reported itself, if any.
    pub fn device_orientation(&self) -> Option<&DeviceOrientation> {
        self.device_orientation.as_ref().map(|(o, _)| o)
    }

    /// Device orientations received since connecting.
    pub fn device_orientations_total(&self) -> u64 {
        self.orientations_total
    }

    /// Arrival rate of device orientations over the last seconds of the app's clock, Hz
    /// (`None` until 0.5 s of it).
    pub fn device_orientation_rate_hz(&self) -> Option<f64> {
        let (t0, _, n0) = *self.arrivals.front()?;
        let (t1, _, n1) = *self.arrivals.back()?;
        let dt = t1 - t0;
        (dt >= 0.5).then(|| (n1 - n0) as f64 / dt)
    }
}

/// An orientation as core's parser gives it (`earth_from_body` NED, for x-IMU3 messages
/// converted on the assumption that the device reports NWU) re-expressed for an x-IMU3 set to
/// report in `frame`: `ned_from_frame · (nwu_from_ned · parsed)`. Other sources are unchanged.
pub fn ximu3_in_ned(
    source: OrientationSource,
    parsed: UnitQuaternion<f64>,
    frame: EarthFrame,
) -> UnitQuaternion<f64> {
    let ximu3 = matches!(
        source,
        OrientationSource::XImu3Quaternion
            | OrientationSource::XImu3RotationMatrix
            | OrientationSource::XImu3Euler
    );
    if !ximu3 || frame == EarthFrame::Nwu {
        return parsed;
    }
    frame.to_ned(EarthFrame::Nwu.from_ned(parsed))
}
