//! The parameters of [`Imulab`](super::Imulab), each declared once with its documentation,
//! default, unit and range, and the coefficients derived from them.

use crate::filter::params::{filter_params, repeated_mag_doc};

/// One degree, rad.
const DEG: f64 = std::f64::consts::PI / 180.0;

filter_params! {
    /// Parameters of [`Imulab`](super::Imulab), each with unit and default.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct ImulabParams {
        /// Use the magnetometer for heading (9D). Default `true`.
        pub use_mag: bool = true,
        /// Gyro noise density for the attitude: how fast the attitude uncertainty grows between
        /// corrections. It stands for everything the gyro gets wrong beyond the bias (white
        /// noise, scale-factor and misalignment errors), so it is larger than a datasheet's
        /// noise density. Larger: trusts the accelerometer more (faster, noisier tilt). Default
        /// 0.016 (tuned on BROAD, all 18 trials, one value).
        #[param(unit = "rad/s/√Hz", min = 1e-6, max = 1.0)]
        pub gyro_noise_rad_per_s_sqrt_hz: f64 = 0.016,
        /// Bias random walk: how fast the true gyro bias may wander. Larger: the bias estimate
        /// follows changes faster but is noisier. Default 2e-5.
        #[param(unit = "rad/s/√s", min = 0.0, max = 0.01)]
        pub bias_walk_rad_per_s_sqrt_s: f64 = 2e-5,
        /// Initial gyro-bias uncertainty (one sigma). Default 1 °/s: the bias left on a consumer
        /// gyro after its start-up offset (the datasheets' zero-rate drift over a few kelvin)
        /// reaches that; a narrower prior learns a large bias more slowly (a 1 °/s bias with no
        /// rest: 0.002–0.027 °/s left after 60 s with 1 °/s, bound 0.05 °/s in
        /// `core/tests/filter_imulab_convergence.rs`; 0.062 °/s with 0.5 °/s,
        /// `docs/filter_rejected.md`).
        #[param(unit = "rad/s", min = 1e-6, max = 1.0)]
        pub bias_sigma_init_rad_per_s: f64 = DEG,
        /// Largest bias estimate per axis: the estimate is clipped to this. Default 2 °/s.
        #[param(unit = "rad/s", min = 1e-6, max = 1.0)]
        pub bias_clip_rad_per_s: f64 = 2.0 * DEG,
        /// 6D: initial uncertainty (one sigma) of the gyro's relative scale-factor error per
        /// body axis (0.001 = 1 ‰). With a value > 0 the 6D filter (`use_mag` false) estimates
        /// the scale error `k` of each axis (the gyro reads `(1 + k)·ω + b`) as three more error
        /// states, observable through the accelerometer while the body turns about a horizontal
        /// axis; 0 switches the states off (the cheaper 6-state filter). Not used in 9D (on
        /// BROAD they made the 9D errors larger; 9D has its own heading scale state,
        /// `heading_scale_sigma_init`). Larger: learns faster, and more of
        /// the sensors' other errors. Read at (re)initialisation. Default 0 (off): for a gyro
        /// with a known large scale error (percent, not per mille) set it to about that error,
        /// with a slower tilt correction than the default (`accel_noise_rad_sqrt_s` ≈ 0.012:
        /// the default corrects the tilt error a scale error builds up before the states can
        /// read it; the simulator test uses 0.012). On BROAD, 0.002 made the 6D error 0.891×
        /// VQF's forward in time but 1.185× on the same recordings played backwards (off: 1.008×,
        /// 1.007×): the gain came from accelerometer updates moving the heading through the
        /// scale states' correlations, which no accelerometer observes (BENCHMARKS.md "Tried
        /// and rejected", row "6D gyro scale states").
        #[param(unit = "", min = 0.0, max = 0.1)]
        pub gyro_scale_sigma_init: f64 = 0.0,
        /// Random walk of the gyro scale-factor error: how fast the true scale may wander (it
        /// also keeps the estimate able to follow); also the 9D heading scale state's. Larger:
        /// follows faster, noisier. Default 1e-5.
        #[param(unit = "1/√s", min = 0.0, max = 0.01)]
        pub gyro_scale_walk_per_sqrt_s: f64 = 1e-5,
        /// Largest scale-error estimate per axis (and of the 9D heading scale state): the
        /// estimate is clipped to this. Default 0.02 (2 %).
        #[param(unit = "", min = 1e-6, max = 0.5)]
        pub gyro_scale_clip: f64 = 0.02,
        /// The scale states learn from an accelerometer update only while the bias-corrected
        /// angular rate is below this; above it the update still corrects tilt and bias but
        /// leaves the scale estimate alone (a Schmidt "consider" update). Fast rotation comes
        /// with centripetal acceleration (∝ ω², a sensor off the rotation axis) that the
        /// accelerometer's low-pass does not average out and that the scale states would mistake
        /// for a scale error. Larger: learns from faster motion too. Default 1 rad/s (≈ 57 °/s).
        /// Used with the scale states on (`gyro_scale_sigma_init` > 0, off by default; their
        /// BROAD figures with this gate: `docs/filter_rejected.md`, row "6D gyro scale
        /// states"), and as the gate of the accelerometer-bias estimate
        /// (`accel_bias_sigma_init_m_per_s2`: its steps with a faster rate teach it nothing).
        #[param(unit = "rad/s", min = 1e-6, max = 100.0)]
        pub gyro_scale_gate_rate_rad_per_s: f64 = 1.0,
        /// 9D: prior (one sigma) of the heading filter's scale state `s`: the gyro's
        /// scale-factor error of the turning about the vertical, observed by the magnetometer's
        /// heading (it drifts the 6D heading by `s·∫ω_up dt`, which no accelerometer sees). 0
        /// switches the state off. Larger: learns the drift faster, and more of the
        /// magnetometer's errors in motion. Read at the first magnetometer reading. Default
        /// 0.002 (chosen on half of BROAD, checked on the other half, and better than off on
        /// BROAD played backwards too; see `BENCHMARKS.md`).
        #[param(unit = "", min = 0.0, max = 0.1)]
        pub heading_scale_sigma_init: f64 = 0.002,
        /// Tilt-measurement noise density of the accelerometer's low-passed direction. With the
        /// gyro noise it sets the tilt correction's time constant, ≈ `accel_noise / gyro_noise`
        /// seconds. Larger: slower, less disturbed by linear acceleration. Default 0.0005 (a
        /// time constant of ≈ 0.03 s: the low-pass does the smoothing, and the update follows
        /// its direction almost fully, as VQF's correction does; chosen on half of BROAD and
        /// checked on the other half and on BROAD played backwards, `BENCHMARKS.md`).
        #[param(unit = "rad·√s", min = 1e-6, max = 10.0)]
        pub accel_noise_rad_sqrt_s: f64 = 0.0005,
        /// Noise density of the gyro-bias measurement the tilt correction gives in motion (0:
        /// off). The tilt correction that follows the earth-frame low-pass turns the orientation
        /// at the rate of the low-passed tilt drift, and the drift is the bias error seen
        /// through the rotation, `R·(b − b̂)`: so the correction rate plus the low-passed `R·b̂`
        /// is a measurement of the low-passed `R` times the true bias (the motion bias
        /// estimation of VQF, Laidig & Seel 2023; here of the gyro error model, bias and
        /// matrix). Each axis is observed while it is horizontal; as the body turns, all three
        /// are. Smaller: learns the bias faster in motion, and more of the linear acceleration.
        /// Default 0.004 (from a wide prior the bias converges in seconds).
        #[param(unit = "rad/√s", min = 0.0, max = 10.0)]
        pub motion_bias_noise_rad_per_sqrt_s: f64 = 0.004,
        /// Time constant of the estimate of the motion measurement's noise from its innovations
        /// (0: off, the noise is `motion_bias_noise_rad_per_sqrt_s` alone). The innovations'
        /// power beyond what the gyro error model's uncertainty explains, averaged over this
        /// time, is the noise the recording shows (gyro noise, scale errors, the linear
        /// acceleration the low-pass lets through); where it is larger than the model's the
        /// measurement is trusted less. On the simulator sweep the innovations are what the
        /// model expects (their normalised power averages about 2 in the shaky cells looked
        /// at), so it moves neither seed set by more than 0.002; on BROAD, where the attached
        /// magnets and the translations put linear acceleration into the corrections, it
        /// learns less of it as gyro error. Default 20 s (among 10–200 s, looked at on BROAD);
        /// the gain below is chosen by the cross-validated benchmark (`BENCHMARKS.md`, "BROAD,
        /// cross-validated").
        #[param(unit = "s", min = 0.0, max = 1e4)]
        pub motion_bias_adapt_secs: f64 = 20.0,
        /// Factor on the noise estimated from the innovations (`motion_bias_adapt_secs`; 0:
        /// off). Default 0.5: the cross-validated benchmark's folds choose 0.5 in nine of
        /// eleven (1 for the magnet trials' fold, 0 for recording A's), among 0, 0.5 and 1.
        #[param(unit = "", min = 0.0, max = 100.0)]
        pub motion_bias_adapt_gain: f64 = 0.5,
        /// The adapted noise's floor, a fraction of the model's. Default 1: the noise only ever
        /// grows (a floor of 0.25 or 0.1, trusting quiet recordings more, made the sweep's
        /// seed set 1 worse).
        #[param(unit = "", min = 0.0, max = 1.0)]
        pub motion_bias_adapt_floor: f64 = 1.0,
        /// Prior (one sigma; 0: off, the bias only) of the gyro's error matrix `M`, learnt with
        /// the bias from the same measurements in motion: the gyro reads `ω + b + M·ω`, with the
        /// scale-factor errors on `M`'s diagonal and the cross-axis sensitivities off it
        /// (datasheets give ±1–3 % for both in consumer parts; 0.01 = 1 %). Observable from the
        /// accelerometer while the body turns about an axis away from the vertical; with steady
        /// rates a scale error is a bias along the turn's axis, and the estimates share it.
        /// Larger: learns faster, and more of the motion's other errors (the linear acceleration
        /// the low-pass lets through). Read at (re)initialisation; needs
        /// `motion_bias_noise_rad_per_sqrt_s > 0`. Default 0.003, chosen on the sweep's tuning
        /// set (BENCHMARKS.md "How the filter defaults were chosen", the gyro error model's
        /// row; off, BROAD's 6D error is 1.010× VQF's forward against 0.793×, "Tried and
        /// rejected").
        #[param(unit = "", min = 0.0, max = 0.2)]
        pub gyro_matrix_sigma_init: f64 = 0.003,
        /// Largest entry of the gyro error matrix estimate (scale and cross-axis errors): every
        /// entry is clipped to this. It bounds what linear acceleration the low-pass lets
        /// through can teach the matrix (on BROAD's translation and magnet trials, with no
        /// bound, the cross-axis estimates grew far beyond the gyro's scale errors, which are
        /// −0.3 … −0.5 % about the vertical there).
        /// Default 0.01 (1 %).
        #[param(unit = "", min = 1e-6, max = 0.5)]
        pub gyro_matrix_clip: f64 = 0.01,
        /// 9D: noise density of the gyro-bias measurement the magnetometer's heading gives (0:
        /// off). The heading that puts the field to north, relative to the 6D estimate, drifts
        /// at the vertical part of `R·(b − b̂)`; its first-order low-passed rate (time constant
        /// `heading_bias_tau_secs`) plus the low-passed vertical part of `R·b̂` measures the
        /// low-passed third row of `R` times the true bias. It observes the component of the
        /// bias about the vertical, which the accelerometer never sees. Smaller: learns it
        /// faster, and more of the magnetometer's noise and undetected disturbances. Default 0
        /// (off: on BROAD it made the 9D error larger, the sweep's tuning set alike; for motion
        /// mostly about the vertical, a turntable or a vehicle, try 0.004).
        #[param(unit = "rad/√s", min = 0.0, max = 10.0)]
        pub heading_bias_noise_rad_per_sqrt_s: f64 = 0.0,
        /// 9D: time constant of the first-order low-pass of the heading drift used as a bias
        /// measurement. Larger: less magnetometer noise, slower. Default 5.
        #[param(unit = "s", min = 1e-3, max = 1000.0)]
        pub heading_bias_tau_secs: f64 = 5.0,
        /// Time constant (delay) of the earth-frame low-pass of the accelerometer (0: off). The
        /// specific force rotated to the earth frame is gravity plus the linear acceleration,
        /// and the linear acceleration averages out over a window (its integral, the velocity,
        /// is bounded), so the low-passed direction is a far better "up" during motion (the
        /// central idea of VQF, Laidig & Seel 2023). The low-pass is a second-order Butterworth
        /// filter whose delay at low frequencies is this time (`EarthLowPass`). Larger: more
        /// robust to linear acceleration, slower to follow. Default 2.
        #[param(unit = "s", min = 0.0, max = 100.0)]
        pub accel_lp_tau_secs: f64 = 2.0,
        /// Start-up ramp of the earth-frame low-pass (0: off): after a cold start its delay
        /// grows in proportion to the time, from a tenth of `accel_lp_tau_secs` to all of it
        /// over this time (the running-mean start keeping the full delay for
        /// `accel_lp_ramp_hold_secs`, below). Early on the bias is still unknown and its drift
        /// through the delay is the tilt's largest error: over the first 10 s of the
        /// simulator sweep's cells the 9D error was 1.75° against the plain ESKF's 1.53°, and
        /// after 10 s 1.00° against 1.50° (BENCHMARKS.md, "Where the sweep's losses come
        /// from"). Default 10 (with the defaults below: on the sweep's seed set 0, never tuned
        /// on, 9D 0.863× → 0.809× the best other filter; BROAD cross-validated within the
        /// grid's spread; BENCHMARKS.md "How the filter defaults were chosen").
        #[param(unit = "s", min = 0.0, max = 1000.0)]
        pub accel_lp_ramp_secs: f64 = 10.0,
        /// The ramp's variants: 1 pauses the gyro error model's motion updates during the ramp;
        /// −1 ends the ramp at the first rest (the bias is then measured directly); 0 neither.
        /// Default 0 (both variants kept less of the sweep's gain).
        #[param(unit = "", min = -1.0, max = 1.0)]
        pub accel_lp_ramp_pause: f64 = 0.0,
        /// During the ramp the motion bias measurement's variance is multiplied by
        /// `(accel_lp_tau_secs/τ_now)^power`: a shorter low-pass lets more linear acceleration
        /// into the tilt correction the gyro error model learns from, and the model's own
        /// low-pass assumes a steady delay. Default 2 (0: the 10 s ramp alone made the 6D error
        /// on the sweep's seed set 1 0.66× VQF's, against 0.569× with no ramp;
        /// `docs/filter_rejected.md`).
        #[param(unit = "", min = 0.0, max = 10.0)]
        pub accel_lp_ramp_noise_power: f64 = 2.0,
        /// 1: the ramp's clock starts only when the running mean has ended (the ramp then starts
        /// again from a tenth of the delay); 0: it runs from the cold start. Default 0.
        #[param(unit = "", min = 0.0, max = 1.0)]
        pub accel_lp_ramp_after_mean: f64 = 0.0,
        /// For this long after a cold start the gyro error model does not learn in motion
        /// (0: no hold), so the rest detector (`rest_min_secs`) has its chance first: a body
        /// that starts at rest has its bias measured directly. Default 2: with the ramp's
        /// delay held too (`accel_lp_ramp_hold_delay`) the first 2 s are exactly those without
        /// the ramp (the running mean over the full delay, then the gyro error model from the
        /// same sample). Without the hold the ramp's short running mean let the model learn
        /// from the first second, before the rest was found, and BROAD's figures moved (9D
        /// 0.717 → 0.739 × VQF): the model's 0.4 s steps then fall on another grid, and a
        /// start 0.2 s later without any ramp moves them as much.
        #[param(unit = "s", min = 0.0, max = 100.0)]
        pub accel_lp_ramp_hold_secs: f64 = 2.0,
        /// 1: the low-pass keeps its full delay (its running-mean start) during
        /// `accel_lp_ramp_hold_secs` too, and the ramp's shorter delay applies after it; 0: the
        /// hold is of the gyro error model's learning only. Default 1.
        #[param(unit = "", min = 0.0, max = 1.0)]
        pub accel_lp_ramp_hold_delay: f64 = 1.0,
        /// The ramp driven by how settled the gyro-bias estimate is, too (0: the clock alone):
        /// the delay is at least `lag/(σ_h·accel_lp_tau_secs)` of the full one, `σ_h` the
        /// attitude filter's uncertainty of the bias's horizontal (earth-frame) part, so the
        /// drift an unknown bias makes through the delay tilts the estimate by about `lag` at
        /// most, and the ramp ends once the bias is known (a rest measures it directly); the
        /// clock's ramp stays the shortest delay. Default 0.0045 rad (≈ 0.26°; chosen on the
        /// sweep's seed set 1 among 0.002–0.03, 0.005 scoring the same but failing the bias
        /// bound of `filter_imulab.rs` by 0.001 °/s; the held-out figures of the whole ramp are
        /// in BENCHMARKS.md "How the filter defaults were chosen", the start-up ramp's row).
        #[param(unit = "rad", min = 0.0, max = 1.0)]
        pub accel_lp_ramp_bias_lag_rad: f64 = 0.0045,
        /// Spike clip of the accelerometer before the earth-frame low-pass (0: off): a reading
        /// whose earth-frame specific force deviates from the low-pass's last output by more
        /// than this many times the deviation's running rms (winsorised: the clipped deviation
        /// updates it, time constant `ACCEL_DEVIATION_TAU_SECS`) is pulled in to that
        /// distance, so a tap (a spike of tens of m/s² over a few milliseconds) cannot push
        /// the low-pass, while a sustained acceleration raises the rms within a fraction of a
        /// second and passes (the bound is at least this many times 1 m/s²). Larger: clips
        /// less. Default 4 (chosen on half of BROAD among 3, 4, 5, 8, where it changes next to
        /// nothing; on the other half the tapping trial's inclination 0.615° → 0.547°, 0.587°
        /// → 0.560° played backwards, `vqf` 0.607° / 0.585°; the sweep's cells without taps
        /// within 1 % in the linear-acceleration cells, the others unchanged).
        #[param(unit = "", min = 0.0, max = 1000.0)]
        pub accel_spike_clip_sigmas: f64 = 4.0,
        /// Tilt-measurement noise that follows the measured linear acceleration (0: off): the
        /// variance density of the low-passed direction becomes
        /// `σ_a² + k·P/g²` with `P` the low-passed power (delay `accel_lp_tau_secs`) of the
        /// horizontal earth-frame specific force's deviation from its low-pass, the linear
        /// acceleration whose leak through the low-pass tilts the estimate; `k` is this time.
        /// Larger: slower tilt correction under linear acceleration. Default 0 (off: at 0.3 s
        /// the sweep's seed set 0 went 0.808 → 0.937× the best other filter, 45 → 25 cells
        /// won, and BROAD's 9D 0.683 → 0.832× VQF's; the gyro's errors then drift the tilt).
        #[param(unit = "s", min = 0.0, max = 1000.0)]
        pub accel_noise_linacc_secs: f64 = 0.0,
        /// Linear-acceleration scale: a deviation `Δ|a|` of the accelerometer norm from gravity
        /// multiplies the accelerometer's variance by `1 + (Δ|a|/scale)²`. Smaller: rejects
        /// more. Default 100 (effectively off: with the earth-frame low-pass on, any rejection
        /// by the norm made BROAD's errors larger).
        #[param(unit = "m/s²", min = 1e-3, max = 100.0)]
        pub accel_norm_scale_m_per_s2: f64 = 100.0,
        /// Rate scale: the angular rate `|ω|` multiplies the accelerometer's variance by
        /// `1 + (|ω|/scale)²` (fast rotation comes with centripetal and tangential
        /// acceleration). Larger: less effect. Default 1000 rad/s (effectively off, for the same
        /// reason as the norm scale).
        #[param(unit = "rad/s", min = 1e-3, max = 1000.0)]
        pub accel_rate_scale_rad_per_s: f64 = 1000.0,
        /// Accelerometer variance multiplier at rest: at rest the accelerometer is pure
        /// gravity. Default 0.25.
        #[param(unit = "", min = 1e-3, max = 1.0)]
        pub accel_rest_factor: f64 = 0.25,
        /// Initial tilt uncertainty (one sigma) after initialisation from one sample. Default
        /// 0.1 rad (≈ 6°).
        #[param(unit = "rad", min = 1e-6, max = 3.2)]
        pub tilt_sigma_init_rad: f64 = 0.1,
        /// Time constant of the low-pass filters of the rest detector. Default 0.5.
        #[param(unit = "s", min = 1e-3, max = 100.0)]
        pub rest_filter_tau_secs: f64 = 0.5,
        /// Rest threshold of the gyro's deviation from its low-pass (and of the low-passed,
        /// bias-corrected rate). Larger: rest is found during slow motion too. Default 2 °/s.
        #[param(unit = "rad/s", min = 1e-6, max = 10.0)]
        pub rest_gyro_th_rad_per_s: f64 = 2.0 * DEG,
        /// Rest threshold of the accelerometer's deviation from its low-pass. Default 0.5.
        #[param(unit = "m/s²", min = 1e-6, max = 100.0)]
        pub rest_accel_th_m_per_s2: f64 = 0.5,
        /// Time the rest thresholds must hold before rest is declared. Default 1.5.
        #[param(unit = "s", min = 0.0, max = 100.0)]
        pub rest_min_secs: f64 = 1.5,
        /// Noise density of the gyro as a bias measurement at rest. Smaller: the bias converges
        /// faster at rest. Default 0.003.
        #[param(unit = "rad/s/√Hz", min = 1e-6, max = 1.0)]
        pub rest_bias_noise_rad_per_s_sqrt_hz: f64 = 0.003,
        /// Delay before a reading at rest is used as a bias measurement, seconds (0: at once).
        /// The rest detector sees the end of a rest only once the gyro has moved away from its
        /// low-pass by `rest_gyro_th_rad_per_s`, so the last tens of milliseconds it calls rest
        /// carry up to that rate of real motion. The readings at rest are averaged over blocks
        /// of this length, and a block is used once the next one has also been completed at
        /// rest; when the rest ends, the blocks not yet used are dropped. Without it, on the
        /// simulator's error-free cell the bias estimate went from 0.003 to 0.032 °/s off as
        /// each rest ended. Default 0.1 s (0.05 and 0.2 s gave the same figures on the
        /// sweep's tuning set).
        #[param(unit = "s", min = 0.0, max = 10.0)]
        pub rest_commit_delay_secs: f64 = 0.1,
        /// Heading time constant of the magnetometer correction. Larger: less affected by
        /// magnetometer noise and short disturbances, slower to correct heading drift. Default
        /// 10.
        #[param(unit = "s", min = 1e-3, max = 1000.0)]
        pub tau_mag_secs: f64 = 10.0,
        /// Relative field-norm deviation from the reference above which a reading is disturbed.
        /// Default 0.05 (tuned on BROAD, all 18 trials, none held out: indoors the field varies
        /// from place to place, and readings whose norm is off by more than 5 % also tend to
        /// point off north; 0.1 and 0.04 both gave clearly larger 9D errors on the undisturbed
        /// trials: a sensitive choice).
        #[param(unit = "", min = 1e-3, max = 10.0)]
        pub mag_norm_th: f64 = 0.05,
        /// Dip-angle deviation from the reference above which a reading is disturbed. Default
        /// 10°.
        #[param(unit = "rad", min = 1e-3, max = 3.2)]
        pub mag_dip_th_rad: f64 = 10.0 * DEG,
        /// Heading disagreement above which a reading is disturbed (π: off): a reading whose
        /// heading differs from the estimate's by more than this (or by more than 3σ of the
        /// estimate's error, `MagState::heading_error_var_rad2`, when that is larger) is not
        /// used. Catches fields that are off in direction but not in norm or dip (a magnet near
        /// the sensor can turn the field with little change of norm), as x-io Fusion's magnetic
        /// rejection does. Smaller: rejects more, and must recover more often. Default π (off):
        /// online, 20° made BROAD's disturbed group worse (9D 0.565 → 0.811× `vqf`,
        /// `docs/filter_rejected.md`: after a disturbance it can reject good readings until
        /// `mag_recovery_secs` has passed); the offline smoother uses 20°
        /// (`filter::offline::OFFLINE_MAG_HEADING_TH_RAD`), where the other pass covers that time.
        #[param(unit = "rad", min = 1e-3, max = 3.2)]
        pub mag_heading_th_rad: f64 = std::f64::consts::PI,
        /// Time after which a disagreement with the heading test ends the test: when readings
        /// have failed it this long, the estimate (gyro-only meanwhile) is the suspect, so
        /// readings are used again until one passes. Larger: rides out longer disturbances,
        /// recovers later from a wrong heading. Default 10 (used only with the heading test on).
        #[param(unit = "s", min = 0.0, max = 1e4)]
        pub mag_recovery_secs: f64 = 10.0,
        /// Time constant of the reference field's slow update while undisturbed. Default 20.
        #[param(unit = "s", min = 1e-3, max = 1e4)]
        pub mag_ref_tau_secs: f64 = 20.0,
        /// A steady new field (norm and dip within the thresholds of a fast-tracking candidate)
        /// that persists this long while disturbed becomes the new reference. Default 20.
        #[param(unit = "s", min = 1e-3, max = 1e4)]
        pub mag_new_field_secs: f64 = 20.0,
        /// Time constant over which disturbed readings are gathered for the hard-iron fit (0:
        /// off): a magnet or magnetised part fastened to the device adds a field fixed in the
        /// body frame, and while the body turns the disturbed readings then lie on a sphere of
        /// the reference norm about that offset; a well-determined fit (`mag_hard_iron_sigma_ut`,
        /// the radius within `mag_norm_th`, the readings within half of it of the sphere)
        /// becomes the offset the readings are corrected by. Readings the tests accept are
        /// never changed by it; a recording without such a part is unchanged. Shorter: finds
        /// the offset sooner after the part is fastened, from fewer readings. Default 2 (chosen
        /// on half of BROAD among 1–10 s, its one attached-magnet trial: the other half's mean
        /// 9D error 1.696° → 1.646° forward and 2.877° → 2.460° played backwards; only the
        /// attached-magnet trials change; the simulator sweep unchanged; BENCHMARKS.md "How the
        /// filter defaults were chosen").
        #[param(unit = "s", min = 0.0, max = 1e4)]
        pub mag_hard_iron_tau_secs: f64 = 2.0,
        /// Largest uncertainty (one sigma per axis) of a fitted hard-iron offset for it to be
        /// used. Smaller: needs more rotation before the offset is found; larger: found sooner,
        /// and less exactly (1 µT made BROAD's half the default was chosen on worse). Default
        /// 0.3.
        #[param(unit = "µT", min = 1e-3, max = 100.0)]
        pub mag_hard_iron_sigma_ut: f64 = 0.3,
        /// 9D: share of each correction of the 6D estimate about the vertical that the heading
        /// offset takes over during the start-up after a cold start (the clock of the
        /// low-pass's start-up ramp: `accel_lp_ramp_secs`, at least `accel_lp_ramp_hold_secs`;
        /// 0: none). The accelerometer's and the rest's updates turn the 6D heading through its
        /// correlations with the tilt and the bias, wide after a cold start; the 9D heading
        /// `rot_z(δ)·q6` turned with it, and the magnetometer brought it back only over
        /// `tau_mag_secs` (on the sweep's industrial shaky cells without rests or with a
        /// sample-and-hold magnetometer, most of the 9D heading error between 2 and 10 s). After
        /// the start-up those corrections are partly right (a bias error the accelerometer sees
        /// drifts a tilted body's heading too) and none is taken over: a share of 0.5 or 1 kept
        /// after it as well made BROAD's 9D error 0.002–0.007 × VQF's larger, in both time
        /// directions, with the sweep the same within 0.002. Default 1 (seed set 1: 9D 0.834 →
        /// 0.831 × the best other filter; seed set 0, never tuned on, 0.808 → 0.802 ×, 45 → 48
        /// cells won; BROAD unchanged in 9D and 6D, both directions).
        #[param(unit = "", min = 0.0, max = 1.0)]
        pub heading_turn_transfer: f64 = 1.0,
        /// 9D: time constant with which the gyro error model takes the magnetometer's
        /// evidence of a tilt error, seconds; 0 switches it off. A tilt error `φ_n` about the
        /// field's horizontal direction moves the heading that puts the field to north by
        /// `tan(dip)·φ_n`, so the heading innovation `ν` carries it (with the 9D heading's own
        /// error); the smallest rotation that carries the reading's field onto the reference
        /// direction has the tilt part `sin(dip)·cos(dip)·ν` about that direction. The
        /// attitude is not turned by it (the magnetometer stays out of the inclination), but
        /// the gyro error model counts `(Δt/τ)·sin(dip)·cos(dip)·ν` (`Δt` the time since the
        /// last reading used) as one more tilt correction: it sees the tilt drift a bias error
        /// makes without the accelerometer low-pass's delay. Default 0 (off): at 5 s the
        /// sweep's seed set 1 went from 0.831 to 0.819 × the best other filter and the
        /// held-out seed set 0 from 0.802 to 0.788 ×, but on set 0's industrial sample-and-hold
        /// cell it closes a loop (a heading drift about the vertical lags the heading offset,
        /// the steady innovation reads as a tilt drift, the bias learnt from it drifts the
        /// heading more): 1.05 → 1.67 × VQF, 3.6 × at 3 s; and on BROAD what it changes comes
        /// from fast rotation, where the magnetometer lags the gyro (`BENCHMARKS.md` "Tried and
        /// rejected", row "the magnetometer's tilt evidence").
        #[param(unit = "s", min = 0.0, max = 1000.0)]
        pub mag_tilt_drift_tau_secs: f64 = 0.0,
        /// Prior (one sigma, per body axis) of the accelerometer's bias, which the gyro error
        /// model estimates with the gyro's errors; 0 switches it off. A bias `β` moves the
        /// measured "up" by `(R·β)_h/g`, a tilt error that turns with the body: as the body
        /// turns, the tilt the correction follows moves by the change of `R` times `β`, which
        /// the gyro tells apart from a drift only with the attitude changing (about a fixed
        /// "up" it looks like an error of the gyro's matrix), so the prior is small. Learnt
        /// only in steps below `gyro_scale_gate_rate_rad_per_s`: the centripetal acceleration
        /// of a sensor off the rotation axis is, while it turns steadily, a force fixed in the
        /// body like a bias. Read at (re)initialisation. Default 0.03 m/s² (3 mg), chosen on
        /// the simulator sweep's seed set 1 among 0.01 / 0.02 / 0.03 / 0.05 / 0.1 / 0.3
        /// (0.825 / 0.819 / 0.816 / 0.816 / 0.826 / 0.887 × the best other filter, off
        /// 0.831; the smaller of the tie); held out: `BENCHMARKS.md` "How the filter defaults
        /// were chosen".
        #[param(unit = "m/s²", min = 0.0, max = 10.0)]
        pub accel_bias_sigma_init_m_per_s2: f64 = 0.03,
        /// Largest accelerometer-bias estimate per axis, m/s² (the datasheets' zero-g offsets
        /// of consumer parts reach 80 mg). Default 1.
        #[param(unit = "m/s²", min = 1e-6, max = 10.0)]
        pub accel_bias_clip_m_per_s2: f64 = 1.0,
        /// Random walk of the accelerometer's bias (its drift with temperature). Larger:
        /// follows a drifting bias, and learns more of the linear acceleration. Default 0.
        #[param(unit = "m/s²/√s", min = 0.0, max = 1.0)]
        pub accel_bias_walk_m_per_s2_sqrt_s: f64 = 0.0,
        /// Largest `dt_secs` accepted, seconds (> 0, checked by `Imulab::new`); longer gaps skip
        /// the sample. Default 1.0.
        pub max_dt_secs: f64 = 1.0,
        #[doc = repeated_mag_doc!()]
        pub ignore_repeated_mag: bool = true,
    }
}

