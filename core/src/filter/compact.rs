//! Where the offline smoother reads a recording from and keeps its result: exact (a slice of
//! [`ImuSample`], a `Vec` of quaternions) or compact, for recordings too long to hold as
//! [`ImuSample`]s (104 bytes each) and `f64` quaternions (32 bytes each).
//!
//! The compact forms keep the time in `f64` (it is written back to the output as read) and the
//! readings and orientations in `f32`: 45 bytes a sample and 16 bytes an orientation. An `f32`
//! holds 24 significant bits, more than the 16-bit converters of common IMUs deliver (a
//! reading's rounding error is at most 6·10⁻⁸ of its value), and an orientation to within
//! 1.2·10⁻⁷ rad. Storage grows in fixed blocks, so the peak memory is the data's own size,
//! without the transient doubling of a growing `Vec`.

use crate::formats::ImuSample;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// A recording the offline smoother can read sample by sample, in any order.
pub trait SampleSource {
    /// How many samples.
    fn len(&self) -> usize;
    /// Whether there are none.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Sample `k`, `None` past the end.
    fn sample(&self, k: usize) -> Option<ImuSample>;
}

impl SampleSource for [ImuSample] {
    fn len(&self) -> usize {
        <[ImuSample]>::len(self)
    }

    fn sample(&self, k: usize) -> Option<ImuSample> {
        self.get(k).copied()
    }
}

/// Where the offline smoother keeps one orientation per sample (`earth_from_body`).
pub trait OrientationStore {
    /// Orientation `k` (identity if never set or past the end).
    fn orientation(&self, k: usize) -> UnitQuaternion<f64>;
    /// Set orientation `k`; past the end is ignored.
    fn set_orientation(&mut self, k: usize, q: UnitQuaternion<f64>);
}

impl OrientationStore for [UnitQuaternion<f64>] {
    fn orientation(&self, k: usize) -> UnitQuaternion<f64> {
        self.get(k)
            .copied()
            .unwrap_or_else(UnitQuaternion::identity)
    }

    fn set_orientation(&mut self, k: usize, q: UnitQuaternion<f64>) {
        if let Some(slot) = self.get_mut(k) {
            *slot = q;
        }
    }
}

/// Samples a block holds (4096: 184 KB a block).
const BLOCK: usize = 4096;

const HAS_GYRO: u8 = 1;
const HAS_ACCEL: u8 = 2;
const HAS_MAG: u8 = 4;

/// One block of a [`CompactRecording`], in columns (no padding between fields).
struct SampleBlock {
    time_secs: Vec<f64>,
    /// Gyro rad/s, accelerometer m/s², magnetometer µT.
    readings: Vec<[f32; 9]>,
    /// Which of the three readings are present (`HAS_*` bits).
    present: Vec<u8>,
}

impl SampleBlock {
    fn new() -> Self {
        Self {
            time_secs: Vec::with_capacity(BLOCK),
            readings: Vec::with_capacity(BLOCK),
            present: Vec::with_capacity(BLOCK),
        }
    }
}

/// A recording held in 45 bytes a sample (see the module docs).
#[derive(Default)]
pub struct CompactRecording {
    blocks: Vec<SampleBlock>,
    len: usize,
}

/// The bytes a sample of a [`CompactRecording`] takes.
pub const COMPACT_SAMPLE_BYTES: usize = 8 + 9 * 4 + 1;

impl CompactRecording {
    /// An empty recording.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append a sample (its readings rounded to `f32`).
    pub fn push(&mut self, s: &ImuSample) {
        if self
            .blocks
            .last()
            .is_none_or(|b| b.time_secs.len() == BLOCK)
        {
            self.blocks.push(SampleBlock::new());
        }
        let Some(block) = self.blocks.last_mut() else {
            return;
        };
        let mut readings = [0.0f32; 9];
        let mut present = 0u8;
        for (i, (v, bit)) in [
            (s.gyro_rad_per_s, HAS_GYRO),
            (s.accel_m_per_s2, HAS_ACCEL),
            (s.mag_ut, HAS_MAG),
        ]
        .into_iter()
        .enumerate()
        {
            if let Some(v) = v {
                present |= bit;
                for (j, c) in v.iter().enumerate() {
                    if let Some(r) = readings.get_mut(3 * i + j) {
                        // Rounded to the nearest f32 (beyond f32's range: ±inf, which the
                        // filters skip as they skip the f64's NaN and inf).
                        *r = *c as f32;
                    }
                }
            }
        }
        block.time_secs.push(s.time_secs);
        block.readings.push(readings);
        block.present.push(present);
        self.len += 1;
    }

    /// Sample `k`'s time, seconds, as pushed.
    pub fn time_secs(&self, k: usize) -> Option<f64> {
        self.blocks
            .get(k / BLOCK)?
            .time_secs
            .get(k % BLOCK)
            .copied()
    }
}

