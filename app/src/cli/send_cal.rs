//! `imulab send-cal`: a calibration sent to a device as `MotionCal`'s 68-byte packet, through
//! the same [`SendCal`] as the GUI, on a `std::time` clock. Exits 0 only when the device's
//! `Cal1:`/`Cal2:` echo confirms the packet, 1 with the cause otherwise.

// Bytes from a device reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use std::path::PathBuf;
use std::time::Instant;

use imulab_core::calibration::export::{self, ExportFormat};

use super::common::{IDLE_POLL, serial_pipeline, write_stdout};
use crate::live::{self, SendCal, SendCalOptions, SendCalState, SourceRequest};

/// `imulab send-cal`'s arguments.
#[derive(Clone, Debug, clap::Args, PartialEq)]
pub struct SendCalArgs {
    /// The serial port (see imulab ports).
    #[arg(long)]
    pub port: String,
    /// Baud rate, bits per second.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// The calibration, as `imulab calibrate --json` prints it (µT).
    pub calibration: PathBuf,
    /// Seconds to wait for the echo.
    #[arg(long = "timeout", value_name = "TIMEOUT", default_value_t = crate::live::SEND_CAL_TIMEOUT_SECS)]
    pub timeout_secs: f64,
}

/// `imulab send-cal`.
pub fn run(args: &SendCalArgs) -> Result<(), String> {
    if !(args.timeout_secs.is_finite() && args.timeout_secs > 0.0) {
        return Err(format!(
            "--timeout must be a finite value > 0, got {}",
            args.timeout_secs
        ));
    }
    let path = &args.calibration;
    let text = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let cal = export::import(ExportFormat::Json, &text)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let field = cal.field_strength.ok_or_else(|| {
        format!(
            "{}: no \"field_strength\" (give the JSON `imulab calibrate --json` prints)",
            path.display()
        )
    })?;
    if cal.units.as_deref() == Some("counts") {
        eprintln!(
            "imulab: warning: {} is in raw counts; the calibration sketches expect µT",
            path.display()
        );
    }
    let h = cal.hard_iron;
    let s = cal.soft_iron;
    let packet = live::packet_from_parts(
        [h.x, h.y, h.z],
        field,
        std::array::from_fn(|i| std::array::from_fn(|j| s.get((i, j)).copied().unwrap_or(0.0))),
    )
    .map_err(|reason| format!("{}: {reason}", path.display()))?;
    let request = SourceRequest::Serial {
        port: args.port.clone(),
        baud: args.baud,
    };
    let mut source = live::open_source(&request)?;
    let mut pipeline = serial_pipeline(None);
    let start = Instant::now();
    let mut send_cal = SendCal::start(
        packet,
        source.as_mut(),
        &pipeline,
        0.0,
        SendCalOptions {
            timeout_secs: args.timeout_secs,
        },
    );
    let result = loop {
        let now = start.elapsed().as_secs_f64();
        let bytes = source.poll(now);
        pipeline.feed(&bytes, now);
        send_cal.step(source.as_mut(), &pipeline, now);
        match send_cal.state() {
            SendCalState::Waiting => {
                if bytes.is_empty() {
                    std::thread::sleep(IDLE_POLL);
                }
            }
            SendCalState::Confirmed => break Ok(()),
            SendCalState::NotConfirmed(reason) => break Err(reason.clone()),
        }
    };
    source.disconnect("send-cal finished");
    let p = send_cal.packet();
    let sends = send_cal.sends();
    let plural = if sends == 1 { "" } else { "s" };
    match result {
        Ok(()) => write_stdout(&format!(
            "confirmed: {} echoed the calibration (hard iron [{}, {}, {}] µT, field {} µT) \
             after {:.2} s, {sends} send{plural}",
            args.port,
            p.mag_hard_iron_ut[0],
            p.mag_hard_iron_ut[1],
            p.mag_hard_iron_ut[2],
            p.field_strength_ut,
            send_cal.elapsed_secs().unwrap_or(0.0),
        )),
        Err(reason) => Err(format!(
            "send-cal to {}: not confirmed: {reason} ({sends} send{plural})",
            args.port
        )),
    }
}