/// Coefficients derived from the parameters (squares), recomputed on every parameter change.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImulabCoefficients {
    /// `rest_gyro_th²`, rad²/s² (the rest detector compares squared norms).
    pub rest_gyro_th_sq: f64,
    /// `rest_accel_th²`, m²/s⁴.
    pub rest_accel_th_sq: f64,
    /// `σ_g²`, rad²/s.
    pub gyro_var_rate: f64,
    /// `σ_b²`, rad²/s³.
    pub bias_var_rate: f64,
    /// `σ_a²`, rad²·s.
    pub accel_var_density: f64,
    /// `1/accel_norm_scale²`, s⁴/m².
    pub inv_norm_scale_sq: f64,
    /// `1/accel_rate_scale²`, s²/rad².
    pub inv_rate_scale_sq: f64,
    /// Rest bias-measurement variance density, rad²/s.
    pub rest_var_density: f64,
    /// Scale random-walk variance rate, 1/s.
    pub scale_var_rate: f64,
    /// `gyro_scale_gate_rate²`, rad²/s².
    pub scale_gate_rate_sq: f64,
    /// `accel_spike_clip_sigmas²`.
    pub spike_clip_sq: f64,
    /// The start-up's length after a cold start (the clock of the low-pass's ramp, the longer
    /// of `accel_lp_ramp_secs` and `accel_lp_ramp_hold_secs`), seconds.
    pub start_up_secs: f64,
}

impl ImulabCoefficients {
    pub(super) fn from_params(p: &ImulabParams) -> Self {
        Self {
            rest_gyro_th_sq: p.rest_gyro_th_rad_per_s.powi(2),
            rest_accel_th_sq: p.rest_accel_th_m_per_s2.powi(2),
            gyro_var_rate: p.gyro_noise_rad_per_s_sqrt_hz.powi(2),
            bias_var_rate: p.bias_walk_rad_per_s_sqrt_s.powi(2),
            accel_var_density: p.accel_noise_rad_sqrt_s.powi(2),
            inv_norm_scale_sq: p.accel_norm_scale_m_per_s2.powi(-2),
            inv_rate_scale_sq: p.accel_rate_scale_rad_per_s.powi(-2),
            rest_var_density: p.rest_bias_noise_rad_per_s_sqrt_hz.powi(2),
            scale_var_rate: p.gyro_scale_walk_per_sqrt_s.powi(2),
            scale_gate_rate_sq: p.gyro_scale_gate_rate_rad_per_s.powi(2),
            spike_clip_sq: p.accel_spike_clip_sigmas.powi(2),
            start_up_secs: p.accel_lp_ramp_secs.max(p.accel_lp_ramp_hold_secs),
        }
    }
}