impl SampleSource for CompactRecording {
    fn len(&self) -> usize {
        self.len
    }

    fn sample(&self, k: usize) -> Option<ImuSample> {
        let block = self.blocks.get(k / BLOCK)?;
        let i = k % BLOCK;
        let (&time_secs, r, &present) = (
            block.time_secs.get(i)?,
            block.readings.get(i)?,
            block.present.get(i)?,
        );
        let vector = |bit: u8, at: usize| {
            (present & bit != 0).then(|| {
                let c = |j: usize| r.get(at + j).map_or(f64::NAN, |&v| f64::from(v));
                Vector3::new(c(0), c(1), c(2))
            })
        };
        Some(ImuSample {
            time_secs,
            gyro_rad_per_s: vector(HAS_GYRO, 0),
            accel_m_per_s2: vector(HAS_ACCEL, 3),
            mag_ut: vector(HAS_MAG, 6),
        })
    }
}

/// One orientation per sample in 16 bytes (`f32` w, x, y, z).
pub struct CompactOrientations {
    wxyz: Vec<[f32; 4]>,
}

/// The bytes an orientation of [`CompactOrientations`] takes.
pub const COMPACT_ORIENTATION_BYTES: usize = 16;

impl CompactOrientations {
    /// `len` identity orientations (allocated once, exactly).
    pub fn new(len: usize) -> Self {
        Self {
            wxyz: vec![[1.0, 0.0, 0.0, 0.0]; len],
        }
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.wxyz.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.wxyz.is_empty()
    }
}

impl OrientationStore for CompactOrientations {
    fn orientation(&self, k: usize) -> UnitQuaternion<f64> {
        self.wxyz
            .get(k)
            .map_or_else(UnitQuaternion::identity, |&[w, x, y, z]| {
                let q = Quaternion::new(f64::from(w), f64::from(x), f64::from(y), f64::from(z));
                // Renormalised: the f32 rounding leaves the norm off by up to 1e-7.
                UnitQuaternion::try_new(q, 1e-12).unwrap_or_else(UnitQuaternion::identity)
            })
    }

    fn set_orientation(&mut self, k: usize, q: UnitQuaternion<f64>) {
        if let Some(slot) = self.wxyz.get_mut(k) {
            *slot = [q.w as f32, q.i as f32, q.j as f32, q.k as f32];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(k: usize) -> ImuSample {
        let t = k as f64 * 0.01;
        ImuSample {
            time_secs: 1000.0 + t,
            gyro_rad_per_s: Some(Vector3::new(t.sin(), -0.25, 1e-3)),
            accel_m_per_s2: (!k.is_multiple_of(3)).then(|| Vector3::new(0.1, 0.2, -9.81)),
            mag_ut: k
                .is_multiple_of(5)
                .then(|| Vector3::new(20.0, f64::NAN, 1e300)),
        }
    }

    #[test]
    fn a_compact_recording_gives_back_each_sample_to_f32_precision() {
        let mut rec = CompactRecording::new();
        let n = 2 * BLOCK + 17;
        for k in 0..n {
            rec.push(&sample(k));
        }
        assert_eq!(SampleSource::len(&rec), n);
        assert!(rec.sample(n).is_none());
        for k in [0, 1, 5, BLOCK - 1, BLOCK, 2 * BLOCK + 16] {
            let (got, want) = (rec.sample(k).expect("in range"), sample(k));
            assert_eq!(
                got.time_secs.to_bits(),
                want.time_secs.to_bits(),
                "time exact"
            );
            assert_eq!(rec.time_secs(k), Some(want.time_secs));
            let g = got.gyro_rad_per_s.expect("gyro") - want.gyro_rad_per_s.expect("gyro");
            assert!(g.norm() < 1e-7, "{g}");
            assert_eq!(got.accel_m_per_s2.is_some(), want.accel_m_per_s2.is_some());
            assert_eq!(got.mag_ut.is_some(), want.mag_ut.is_some());
            if let Some(m) = got.mag_ut {
                // NaN stays NaN, beyond f32's range becomes inf: both skipped by the filters.
                assert!(
                    m.y.is_nan() && m.z.is_infinite() && m.x.to_bits() == 20.0f64.to_bits(),
                    "{m}"
                );
            }
        }
    }

    #[test]
    fn compact_orientations_keep_a_rotation_to_a_microradian() {
        let mut store = CompactOrientations::new(3);
        let q = UnitQuaternion::from_euler_angles(0.3, -1.2, 2.9);
        store.set_orientation(1, q);
        store.set_orientation(7, q);
        assert!(store.orientation(1).angle_to(&q) < 1e-6);
        assert_eq!(store.orientation(0), UnitQuaternion::identity());
        assert_eq!(store.orientation(9), UnitQuaternion::identity());
        assert_eq!(store.len(), 3);
    }
}
