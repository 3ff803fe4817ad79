//! `imulab info`: a JSON summary of a recording (format, samples, duration, rate, sensors,
//! units, per-sensor min/max/mean and warnings).

use super::common::write_stdout;
use super::stream::FileStream;

/// `imulab info`: the file is streamed (the samples are dropped as they are parsed, the
/// analysis runs as they come), so memory stays bounded whatever its length.
pub fn run(file: &std::path::Path) -> Result<(), String> {
    let cannot = |e: String| format!("{}: {e}", file.display());
    let mut stream = FileStream::open(file)?;
    while !stream.at_end() {
        stream.next_samples()?;
    }
    let (_, summary) = stream.finish().map_err(cannot)?;
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    write_stdout(&text)
}
