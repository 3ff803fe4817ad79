//! Soak ("Long runs" in RELIABILITY.md): an hour of the simulated device at 1 kHz through the app's live
//! pipeline, headless and sped up with a simulated clock. Every simulated minute it prints the
//! process's memory (`VmRSS`/`VmHWM` from `/proc/self/status`), the length of every buffer that
//! grows with the stream ([`imulab_app::live::soak::BufferSizes`]), the orientation's error
//! against the simulator's truth and the live calibration's hard-iron error; at the end the
//! throughput (simulated seconds per wall second) and a verdict. Exit status 1 when a check
//! fails (a quaternion not finite or not unit, a buffer over its bound, the calibration off,
//! memory still growing after every buffer is full).
//!
//! ```text
//! cargo run --release -p imulab_app --example soak -- [--minutes 60] [--rate 1000]
//!     [--mode session|app] [--frame-ms 16.667] [--record] [--filters imulab,mahony,eskf]
//!     [--snapshot-every 10] [--window 10]
//! ```
//! - `--mode session` (default): a `LiveSession` stepped once per frame, plus what the panels
//!   read each frame; the same as the hidden `imulab soak` subcommand
//!   ([`imulab_app::live::soak::run_session`]), which builds with the release binary's
//!   dependencies only.
//! - `--mode app`: the whole `ImulabApp` in an `egui_kittest` harness (no GPU), the simulated
//!   clock in egui's input time, the device connected through the bridge; every
//!   `--snapshot-every` minutes the Calibrate mode takes a snapshot of the live samples and fits
//!   it. Frames are `--frame-ms` of simulated time (default 100 here: a full UI frame costs
//!   more than the pipeline).
//! - `--record`: record from the start (the recorder stops at its cap and says so).

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    std::process::exit(native::main());
}

#[cfg(target_arch = "wasm32")]
fn main() {}

#[cfg(not(target_arch = "wasm32"))]
mod native {
    use std::time::Instant;

    use egui_kittest::kittest::Queryable as _;
    use imulab_app::ImulabApp;
    use imulab_app::bridge::Command;
    use imulab_app::live::LiveAction;
    use imulab_app::live::soak::{SoakOptions, Verdict, memory_mb, settled_minute};

    struct Args {
        soak: SoakOptions,
        app: bool,
        snapshot_every_mins: f64,
    }

    fn parse_args() -> Result<Args, String> {
        let mut soak = SoakOptions::default();
        let mut app = false;
        let mut frame_secs = None;
        let mut snapshot_every_mins = 10.0;
        let mut it = std::env::args().skip(1);
        let number = |v: Option<String>, name: &str| -> Result<f64, String> {
            v.and_then(|s| s.parse::<f64>().ok())
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| format!("{name} takes a positive number"))
        };
        while let Some(arg) = it.next() {
            match arg.as_str() {
                "--minutes" => soak.minutes = number(it.next(), "--minutes")?,
                "--rate" => soak.rate_hz = number(it.next(), "--rate")?,
                "--frame-ms" => frame_secs = Some(number(it.next(), "--frame-ms")? / 1000.0),
                "--snapshot-every" => {
                    snapshot_every_mins = number(it.next(), "--snapshot-every")?;
                }
                "--window" => soak.window_secs = number(it.next(), "--window")?,
                "--record" => soak.record = true,
                "--mode" => {
                    app = match it.next().as_deref() {
                        Some("session") => false,
                        Some("app") => true,
                        _ => return Err("--mode is session or app".to_owned()),
                    }
                }
                "--filters" => {
                    soak.filters = it
                        .next()
                        .ok_or("--filters takes names, e.g. imulab,mahony,eskf")?
                        .split(',')
                        .map(str::to_owned)
                        .collect();
                }
                other => return Err(format!("unknown argument {other:?}")),
            }
        }
        // The simulated device sends at most a second per poll.
        soak.frame_secs = frame_secs
            .unwrap_or(if app { 0.1 } else { 1.0 / 60.0 })
            .min(0.5);
        Ok(Args {
            soak,
            app,
            snapshot_every_mins,
        })
    }

    fn step(h: &mut egui_kittest::Harness<'_, ImulabApp>, now: &mut f64, frame_secs: f64) {
        *now += frame_secs;
        h.input_mut().time = Some(*now);
        h.step();
    }

    /// The whole app in a harness; returns whether every check passed.
    fn run_app(args: &Args) -> bool {
        let o = &args.soak;
        let device = o.device();
        println!(
            "soak: {:.0} simulated minutes of the simulated device at {:.0} Hz (MotionCal Raw:) \
             through the whole app (egui_kittest, no GPU), frames of {:.1} ms, filters {}, a \
             Calibrate-mode snapshot every {:.0} min, recording {}",
            o.minutes,
            device.rate_hz,
            o.frame_secs * 1000.0,
            o.filters.join(","),
            args.snapshot_every_mins,
            if o.record { "on" } else { "off" },
        );
        let (rss0, _) = memory_mb();
        println!(
            "RSS before connecting: {} MB",
            rss0.map_or("–".to_owned(), |v| format!("{v:.1}"))
        );
        println!("{}", Verdict::header());
        let mut app = ImulabApp::new_for_tests();
        app.set_filters(o.choice());
        let bridge = app.bridge();
        let mut h = egui_kittest::Harness::builder()
            .with_size(egui::vec2(1280.0, 800.0))
            .build_ui_state(|ui, app: &mut ImulabApp| app.ui_contents(ui), app);
        bridge.send(Command::Live(LiveAction::ConnectSim(device.clone())));
        if o.record {
            bridge.send(Command::Live(LiveAction::StartRecording));
        }
        let mut verdict = Verdict::default();
        let start = Instant::now();
        let total_secs = o.minutes * 60.0;
        let frames_per_minute = (60.0 / o.frame_secs).round().max(1.0) as u64;
        let mut now = 0.0;
        let mut next_snapshot = args.snapshot_every_mins;
        let mut minute = 0.0;
        while now + 1e-9 < total_secs {
            for _ in 0..frames_per_minute {
                if now + 1e-9 >= total_secs {
                    break;
                }
                step(&mut h, &mut now, o.frame_secs);
            }
            minute = now / 60.0;
            if minute + 1e-9 >= next_snapshot {
                next_snapshot += args.snapshot_every_mins;
                // The Calibrate mode takes a snapshot of the live samples and fits it.
                bridge.send(Command::SetMode {
                    name: "Calibrate".to_owned(),
                });
                step(&mut h, &mut now, o.frame_secs);
                if let Some(button) = h.query_by_label(imulab_app::app::LIVE_SNAPSHOT_LABEL) {
                    button.click();
                }
                for _ in 0..3 {
                    step(&mut h, &mut now, o.frame_secs);
                }
                println!(
                    "      snapshot of {} samples in the Calibrate mode",
                    h.state().live_snapshot_samples().unwrap_or(0)
                );
                bridge.send(Command::SetMode {
                    name: "Orientation".to_owned(),
                });
            }
            let Some(session) = h.state().live() else {
                verdict.failures.push("the live session closed".to_owned());
                break;
            };
            println!(
                "{}",
                verdict.minute(minute, start.elapsed().as_secs_f64(), session)
            );
        }
        let wall = start.elapsed().as_secs_f64();
        if let Some(e) = h.state().error() {
            verdict
                .failures
                .push(format!("the app shows an error: {e}"));
        }
        println!(
            "throughput: {:.0} simulated s in {wall:.1} wall s = {:.1} simulated s per wall s",
            minute * 60.0,
            minute * 60.0 / wall
        );
        let (lines, ok) = verdict.finish(settled_minute(o));
        for line in &lines {
            println!("{line}");
        }
        ok
    }

    pub fn main() -> i32 {
        let args = match parse_args() {
            Ok(a) => a,
            Err(e) => {
                eprintln!("soak: {e}");
                return 2;
            }
        };
        let ok = if args.app {
            run_app(&args)
        } else {
            imulab_app::live::soak::run_session(&args.soak, &mut std::io::stdout())
        };
        i32::from(!ok)
    }
}
